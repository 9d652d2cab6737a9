"""Bad input: a Python exception naming the argument and the problem, never
a crash; the error classes."""

import numpy as np
import pytest

import ratfc
from conftest import write_scenario

GOOD = [[0.09, -0.09], [0.0, 0.0], [0.0, 0.0], [0.1, 0.1], [0.0, 0.0]]
UPDATE_ARGS = ["q", "qd", "q_des", "qd_des", "qdd_des"]


@pytest.fixture
def arm():
    return ratfc.Chain.paper_arm()


@pytest.fixture
def tfcmac(paper):
    return ratfc.Controller.from_scenario(paper, "tfcmac")


def test_error_classes():
    assert issubclass(ratfc.RatfcError, ValueError)
    assert issubclass(ratfc.RunFailed, RuntimeError)
    assert issubclass(ratfc.InternalError, RuntimeError)
    assert not issubclass(ratfc.InternalError, ratfc.RatfcError)


@pytest.mark.parametrize(
    "value, problem",
    [
        ([0.0, 0.0, 0.0], "expected 2 values, got 3"),
        ([0.0], "expected 2 values, got 1"),
        (np.zeros((2, 2)), r"expected a 1-D array, got shape \(2, 2\)"),
        (np.float64(1.0), "expected a sequence of floats"),
        ([0.0, np.nan], "non-finite value at index 1: NaN"),
        (np.array([np.inf, 0.0]), "non-finite value at index 0: inf"),
        ("ab", "expected a sequence of floats, got str"),
        (["a", 1.0], "expected a sequence of floats, got list"),
        ([1j, 0.0], "expected a sequence of floats, got list"),
        (None, "expected a sequence of floats, got NoneType"),
        (np.array(["a", "b"]), "expected a sequence of floats, got ndarray"),
    ],
)
def test_dynamics_arguments(arm, value, problem):
    with pytest.raises(ratfc.RatfcError, match=f"argument `q`: {problem}"):
        arm.inertia(value)
    with pytest.raises(ratfc.RatfcError, match=f"argument `qd`: {problem}"):
        arm.coriolis([0.0, 0.0], value)
    with pytest.raises(ratfc.RatfcError, match=f"argument `tau`: {problem}"):
        arm.forward_dynamics([0.0, 0.0], [0.0, 0.0], value)
    with pytest.raises(ratfc.RatfcError, match=f"argument `qdd`: {problem}"):
        arm.inverse_dynamics([0.0, 0.0], [0.0, 0.0], value)


@pytest.mark.parametrize("index", range(5))
@pytest.mark.parametrize("bad, problem", [([0.0, np.nan], "non-finite value at index 1"), ([0.0] * 3, "expected 2 values, got 3"), ("x", "expected a sequence")])
def test_update_arguments_leave_the_controller_unchanged(paper, tfcmac, index, bad, problem):
    args = list(GOOD)
    args[index] = bad
    with pytest.raises(ratfc.RatfcError, match=f"argument `{UPDATE_ARGS[index]}`: {problem}"):
        tfcmac.update(0.0, *args)
    fresh = ratfc.Controller.from_scenario(paper, "tfcmac")
    np.testing.assert_array_equal(tfcmac.update(0.0, *GOOD), fresh.update(0.0, *GOOD))


def test_update_scalars(tfcmac):
    with pytest.raises(ratfc.RatfcError, match="argument `t`: non-finite value NaN"):
        tfcmac.update(float("nan"), *GOOD)
    with pytest.raises(ratfc.RatfcError, match="argument `period`: non-finite value inf"):
        tfcmac.update(0.0, *GOOD, period=float("inf"))
    with pytest.raises(ratfc.RatfcError, match="invalid controller period -0.001"):
        tfcmac.update(0.0, *GOOD, period=-1e-3)
    with pytest.raises(TypeError, match="'t'"):
        tfcmac.update("now", *GOOD)


def test_missing_files_name_the_file(tmp_path, panda_urdf):
    missing = tmp_path / "nope.toml"
    for call in (lambda: ratfc.run(missing), lambda: ratfc.Controller.from_scenario(missing, "pd"), lambda: ratfc.controller_names(missing)):
        with pytest.raises(FileNotFoundError, match="nope.toml"):
            call()
    with pytest.raises(FileNotFoundError, match="nope.urdf"):
        ratfc.Chain.from_urdf(tmp_path / "nope.urdf")


def test_unknown_controller_lists_the_names(paper):
    pattern = r"no controller named `nope` in the scenario \(available: pd, computed-torque, rbf, cmac, rcmac, tfcmac\)"
    with pytest.raises(ratfc.RatfcError, match=pattern):
        ratfc.Controller.from_scenario(paper, "nope")
    with pytest.raises(ratfc.RatfcError, match=pattern):
        ratfc.run(paper, "nope")


def test_unknown_keyword_arguments(paper, panda_urdf, tfcmac):
    with pytest.raises(TypeError, match="unexpected keyword argument 'bse'"):
        ratfc.Chain.from_urdf(panda_urdf, bse="panda_link0")
    with pytest.raises(TypeError, match="unexpected keyword argument 'controler'"):
        ratfc.run(paper, controler="pd")
    with pytest.raises(TypeError, match="unexpected keyword argument 'dt'"):
        tfcmac.update(0.0, *GOOD, dt=1e-3)


def test_invalid_scenario_names_the_key(tmp_path):
    bad = write_scenario(tmp_path, "bad.toml", "sample_time = -1.0\n")
    with pytest.raises(ratfc.RatfcError, match="bad.toml.*sample_time"):
        ratfc.run(bad)
    typo = write_scenario(tmp_path, "typo.toml", "duraton = 1.0\n")
    with pytest.raises(ratfc.RatfcError, match="duraton"):
        ratfc.Controller.from_scenario(typo, "pd")


def test_invalid_urdf_options(panda_urdf):
    with pytest.raises(ratfc.RatfcError, match="panda.urdf.*no_such_link"):
        ratfc.Chain.from_urdf(panda_urdf, tip="no_such_link")
    with pytest.raises(ratfc.RatfcError, match="argument `gravity`: expected 3 values, got 2"):
        ratfc.Chain.from_urdf(panda_urdf, gravity=[0.0, 0.0])
    with pytest.raises(ratfc.RatfcError, match=r"argument `locked\[\"panda_joint7\"\]`: non-finite"):
        ratfc.Chain.from_urdf(panda_urdf, locked={"panda_joint7": float("nan")})


def test_a_run_that_stops_raises_run_failed(tmp_path):
    tight = write_scenario(tmp_path, "tight.toml", "duration = 1.0\n[faults]\nerror_bound = 0.05\n")
    with pytest.raises(ratfc.RunFailed, match="controller `pd`"):
        ratfc.run(tight, "pd")


def test_a_panic_becomes_internal_error():
    with pytest.raises(ratfc.InternalError, match="deliberate panic"):
        ratfc._panic_for_tests()
    # the interpreter and the module still work
    assert ratfc.Chain.paper_arm().dof == 2
