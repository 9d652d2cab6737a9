"""ratfc.sweep: per-sample metrics as arrays and sim's summary; the same
numbers for any thread count and as the `sim sweep` command's."""

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

import ratfc
from conftest import ROOT, write_scenario
from test_run import sim_command

SHORT = Path(__file__).resolve().parent / "data" / "sweep-short.toml"


def test_shapes_and_summary():
    s = ratfc.sweep(SHORT, 4, 11)
    assert (s["seed"], s["samples"]) == (11, 4)
    assert s["params"] == ["plant.model.two_link.m2", "initial_state.q[0]"]
    assert s["values"].shape == (4, 2) and s["values"].dtype == np.float64
    assert np.all((s["values"][:, 0] >= 1.84) & (s["values"][:, 0] <= 2.76))
    assert list(s["controllers"]) == ["pd", "tfcmac"]
    for name, c in s["controllers"].items():
        assert c["rmse"].shape == (4,) and c["rmse_q"].shape == (4, 2) and c["rms_tau"].shape == (4, 2)
        assert c["ok"].dtype == np.bool_ and c["ok"].all() and c["failure"] == [None] * 4
        # the joint-averaged RMSE of the per-joint RMSE
        np.testing.assert_allclose(c["rmse"], np.sqrt(np.mean(c["rmse_q"] ** 2, axis=1)), rtol=1e-15)
        stats = s["summary"]["controllers"][name]
        assert (stats["ok"], stats["failures"]) == (4, 0)
        np.testing.assert_allclose(stats["mean_rmse"], c["rmse"].mean(), rtol=1e-14)
        assert stats["worst_rmse"] == c["rmse"].max() and stats["worst_sample"] == int(c["rmse"].argmax())
    assert s["summary"]["failure_count"] == 0 and s["summary"]["failed"] == []


def test_seed_decides_and_threads_do_not():
    one = ratfc.sweep(SHORT, 4, 11, threads=1)
    two = ratfc.sweep(SHORT, 4, 11, threads=2)
    again = ratfc.sweep(SHORT, 4, 11)
    other = ratfc.sweep(SHORT, 4, 12)
    for r in (two, again):
        np.testing.assert_array_equal(r["values"], one["values"])
        for name in one["controllers"]:
            np.testing.assert_array_equal(r["controllers"][name]["rmse_q"], one["controllers"][name]["rmse_q"])
    assert not np.array_equal(other["values"], one["values"])
    # sample i is a function of (seed, i): a longer sweep starts with the same samples
    np.testing.assert_array_equal(ratfc.sweep(SHORT, 6, 11)["values"][:4], one["values"])


def test_failed_samples_are_marked(tmp_path):
    tight = write_scenario(
        tmp_path, "tight.toml",
        'duration = 0.2\n[faults]\nerror_bound = 0.1\n[sweep]\ncontrollers = ["pd"]\n'
        '[[sweep.params]]\nkey = "initial_state.q[0]"\ndist = { uniform = [0.0, 0.2] }\n',
    )
    s = ratfc.sweep(tight, 8, 3)
    pd = s["controllers"]["pd"]
    failed = ~pd["ok"]
    assert failed.any() and pd["ok"].any()
    assert np.all(np.isnan(pd["rmse"][failed])) and np.all(np.isnan(pd["rmse_q"][failed]))
    assert np.all(np.isfinite(pd["rmse"][~failed]))
    assert all((f is None) == ok for f, ok in zip(pd["failure"], pd["ok"]))
    summary = s["summary"]
    assert summary["failure_count"] == int(failed.sum()) == summary["controllers"]["pd"]["failures"]
    assert [f[0] for f in summary["failed"]] == list(np.flatnonzero(failed))


def test_equals_the_sim_commands_summary(tmp_path):
    out = tmp_path / "out"
    subprocess.run(
        sim_command() + ["--quiet", "sweep", str(SHORT), "-n", "4", "--seed", "11", "-j", "1", "--out", str(out)],
        cwd=ROOT, check=True, timeout=1200,
    )
    expected = json.loads((out / "summary.json").read_text())
    got = ratfc.sweep(SHORT, 4, 11)["summary"]
    assert [c["controller"] for c in expected["controllers"]] == list(got["controllers"])
    for c in expected["controllers"]:
        mine = got["controllers"][c["controller"]]
        for key, value in c.items():
            if key != "controller":
                assert mine[key] == pytest.approx(value, rel=1e-15), key
    assert expected["failure_count"] == got["failure_count"]


def test_bad_arguments(paper, tmp_path):
    with pytest.raises(ratfc.RatfcError, match="has no \\[sweep\\] table"):
        ratfc.sweep(paper, 2, 0)
    with pytest.raises(ratfc.RatfcError, match="samples.*at least 1"):
        ratfc.sweep(SHORT, 0, 0)
    with pytest.raises(ratfc.RatfcError, match="argument `threads`: must be at least 1"):
        ratfc.sweep(SHORT, 2, 0, threads=0)
    with pytest.raises(FileNotFoundError, match="missing.toml"):
        ratfc.sweep(tmp_path / "missing.toml", 2, 0)
    with pytest.raises(OverflowError, match="samples"):
        ratfc.sweep(SHORT, -1, 0)
    with pytest.raises(TypeError, match="seed"):
        ratfc.sweep(SHORT, 2, "seven")
