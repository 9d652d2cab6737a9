//! Shared test helpers: a two-link plant with hand-inverted inertia, an RK4
//! step, and TFCMAC builders.

use fcmac::{ConsequentForm, Init, Tfcmac, TfcmacSpec};
use nalgebra::DMatrix;
use robot_dynamics::{Coriolis, Gravity, Inertia, Model, TwoLinkArm};

/// `M(q)`, `V(q, q̇)`, `G(q)` of the paper's arm.
pub(super) fn mvg(
    arm: &TwoLinkArm,
    q: &[f64],
    qd: &[f64],
) -> (DMatrix<f64>, DMatrix<f64>, [f64; 2]) {
    // The arm's workspace is `()`; it is built through the trait like any model's.
    #[allow(clippy::let_unit_value)]
    let mut ws = arm.workspace();
    let mut m = DMatrix::zeros(2, 2);
    let mut v = DMatrix::zeros(2, 2);
    let mut g = [0.0; 2];
    arm.inertia_into(&mut ws, q, &mut m).unwrap();
    arm.coriolis_into(&mut ws, q, qd, &mut v).unwrap();
    arm.gravity_into(&mut ws, q, &mut g).unwrap();
    (m, v, g)
}

/// Solves `M x = b` for a 2×2 `M` by Cramer's rule.
pub(super) fn solve2(m: &DMatrix<f64>, b: [f64; 2]) -> [f64; 2] {
    let det = m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)];
    [
        (m[(1, 1)] * b[0] - m[(0, 1)] * b[1]) / det,
        (m[(0, 0)] * b[1] - m[(1, 0)] * b[0]) / det,
    ]
}

/// Right-hand side `f(t, y, ẏ)` of an ODE.
pub(super) type Rhs<'a> = dyn FnMut(f64, &[f64], &mut [f64]) + 'a;

/// One classical RK4 step of `ẏ = f(t, y)`.
pub(super) fn rk4(y: &mut [f64], t: f64, h: f64, f: &mut Rhs<'_>) {
    let n = y.len();
    let (mut k1, mut k2, mut k3, mut k4) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut tmp = vec![0.0; n];
    f(t, y, &mut k1);
    for i in 0..n {
        tmp[i] = y[i] + 0.5 * h * k1[i];
    }
    f(t + 0.5 * h, &tmp, &mut k2);
    for i in 0..n {
        tmp[i] = y[i] + 0.5 * h * k2[i];
    }
    f(t + 0.5 * h, &tmp, &mut k3);
    for i in 0..n {
        tmp[i] = y[i] + h * k3[i];
    }
    f(t + h, &tmp, &mut k4);
    for i in 0..n {
        y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

/// The checker of the decrease properties: the largest rise of a sampled
/// Lyapunov function above its running minimum, `max_j (L_j − min_{i≤j} L_i)`,
/// relative to `L_0`. The series is non-increasing up to `tol` iff the
/// result is `≤ tol`. (Rises are measured against the running minimum, not
/// step by step, so that a slow increase cannot hide below a per-step
/// tolerance.)
pub(super) fn max_relative_increase(l: &[f64]) -> f64 {
    let scale = l[0].abs().max(1e-300);
    let mut min = l[0];
    let mut worst = f64::NEG_INFINITY;
    for &v in &l[1..] {
        worst = worst.max(v - min);
        min = min.min(v);
    }
    worst / scale
}

/// A paper-literal TFCMAC on `n_inputs` inputs in `[−range, range]`.
pub(super) fn tfcmac(
    n_inputs: usize,
    n_outputs: usize,
    layers: usize,
    blocks: usize,
    range: f64,
    init: Init,
) -> Tfcmac {
    Tfcmac::from_spec(&TfcmacSpec {
        ranges: vec![[-range, range]; n_inputs],
        layers,
        blocks,
        n_outputs,
        width_scale: 1.0,
        consequent: ConsequentForm::PaperLinear,
        init,
    })
    .unwrap()
}
