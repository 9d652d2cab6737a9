//! Helpers shared by the test modules: finite differences and parameter shaping.

use fcmac::{Approximator, ParamKind};
use proptest::test_runner::{Config, RngSeed};

/// Deterministic proptest configuration (fixed seed, `cases` cases).
pub(crate) fn config(cases: u32) -> Config {
    Config {
        cases,
        rng_seed: RngSeed::Fixed(0x5EED_F00D),
        ..Config::default()
    }
}

/// `cᵀ f(x; θ)` at the approximator's current θ.
pub(crate) fn dot_output(net: &dyn Approximator, x: &[f64], c: &[f64]) -> f64 {
    let mut y = vec![0.0; net.n_outputs()];
    net.evaluate_into(&mut net.workspace(), x, &mut y).unwrap();
    y.iter().zip(c).map(|(a, b)| a * b).sum()
}

/// Central finite differences of `cᵀ f(x; θ)` with respect to every θ_k
/// (step `h · max(1, |θ_k|)`); θ is restored afterwards.
pub(crate) fn fd_gradient(net: &mut dyn Approximator, x: &[f64], c: &[f64], h: f64) -> Vec<f64> {
    let theta0 = net.params().to_vec();
    let mut g = vec![0.0; theta0.len()];
    let mut theta = theta0.clone();
    for k in 0..theta0.len() {
        let step = h * theta0[k].abs().max(1.0);
        theta[k] = theta0[k] + step;
        net.set_params(&theta).unwrap();
        let plus = dot_output(net, x, c);
        theta[k] = theta0[k] - step;
        net.set_params(&theta).unwrap();
        let minus = dot_output(net, x, c);
        theta[k] = theta0[k];
        g[k] = (plus - minus) / (2.0 * step);
    }
    net.set_params(&theta0).unwrap();
    g
}

/// Largest mismatch `|a − b| / (abs_tol + rel_tol·max(|a|, |b|))`; ≤ 1 means agreement.
pub(crate) fn worst_mismatch(a: &[f64], b: &[f64], abs_tol: f64, rel_tol: f64) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs() / (abs_tol + rel_tol * x.abs().max(y.abs())))
        .fold(0.0, f64::max)
}

/// Checks an analytic gradient against central differences; `Err` names the worst entry.
pub(crate) fn check_gradient(
    net: &mut dyn Approximator,
    x: &[f64],
    c: &[f64],
    analytic: &[f64],
) -> Result<(), String> {
    let fd = fd_gradient(net, x, c, 1e-6);
    let (mut worst, mut at) = (0.0, 0);
    for k in 0..fd.len() {
        let m = worst_mismatch(&fd[k..=k], &analytic[k..=k], 1e-7, 1e-6);
        if m > worst {
            worst = m;
            at = k;
        }
    }
    if worst <= 1.0 {
        Ok(())
    } else {
        Err(format!(
            "θ[{at}]: analytic {} vs finite difference {} (mismatch {worst:.2})",
            analytic[at], fd[at]
        ))
    }
}

/// Builds a valid θ for `net` from raw numbers in [−1, 1]: consequents and
/// recurrent weights as given, means scaled to ±1.2, widths in [0.35, 0.95].
pub(crate) fn shaped_theta(net: &dyn Approximator, raw: &[f64]) -> Vec<f64> {
    let n = net.n_params();
    assert!(raw.len() >= n, "raw vector too short: {} < {n}", raw.len());
    let mut theta = raw[..n].to_vec();
    for g in net.param_groups() {
        for k in g.range.clone() {
            theta[k] = match g.kind {
                ParamKind::Means => 1.2 * raw[k],
                ParamKind::Widths => 0.65 + 0.3 * raw[k],
                _ => raw[k],
            };
        }
    }
    theta
}
