"""Controller.from_config: keyword arguments that mirror a scenario's
[[controllers]] table, parsed and checked by sim; bad keys raise naming them."""

import numpy as np
import pytest

import ratfc
from conftest import write_scenario

GAINS = {"kv": [20.0, 20.0], "lambda": [40.0, 40.0], "mu": 0.3}
SAMPLE = ([0.09, -0.09], [0.0, 0.0], [0.0, 0.0], [0.1, 0.1], [0.0, 0.0])


def drive(c, steps=20):
    """τ of `steps` updates on a fixed sample (the adaptive laws move θ)."""
    return np.array([c.update(k * 1e-3, *SAMPLE) for k in range(steps)])


@pytest.mark.parametrize("name", ["pd", "computed-torque", "rbf", "cmac", "rcmac", "tfcmac"])
def test_the_scenarios_table_as_keywords_is_the_same_controller(paper, name):
    """Every key of the paper's controller, given as keywords, builds the
    controller from_scenario builds: the same torques, bit for bit."""
    import tomllib

    table = next(c for c in tomllib.loads(paper.read_text())["controllers"] if c["name"] == name)
    keys = {k: v for k, v in table.items() if k not in ("name", "kind")}
    fresh = ratfc.Controller.from_config(paper, table["kind"], name=f"{name}-copy", **keys)
    assert fresh.name == f"{name}-copy"
    np.testing.assert_array_equal(drive(fresh), drive(ratfc.Controller.from_scenario(paper, name)))


def test_none_is_the_paper_scenario(paper):
    a = ratfc.Controller.from_config(None, "pd", gains=GAINS)
    b = ratfc.Controller.from_config(paper, "pd", gains=GAINS)
    assert (a.name, a.dof, a.sample_time) == ("pd", 2, 0.001)
    np.testing.assert_array_equal(drive(a), drive(b))
    np.testing.assert_allclose(a.update(0.0, *SAMPLE), [20 * (0.1 + 40 * -0.09), 20 * (0.1 + 40 * 0.09)], atol=1e-12)


def test_keys_lay_over_the_scenarios_controller_of_that_name(paper, tmp_path):
    """name="tfcmac" with rates={...} is paper.toml's tfcmac with those rates
    changed, as a scenario that extends paper.toml would have it."""
    over = ratfc.Controller.from_config(paper, name="tfcmac", rates={"consequents": 2e4})
    toml = write_scenario(tmp_path, "rates.toml", '[[controllers]]\nname = "tfcmac"\n[controllers.rates]\nconsequents = 2e4\n')
    np.testing.assert_array_equal(drive(over), drive(ratfc.Controller.from_scenario(toml, "tfcmac")))
    assert not np.array_equal(drive(over), drive(ratfc.Controller.from_scenario(paper, "tfcmac")))


def test_approximator_kind_shorthand(paper):
    """kind="tfcmac" is kind="neural" with approximator={"tfcmac": ...}."""
    import tomllib

    t = next(c for c in tomllib.loads(paper.read_text())["controllers"] if c["name"] == "tfcmac")
    short = ratfc.Controller.from_config(
        None, "tfcmac", name="short", gains=t["gains"], input=t["input"], rates=t["rates"],
        options=t["options"], approximator=t["approximator"]["tfcmac"],
    )
    np.testing.assert_array_equal(drive(short), drive(ratfc.Controller.from_scenario(paper, "tfcmac")))


def test_numpy_values_are_accepted():
    gains = {"kv": np.array([20.0, 20.0]), "lambda": np.full(2, 40.0), "mu": np.float64(0.3)}
    np.testing.assert_array_equal(drive(ratfc.Controller.from_config(None, "pd", gains=gains)),
                                  drive(ratfc.Controller.from_config(None, "pd", gains=GAINS)))


def test_kind_starts_afresh_where_name_lays_over(paper):
    """With kind, nothing is inherited from the scenario's controller of
    that name: a tfcmac with only some of its approximator's keys is refused."""
    with pytest.raises(ratfc.RatfcError, match=r"controllers\[5\]\.approximator\.tfcmac: missing field `layers`"):
        ratfc.Controller.from_config(paper, "tfcmac", gains=GAINS, approximator={"ranges": [[0.0, 1.0]]})
    # a new name is appended after the scenario's six
    with pytest.raises(ratfc.RatfcError, match=r"controllers\[6\]\.gains"):
        ratfc.Controller.from_config(paper, "pd", name="other", gains={"kv": [1.0]})


def test_the_panda_scenario(panda_scenario):
    c = ratfc.Controller.from_config(panda_scenario, name="tfcmac", rates={"consequents": 10.0})
    assert c.dof == 7


@pytest.mark.parametrize(
    "kwargs, pattern",
    [
        (dict(kind="pd", gainz=GAINS), r"controllers\[0\]\.gainz: unknown field `gainz`, expected one of"),
        (dict(name="tfcmac", rates={"consequentz": 1.0}), r"controllers\[5\]\.rates\.consequentz: unknown field `consequentz`"),
        (dict(name="tfcmac", approximator={"tfcmac": {"layers": -1}}), r"controllers\[5\]\.approximator\.tfcmac\.layers: invalid value: integer `-1`"),
        (dict(kind="bogus", gains=GAINS), r"controllers\[6\]\.kind: unknown variant `bogus`"),
        (dict(kind="pd"), r"controllers\[0\]: missing field `gains`"),
        (dict(kind="pd", name="pd2", gains={**GAINS, "kv": [20.0]}), r"controllers\[6\]\.gains"),
        (dict(kind="pd", gains={**GAINS, "mu": float("nan")}), r"argument `gains\.mu`: non-finite value NaN"),
        (dict(kind="pd", gains={**GAINS, "kv": [20.0, None]}), r"argument `gains\.kv\[1\]`: a value of type NoneType is not a scenario value"),
        (dict(kind="pd", gains={1: 2.0}), r"argument `gains`: keys must be strings"),
        (dict(kind="pd", name="Bad Name", gains=GAINS), r"controllers\[6\]\.name"),
        (dict(kind="tfcmac", gains=GAINS, rates={"consequents": 1.0}, approximator={"ranges": [[0.0, 1.0]]}), r"controllers\[5\]\.approximator\.tfcmac"),
        (dict(), r"argument `kind`: required unless `name` names a controller"),
        (dict(name="nope"), r"argument `kind`: required for a new controller \(the scenario has no `nope`; it has: pd, computed-torque"),
    ],
)
def test_bad_keys_raise_naming_the_key(paper, kwargs, pattern):
    with pytest.raises(ratfc.RatfcError, match=pattern):
        ratfc.Controller.from_config(paper, **kwargs)


def test_bad_scenario_argument(tmp_path):
    with pytest.raises(FileNotFoundError, match="missing.toml"):
        ratfc.Controller.from_config(tmp_path / "missing.toml", "pd", gains=GAINS)
    with pytest.raises(TypeError):
        ratfc.Controller.from_config(None, 3, gains=GAINS)
