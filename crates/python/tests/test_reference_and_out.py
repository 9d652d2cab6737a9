"""Reference (a scenario's q_d(t)) and update(out=): values, bad input."""

import math

import numpy as np
import pytest

import ratfc

SAMPLE = [np.array(v) for v in ([0.09, -0.09], [0.0, 0.0], [0.0, 0.0], [0.1, 0.1], [0.0, 0.0])]


def test_paper_reference_is_the_sine(paper):
    r = ratfc.Reference.from_scenario(paper)
    assert r.dof == 2
    for t in (0.0, 0.3, 2.0):
        q, qd, qdd = r.sample(t)
        assert q.shape == qd.shape == qdd.shape == (2,) and q.dtype == np.float64
        np.testing.assert_allclose(q, [0.1 * math.sin(t)] * 2, atol=1e-15)
        np.testing.assert_allclose(qd, [0.1 * math.cos(t)] * 2, atol=1e-15)
        np.testing.assert_allclose(qdd, [-0.1 * math.sin(t)] * 2, atol=1e-15)


def test_reference_equals_the_runs_q_des(short_paper, panda_scenario, tmp_path):
    run = ratfc.run(short_paper, "pd")
    r = ratfc.Reference.from_scenario(short_paper)
    for k in (0, 17, 1000):
        q, qd, _ = r.sample(run["t"][k])
        np.testing.assert_array_equal(q, run["q_des"][k])
        np.testing.assert_array_equal(qd, run["dq_des"][k])
    panda = ratfc.Reference.from_scenario(panda_scenario)
    q0, qd0, _ = panda.sample(0.0)
    np.testing.assert_allclose(q0, [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
    np.testing.assert_array_equal(qd0, np.zeros(7))


def test_reference_bad_input(paper, tmp_path):
    r = ratfc.Reference.from_scenario(paper)
    with pytest.raises(ratfc.RatfcError, match="argument `t`: non-finite value NaN"):
        r.sample(float("nan"))
    with pytest.raises(TypeError):
        r.sample("now")
    with pytest.raises(FileNotFoundError, match="missing.toml"):
        ratfc.Reference.from_scenario(tmp_path / "missing.toml")


def test_out_receives_the_torque(paper):
    a = ratfc.Controller.from_scenario(paper, "tfcmac")
    b = ratfc.Controller.from_scenario(paper, "tfcmac")
    out = np.full(2, 7.0)
    for k in range(5):
        got = a.update(k * 1e-3, *SAMPLE, out=out)
        assert got is out
        np.testing.assert_array_equal(out, b.update(k * 1e-3, *SAMPLE))


@pytest.mark.parametrize(
    "out, problem",
    [
        (np.zeros(3), "expected 2 values, got 3"),
        (np.zeros(2, dtype=np.float32), "expected a 1-D float64 numpy array, got ndarray of dtype float32"),
        (np.zeros((2, 1)), r"expected a 1-D float64 numpy array, got ndarray of dtype float64 and shape \(2, 1\)"),
        ([0.0, 0.0], "expected a 1-D float64 numpy array, got list"),
        (np.zeros(4)[::2], "not contiguous"),
        (np.zeros(2, dtype=np.int64), "expected a 1-D float64 numpy array, got ndarray of dtype int64"),
    ],
)
def test_bad_out(paper, out, problem):
    c = ratfc.Controller.from_scenario(paper, "tfcmac")
    with pytest.raises(ratfc.RatfcError, match=f"argument `out`: {problem}"):
        c.update(0.0, *SAMPLE, out=out)
    # the refused call did not adapt: the next update is a fresh controller's
    fresh = ratfc.Controller.from_scenario(paper, "tfcmac")
    np.testing.assert_array_equal(c.update(0.0, *SAMPLE), fresh.update(0.0, *SAMPLE))


def test_read_only_out(paper):
    c = ratfc.Controller.from_scenario(paper, "pd")
    frozen = np.zeros(2)
    frozen.flags.writeable = False
    with pytest.raises(ratfc.RatfcError, match="argument `out`: the array is read-only"):
        c.update(0.0, *SAMPLE, out=frozen)
    np.testing.assert_array_equal(frozen, [0.0, 0.0])


def test_out_may_be_an_input_or_another_float64_buffer(paper):
    import array

    c = ratfc.Controller.from_scenario(paper, "pd")
    expected = c.update(0.0, *SAMPLE)
    q = SAMPLE[0].copy()
    assert c.update(0.0, q, *SAMPLE[1:], out=q) is q
    np.testing.assert_array_equal(q, expected)
    buf = array.array("d", [0.0, 0.0])
    c.update(0.0, *SAMPLE, out=buf)
    assert list(buf) == list(expected)
    with pytest.raises(ratfc.RatfcError, match="argument `out`: expected a 1-D float64 numpy array, got array"):
        c.update(0.0, *SAMPLE, out=array.array("f", [0.0, 0.0]))
