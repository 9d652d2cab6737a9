"""run: a 1 s paper run, its trace, and its metrics against the `sim`
command's on the same scenario."""

import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import ratfc
from conftest import ROOT

SIGNALS = ["q", "dq", "q_des", "dq_des", "e", "alpha", "tau", "f_hat", "f_star"]


def test_one_controller_trace(short_paper):
    r = ratfc.run(short_paper, "tfcmac")
    assert r["controller"] == "tfcmac" and r["dof"] == 2
    k = 1001  # N + 1 samples of 1 ms over 1 s
    np.testing.assert_allclose(r["t"], np.arange(k) * 1e-3, rtol=0, atol=1e-12)
    for key in SIGNALS:
        assert r[key].shape == (k, 2) and r[key].dtype == np.float64, key
    assert r["l1"].shape == (k,) and r["param_norm"].shape == (k,)
    np.testing.assert_array_equal(r["saturated_samples"], [0, 0])
    np.testing.assert_allclose(r["e"], r["q_des"] - r["q"], rtol=0, atol=1e-15)
    np.testing.assert_allclose(r["q"][0], [0.09, -0.09])
    m = r["metrics"]
    assert m["samples"] == k
    # rmse_q = sqrt(mean(e²)) over the samples
    np.testing.assert_allclose(m["rmse_q"], np.sqrt(np.mean(r["e"] ** 2, axis=0)), rtol=1e-12)
    assert m["final_param_norm"] == r["param_norm"][-1]


def test_non_adaptive_controller_has_no_approximator_signals(short_paper):
    r = ratfc.run(short_paper, "pd")
    assert r["f_hat"] is None and r["param_norm"] is None
    assert r["metrics"]["final_param_norm"] is None


def test_all_controllers(short_paper):
    every = ratfc.run(short_paper)
    assert list(every) == ratfc.controller_names(short_paper)
    one = ratfc.run(short_paper, "tfcmac")
    for key in SIGNALS + ["t", "l1", "param_norm"]:
        np.testing.assert_array_equal(every["tfcmac"][key], one[key])
    np.testing.assert_array_equal(every["tfcmac"]["metrics"]["rmse_q"], one["metrics"]["rmse_q"])


def sim_command():
    """How to run the `sim` command: $RATFC_SIM (a built `sim` binary, e.g.
    target/debug/sim after `cargo test --workspace`), or `cargo run`."""
    if os.environ.get("RATFC_SIM"):
        return [str(Path(os.environ["RATFC_SIM"]).resolve())]
    if shutil.which("cargo") is None:
        pytest.skip("neither RATFC_SIM nor cargo: cannot run the `sim` command")
    return ["cargo", "run", "--quiet", "-p", "sim-cli", "--"]


@pytest.mark.parametrize("name", ["tfcmac", "pd"])
def test_metrics_equal_the_sim_commands(short_paper, tmp_path, name):
    out = tmp_path / "out"
    subprocess.run(
        sim_command() + ["--quiet", "run", str(short_paper), "--controller", name, "--out", str(out)],
        cwd=ROOT,
        check=True,
        timeout=1200,
    )
    expected = json.loads((out / f"{name}.json").read_text())["metrics"]
    got = ratfc.run(short_paper, name)["metrics"]
    assert set(got) == set(expected)
    for key, value in expected.items():
        if value is None or isinstance(value, int):
            assert got[key] == value, key
        else:
            np.testing.assert_allclose(got[key], value, rtol=0, atol=1e-12, err_msg=key)


def test_write_arm_scenario_writes_what_sim_init_writes(tmp_path, panda_urdf):
    """The scenario of a URDF arm: the same text as `sim init`, every
    controller runs on it, and bad input raises naming what is wrong."""
    out = tmp_path / "arm" / "panda.toml"
    path = ratfc.write_arm_scenario(panda_urdf, out, tip="panda_link7")
    assert Path(path) == out and out.exists()
    assert ratfc.controller_names(out) == ["pd", "computed-torque", "rbf", "cmac", "rcmac", "tfcmac"]
    r = ratfc.run(out, "pd")
    assert r["dof"] == 7 and np.all(np.isfinite(r["metrics"]["rmse_q"]))
    other = tmp_path / "arm" / "cli.toml"
    subprocess.run(
        sim_command() + ["--quiet", "init", str(panda_urdf), "--tip", "panda_link7", "-o", str(other)],
        cwd=ROOT,
        check=True,
        timeout=1200,
    )
    assert other.read_text() == out.read_text()
    with pytest.raises(ratfc.RatfcError, match="exists"):
        ratfc.write_arm_scenario(panda_urdf, out)
    ratfc.write_arm_scenario(panda_urdf, out, tip="panda_link7", overwrite=True)
    with pytest.raises(ratfc.RatfcError, match="nowhere"):
        ratfc.write_arm_scenario(panda_urdf, tmp_path / "x.toml", tip="nowhere")
    with pytest.raises(FileNotFoundError):
        ratfc.write_arm_scenario(tmp_path / "missing.urdf", tmp_path / "y.toml")
    with pytest.raises(ratfc.RatfcError, match="locked"):
        ratfc.write_arm_scenario(panda_urdf, tmp_path / "z.toml", locked={"panda_joint1": float("nan")})
    assert not (tmp_path / "x.toml").exists() and not (tmp_path / "z.toml").exists()
