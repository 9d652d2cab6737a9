"""The Panda on MuJoCo: our M(q) and V(q, q̇) q̇ + G(q) against MuJoCo's
mj_fullM and qfrc_bias on the same URDF, and the RATFC controller closed
loop on MuJoCo against the same run in our own simulator."""

import importlib.util
import math

import numpy as np
import pytest

import ratfc
from conftest import ROOT

mujoco = pytest.importorskip("mujoco")

EXAMPLE = ROOT / "crates" / "python" / "examples" / "mujoco_panda.py"


def example():
    spec = importlib.util.spec_from_file_location("mujoco_panda", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def mj():
    return example()


@pytest.fixture(scope="module")
def models(mj):
    model = mj.load_model()
    chain = ratfc.Chain.from_urdf(mj.URDF, base="panda_link0", tip="panda_link7")
    return model, chain


# Tolerances. Both sides read the same URDF numbers in float64; MuJoCo's
# compiler then diagonalises each link's inertia tensor (principal axes and
# a quaternion) and fuses the fixed hand into panda_link7, and evaluates M
# and the bias by its own recursive algorithms (CRB, RNE) in another frame
# convention. What is left is rounding: at 25 random states the largest
# differences are 5e-15 (M) and 4e-14 N m (bias), so the bounds below leave
# a factor of about 200 for other compilers and CPUs. Armature (0 here; MuJoCo adds it to diag M), damping (passive
# forces are outside qfrc_bias) and the integrator (not involved in M or
# the bias) are set in `load_model` so that nothing else differs. A change
# of an inertia by 1e-6 (a unit or a rounding slip in the conversion) is
# well above these bounds.
M_TOL = 1e-12  # kg m², absolute; the largest entry of M is about 3
BIAS_TOL = 1e-11  # N m, absolute; |G| reaches about 30 N m


def random_states(model, rng, count):
    lo, hi = model.jnt_range[:, 0], model.jnt_range[:, 1]
    for _ in range(count):
        yield rng.uniform(lo, hi), rng.uniform(-2.0, 2.0, model.nv)


def test_the_model_is_the_urdfs_arm(models):
    model, chain = models
    assert model.nq == model.nv == chain.dof == 7
    names = [model.joint(i).name for i in range(model.njnt)]
    assert names == chain.joint_names
    assert model.opt.timestep == 1e-3 and np.all(model.dof_armature == 0)
    # the hand (0.73 kg) is fused into panda_link7, as `sim` merges it
    assert model.body("panda_link7").mass[0] == pytest.approx(0.73552 + 0.73, abs=1e-3)


def test_inertia_and_bias_agree_with_mujoco(models):
    model, chain = models
    data = mujoco.MjData(model)
    rng = np.random.default_rng(15)
    worst_m = worst_b = 0.0
    for q, qd in random_states(model, rng, 25):
        data.qpos[:], data.qvel[:] = q, qd
        mujoco.mj_forward(model, data)
        m = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, data, m)
        bias = chain.coriolis(q, qd) @ qd + chain.gravity(q)
        worst_m = max(worst_m, np.abs(chain.inertia(q) - m).max())
        worst_b = max(worst_b, np.abs(bias - data.qfrc_bias).max())
        np.testing.assert_allclose(chain.inertia(q), m, rtol=0, atol=M_TOL)
        np.testing.assert_allclose(bias, data.qfrc_bias, rtol=0, atol=BIAS_TOL)
    print(f"largest |ΔM| = {worst_m:.2e}, largest |Δbias| = {worst_b:.2e}")


def test_the_comparison_catches_a_different_model(models, mj):
    """The check fails on a wrong input: armature 1e-3 on one joint."""
    model, chain = models
    other = mj.load_model()
    other.dof_armature[3] = 1e-3
    data = mujoco.MjData(other)
    data.qpos[:] = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
    mujoco.mj_forward(other, data)
    m = np.zeros((other.nv, other.nv))
    mujoco.mj_fullM(other, data, m)
    assert np.abs(chain.inertia(data.qpos) - m).max() > 100 * M_TOL


def test_forward_dynamics_agree_with_mujoco(models):
    model, chain = models
    data = mujoco.MjData(model)
    rng = np.random.default_rng(16)
    for q, qd in random_states(model, rng, 5):
        tau = rng.uniform(-5, 5, model.nv)
        data.qpos[:], data.qvel[:], data.qfrc_applied[:] = q, qd, tau
        mujoco.mj_forward(model, data)
        # MuJoCo's qacc includes the joint damping; ours is the rigid body
        tau_net = tau - model.dof_damping * qd
        np.testing.assert_allclose(chain.forward_dynamics(q, qd, tau_net), data.qacc, rtol=1e-7, atol=1e-7)


def test_pd_closed_loop_on_mujoco_is_our_simulators_run(mj):
    """The loop itself (sampling, zero-order hold, RK4 step, clipping) is
    the same: with PD, which damps every difference, the error traces agree
    to rounding over the whole 5 s."""
    on_mujoco, in_sim = mj.closed_loop("pd", 5.0), mj.ours("pd", 5.0)
    np.testing.assert_allclose(on_mujoco["e"], in_sim["e"], rtol=0, atol=1e-12)


def test_ratfc_closed_loop_on_mujoco_tracks_as_in_our_simulator(mj):
    duration = 5.0
    on_mujoco = mj.closed_loop("tfcmac", duration)
    in_sim = mj.ours("tfcmac", duration)
    ours = in_sim["metrics"]["rmse_q"]
    assert in_sim["metrics"]["samples"] == on_mujoco["e"].shape[0] == 5001
    assert np.all(np.isfinite(on_mujoco["rmse_q"]))
    # The same plant and loop: the traces agree to rounding at first ...
    np.testing.assert_allclose(on_mujoco["e"][:300], in_sim["e"][:300], rtol=0, atol=1e-12)
    # ... but the adaptive loop (large learning rates) amplifies a rounding
    # difference about tenfold every 50 ms until it saturates near 1e-5 rad,
    # so the RMSE agree to 0.1 % on the joints that move (RMSE 1e-2 to
    # 7e-2 rad) and to 1e-5 rad absolute on joint 7 (RMSE 1.6e-4 rad).
    np.testing.assert_allclose(on_mujoco["rmse_q"], ours, rtol=2e-3, atol=3e-5)
