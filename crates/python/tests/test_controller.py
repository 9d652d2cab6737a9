"""Controller: every controller of paper.toml updates to a finite torque of
the right shape; PD in closed form; telemetry; reset."""

import numpy as np
import pytest

import ratfc

SAMPLE = dict(
    q=[0.09, -0.09],
    qd=[0.0, 0.0],
    q_des=[0.0, 0.0],
    qd_des=[0.1, 0.1],
    qdd_des=[0.0, 0.0],
)


def update(c, t=0.0, **changes):
    s = {**SAMPLE, **changes}
    return c.update(t, s["q"], s["qd"], s["q_des"], s["qd_des"], s["qdd_des"])


def test_names(paper):
    assert ratfc.controller_names(paper) == ["pd", "computed-torque", "rbf", "cmac", "rcmac", "tfcmac"]


@pytest.mark.parametrize("name", ["pd", "computed-torque", "rbf", "cmac", "rcmac", "tfcmac"])
def test_update_gives_a_finite_torque(paper, name):
    c = ratfc.Controller.from_scenario(paper, name)
    assert (c.name, c.dof, c.sample_time) == (name, 2, 0.001)
    for k in range(5):
        tau = update(c, t=k * c.sample_time)
        assert isinstance(tau, np.ndarray) and tau.dtype == np.float64 and tau.shape == (2,)
        assert np.all(np.isfinite(tau))
    tel = c.telemetry()
    assert set(tel) == {"alpha", "f_hat", "u_r", "saturated", "param_norm"}
    np.testing.assert_allclose(tel["alpha"], [0.1 + 40 * -0.09, 0.1 + 40 * 0.09], atol=1e-12)
    assert tel["saturated"] is False
    if name == "pd":
        assert tel["f_hat"] is None and tel["param_norm"] is None
    elif name == "computed-torque":  # f̂ is the exact model term, nothing adapts
        assert tel["f_hat"].shape == (2,) and tel["param_norm"] is None
    else:
        assert tel["f_hat"].shape == (2,) and tel["param_norm"] > 0


def test_pd_in_closed_form(paper):
    pd = ratfc.Controller.from_scenario(paper, "pd")
    # τ = K_v (ė + Λ e), K_v = 20, Λ = 40 (the paper's gains)
    np.testing.assert_allclose(update(pd), [20 * (0.1 + 40 * -0.09), 20 * (0.1 + 40 * 0.09)], atol=1e-12)


def test_reset_restores_the_initial_parameters(paper):
    fresh = ratfc.Controller.from_scenario(paper, "tfcmac")
    first = update(fresh)
    c = ratfc.Controller.from_scenario(paper, "tfcmac")
    for k in range(50):
        update(c, t=k * 1e-3, q=[0.2, -0.3], qd=[1.0, -1.0])
    norm_after = c.telemetry()["param_norm"]
    assert norm_after != fresh.telemetry()["param_norm"]
    c.reset()
    np.testing.assert_array_equal(update(c), first)
    assert c.telemetry()["param_norm"] == fresh.telemetry()["param_norm"]


def test_period_keyword(paper):
    a = ratfc.Controller.from_scenario(paper, "tfcmac")
    b = ratfc.Controller.from_scenario(paper, "tfcmac")
    for k in range(3):
        ta = update(a, t=k * 1e-3)
        tb = b.update(k * 1e-3, *SAMPLE.values(), period=1e-3)
        np.testing.assert_array_equal(ta, tb)
    c = ratfc.Controller.from_scenario(paper, "tfcmac")
    update(c)
    # a longer period is a larger adaptation step
    c2 = ratfc.Controller.from_scenario(paper, "tfcmac")
    c2.update(0.0, *SAMPLE.values(), period=1e-2)
    assert c.telemetry()["param_norm"] != c2.telemetry()["param_norm"]
