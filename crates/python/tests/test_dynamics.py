"""Chain: known values of the paper's arm, symmetry of M, and forward
dynamics inverted by inverse dynamics on the paper arm and the Panda."""

import math

import numpy as np
import pytest

import ratfc

# Eq. (30): point masses at the link ends.
L1, L2, M1, M2, G = 1.0, 1.0, 0.8, 2.3, 9.8


def closed_form_inertia(q):
    c2 = math.cos(q[1])
    m11 = (M1 + M2) * L1**2 + M2 * L2**2 + 2 * M2 * L1 * L2 * c2
    m12 = M2 * L2**2 + M2 * L1 * L2 * c2
    return np.array([[m11, m12], [m12, M2 * L2**2]])


def closed_form_bias(q, qd):
    """V(q, q̇) q̇ + G(q) of the two-link arm."""
    h = M2 * L1 * L2 * math.sin(q[1])
    c1, c12 = math.cos(q[0]), math.cos(q[0] + q[1])
    vqd = np.array([-h * (2 * qd[0] * qd[1] + qd[1] ** 2), h * qd[0] ** 2])
    g = np.array([(M1 + M2) * G * L1 * c1 + M2 * G * L2 * c12, M2 * G * L2 * c12])
    return vqd + g


def random_states(rng, n, count=20):
    for _ in range(count):
        yield rng.uniform(-math.pi, math.pi, n), rng.uniform(-2, 2, n), rng.uniform(-20, 20, n)


@pytest.fixture
def arm():
    return ratfc.Chain.paper_arm()


def test_paper_arm_inertia_at_zero_in_closed_form(arm):
    m = arm.inertia(np.zeros(2))
    assert m.dtype == np.float64 and m.shape == (2, 2)
    # M(0) = [[(m1 + m2) l1² + m2 l2² + 2 m2 l1 l2, m2 l2² + m2 l1 l2], [., m2 l2²]]
    np.testing.assert_allclose(m, [[10.0, 4.6], [4.6, 2.3]], rtol=0, atol=1e-12)


def test_paper_arm_terms_match_the_closed_form(arm):
    rng = np.random.default_rng(1)
    for q, qd, _ in random_states(rng, 2):
        np.testing.assert_allclose(arm.inertia(q), closed_form_inertia(q), rtol=0, atol=1e-12)
        bias = arm.coriolis(q, qd) @ qd + arm.gravity(q)
        np.testing.assert_allclose(bias, closed_form_bias(q, qd), rtol=0, atol=1e-10)


def test_gravity_of_the_horizontal_arm(arm):
    np.testing.assert_allclose(arm.gravity([0.0, 0.0]), [(M1 + M2) * G * L1 + M2 * G * L2, M2 * G * L2], atol=1e-12)


@pytest.mark.parametrize("which", ["paper", "panda"])
def test_inertia_is_symmetric_positive_definite(which, panda_urdf):
    chain = ratfc.Chain.paper_arm() if which == "paper" else ratfc.Chain.from_urdf(panda_urdf)
    rng = np.random.default_rng(2)
    for q, _, _ in random_states(rng, chain.dof):
        m = chain.inertia(q)
        assert m.shape == (chain.dof, chain.dof)
        np.testing.assert_allclose(m, m.T, rtol=0, atol=1e-12)
        assert np.linalg.eigvalsh(m).min() > 0


@pytest.mark.parametrize("which", ["paper", "panda"])
def test_inverse_dynamics_inverts_forward_dynamics(which, panda_urdf):
    chain = ratfc.Chain.paper_arm() if which == "paper" else ratfc.Chain.from_urdf(panda_urdf)
    rng = np.random.default_rng(3)
    for q, qd, tau in random_states(rng, chain.dof):
        qdd = chain.forward_dynamics(q, qd, tau)
        assert qdd.shape == (chain.dof,) and np.all(np.isfinite(qdd))
        back = chain.inverse_dynamics(q, qd, qdd)
        np.testing.assert_allclose(back, tau, rtol=1e-9, atol=1e-9)
        # and M q̈ + V q̇ + G is the same sum
        direct = chain.inertia(q) @ qdd + chain.coriolis(q, qd) @ qd + chain.gravity(q)
        np.testing.assert_allclose(direct, tau, rtol=1e-9, atol=1e-9)


def test_urdf_options(panda_urdf):
    panda = ratfc.Chain.from_urdf(panda_urdf)
    assert panda.dof == 7
    assert panda.joint_names == [f"panda_joint{i}" for i in range(1, 8)]
    # Locking the last joint leaves six; zero gravity removes G.
    six = ratfc.Chain.from_urdf(panda_urdf, locked={"panda_joint7": 0.3}, gravity=[0.0, 0.0, 0.0])
    assert six.dof == 6 and "panda_joint7" not in six.joint_names
    np.testing.assert_array_equal(six.gravity(np.zeros(6)), np.zeros(6))
    assert ratfc.Chain.paper_arm().joint_names is None


def test_input_forms_give_the_same_values(arm):
    """float64 arrays are read in place, other inputs converted: same result."""
    q = np.array([0.3, -0.7, 0.0, 0.0])
    expected = arm.inertia(np.ascontiguousarray(q[:2]))
    for form in ([0.3, -0.7], (0.3, -0.7), q[:2]):
        np.testing.assert_array_equal(arm.inertia(form), expected)
    strided = np.array([0.3, 99.0, -0.7, 99.0])[::2]
    assert not strided.flags["C_CONTIGUOUS"]
    np.testing.assert_array_equal(arm.inertia(strided), expected)
    np.testing.assert_array_equal(arm.inertia(np.array([0, 1])), arm.inertia([0.0, 1.0]))
