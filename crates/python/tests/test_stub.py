"""ratfc.pyi and the docstrings keep up with the module."""

import ast
import doctest
from pathlib import Path

import numpy as np

import ratfc

STUB = Path(__file__).resolve().parents[1] / "ratfc.pyi"
TYPED_DICTS = {"Telemetry", "Metrics", "RunResult", "SweepSamples", "SweepStats", "SweepSummary", "SweepResult"}


def stub_names():
    tree = ast.parse(STUB.read_text())
    top, members = set(), {}
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            top.add(node.name)
            members[node.name] = {n.name for n in node.body if isinstance(n, ast.FunctionDef)}
        elif isinstance(node, ast.FunctionDef):
            top.add(node.name)
    return top, members


def public(obj):
    return {n for n in dir(obj) if not n.startswith("__")}


def test_stub_declares_every_name_of_the_module():
    top, members = stub_names()
    # `ratfc.ratfc` is the compiled module under the package maturin makes
    assert top - TYPED_DICTS == public(ratfc) - {"ratfc"}
    for cls in ("Chain", "Controller", "Reference"):
        assert members[cls] == public(getattr(ratfc, cls)), cls


def test_every_public_callable_has_a_docstring_with_an_example():
    assert "Example" in ratfc.__doc__
    for name in ("run", "controller_names", "sweep", "write_arm_scenario"):
        assert "Example" in getattr(ratfc, name).__doc__, name
    for cls, names in (
        (ratfc.Chain, ["from_urdf", "paper_arm", "inertia", "coriolis", "gravity", "forward_dynamics", "inverse_dynamics"]),
        (ratfc.Controller, ["from_scenario", "from_config", "update", "telemetry"]),
        (ratfc.Reference, ["from_scenario", "sample"]),
    ):
        assert "Example" in cls.__doc__
        for name in names:
            assert "Example" in getattr(cls, name).__doc__, f"{cls.__name__}.{name}"
    assert ratfc.Controller.reset.__doc__


def documented():
    yield "ratfc", ratfc
    for name in ("run", "controller_names", "sweep", "write_arm_scenario"):
        yield name, getattr(ratfc, name)
    for cls in (ratfc.Chain, ratfc.Controller, ratfc.Reference):
        yield cls.__name__, cls
        for name in public(cls):
            yield f"{cls.__name__}.{name}", getattr(cls, name)


def test_docstring_examples_run(monkeypatch):
    """The examples in the docstrings are doctests (paths relative to the repository)."""
    monkeypatch.chdir(Path(__file__).resolve().parents[3])
    parser, runner = doctest.DocTestParser(), doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE)
    examples = 0
    for name, obj in documented():
        test = parser.get_doctest(obj.__doc__ or "", {"ratfc": ratfc, "np": np}, name, None, 0)
        examples += len(test.examples)
        runner.run(test)
    assert examples >= 20
    assert runner.failures == 0
