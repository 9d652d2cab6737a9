//! Lyapunov functions and decrease properties, Eqs. (8)–(9) and (26)–(28),
//! along closed-loop trajectories integrated by RK4 (continuous-time
//! control: the torque and the adaptation law are evaluated at every stage).

use adaptive_control::lyapunov::{l1, l1_dot, l2, l2_dot};
use adaptive_control::{
    AdaptOptions, ComputedTorque, Controller, Gains, InputVector, LearningRates, Measurement,
    NeuralController, NoFriction, ReferenceSample, ReferenceTrajectory, SineReference,
};
use approx::assert_relative_eq;
use fcmac::{Approximator, Init, ParamKind, Tfcmac};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use robot_dynamics::TwoLinkArm;

use super::common::{self, max_relative_increase, mvg, rk4, solve2};

const TOL: f64 = 1e-7;

fn config(cases: u32) -> Config {
    Config {
        cases,
        rng_seed: RngSeed::Fixed(20180815),
        failure_persistence: None,
        ..Config::default()
    }
}

/// `Ṁ(q) q̇` direction derivative by central differences.
fn m_dot(arm: &TwoLinkArm, q: &[f64; 2], qd: &[f64; 2]) -> nalgebra::DMatrix<f64> {
    let h = 1e-6;
    let qp = [q[0] + h * qd[0], q[1] + h * qd[1]];
    let qm = [q[0] - h * qd[0], q[1] - h * qd[1]];
    (mvg(arm, &qp, qd).0 - mvg(arm, &qm, qd).0) / (2.0 * h)
}

/// `αᵀ M α̇ + ½ αᵀ Ṁ α` computed from the plant, independently of (9).
fn l1_dot_direct(
    arm: &TwoLinkArm,
    q: &[f64; 2],
    qd: &[f64; 2],
    alpha: &[f64],
    alpha_dot: &[f64; 2],
) -> f64 {
    let (m, _, _) = mvg(arm, q, qd);
    let md = m_dot(arm, q, qd);
    let mut s = 0.0;
    for i in 0..2 {
        for j in 0..2 {
            s += alpha[i] * m[(i, j)] * alpha_dot[j] + 0.5 * alpha[i] * md[(i, j)] * alpha[j];
        }
    }
    s
}

proptest! {
    #![proptest_config(config(64))]

    /// Identity (9): for τ = f̂ + K_v α on the arm, L̇₁ = αᵀξ₀ − αᵀK_vα with
    /// ξ₀ = f* − f̂ + τ_d (uses the skew symmetry of Ṁ − 2V).
    #[test]
    fn identity_9(
        q in prop::array::uniform2(-1.5f64..1.5), qd in prop::array::uniform2(-2.0f64..2.0),
        rq in prop::array::uniform2(-1.0f64..1.0), rqd in prop::array::uniform2(-1.0f64..1.0),
        rqdd in prop::array::uniform2(-1.0f64..1.0), fhat in prop::array::uniform2(-5.0f64..5.0),
        taud in prop::array::uniform2(-1.0f64..1.0), kv in prop::array::uniform2(0.5f64..50.0),
        lambda in prop::array::uniform2(0.5f64..50.0),
    ) {
        let arm = TwoLinkArm::paper();
        let (m, v, g) = mvg(&arm, &q, &qd);
        let e = [rq[0] - q[0], rq[1] - q[1]];
        let ed = [rqd[0] - qd[0], rqd[1] - qd[1]];
        let alpha = [ed[0] + lambda[0] * e[0], ed[1] + lambda[1] * e[1]];
        let qdr = [rqd[0] + lambda[0] * e[0], rqd[1] + lambda[1] * e[1]];
        let qddr = [rqdd[0] + lambda[0] * ed[0], rqdd[1] + lambda[1] * ed[1]];
        let mut fstar = [0.0; 2];
        let mut tau = [0.0; 2];
        let mut rhs = [0.0; 2];
        for i in 0..2 {
            fstar[i] = m[(i, 0)] * qddr[0] + m[(i, 1)] * qddr[1] + v[(i, 0)] * qdr[0] + v[(i, 1)] * qdr[1] + g[i];
            tau[i] = fhat[i] + kv[i] * alpha[i];
        }
        for i in 0..2 {
            rhs[i] = tau[i] - v[(i, 0)] * qd[0] - v[(i, 1)] * qd[1] - g[i] - taud[i];
        }
        let qdd = solve2(&m, rhs);
        let alpha_dot = [qddr[0] - qdd[0], qddr[1] - qdd[1]];
        let direct = l1_dot_direct(&arm, &q, &qd, &alpha, &alpha_dot);
        let xi0 = [fstar[0] - fhat[0] + taud[0], fstar[1] - fhat[1] + taud[1]];
        let formula = l1_dot(&alpha, &kv, &xi0).unwrap();
        let scale = 1.0 + direct.abs();
        prop_assert!((direct - formula).abs() <= 1e-6 * scale, "direct {direct} vs (9) {formula}");
        // And the checker fails on a wrong ξ₀ (sign of τ_d flipped).
        let wrong = [fstar[0] - fhat[0] - taud[0], fstar[1] - fhat[1] - taud[1]];
        let bad = l1_dot(&alpha, &kv, &wrong).unwrap();
        if (alpha[0] * taud[0] + alpha[1] * taud[1]).abs() > 1e-3 {
            prop_assert!((direct - bad).abs() > 1e-6 * scale);
        }
    }
}

/// Closed-loop integration of the arm under [`ComputedTorque`] with the
/// rigid-body model only; friction `c sgn(q̇)` and `τ_d = d sin(ωt + φ)` are
/// left to `u_R`. Returns `L₁` at every step.
fn computed_torque_run(
    gains: Gains,
    q0: [f64; 2],
    qd0: [f64; 2],
    c: f64,
    d: [f64; 2],
    w: f64,
    t_end: f64,
    h: f64,
) -> Vec<f64> {
    let arm = TwoLinkArm::paper();
    let lambda = gains.lambda.clone();
    let mut ctl = ComputedTorque::new(arm, NoFriction, gains).unwrap();
    let reference = SineReference::paper();
    let mut y = vec![q0[0], q0[1], qd0[0], qd0[1]];
    let sample = |t: f64| {
        let (mut a, mut b, mut cc) = ([0.0; 2], [0.0; 2], [0.0; 2]);
        reference.sample_into(t, &mut a, &mut b, &mut cc);
        (a, b, cc)
    };
    let lyap = |t: f64, y: &[f64]| {
        let (rq, rqd, _) = sample(t);
        let alpha: Vec<f64> = (0..2)
            .map(|i| rqd[i] - y[2 + i] + lambda[i] * (rq[i] - y[i]))
            .collect();
        l1(&mvg(&arm, &[y[0], y[1]], &[y[2], y[3]]).0, &alpha).unwrap()
    };
    let mut out = vec![lyap(0.0, &y)];
    let steps = (t_end / h).round() as usize;
    for k in 0..steps {
        let t = k as f64 * h;
        let mut f = |t: f64, y: &[f64], dy: &mut [f64]| {
            let (rq, rqd, rqdd) = sample(t);
            let (q, qd) = ([y[0], y[1]], [y[2], y[3]]);
            let mut tau = [0.0; 2];
            ctl.update(
                t,
                0.0,
                Measurement { q: &q, dq: &qd },
                ReferenceSample {
                    q: &rq,
                    dq: &rqd,
                    ddq: &rqdd,
                },
                &mut tau,
            )
            .unwrap();
            let (m, v, g) = mvg(&arm, &q, &qd);
            let mut rhs = [0.0; 2];
            for i in 0..2 {
                let fr = c * adaptive_control::sgn(qd[i]);
                rhs[i] = tau[i]
                    - v[(i, 0)] * qd[0]
                    - v[(i, 1)] * qd[1]
                    - g[i]
                    - fr
                    - d[i] * (w * t).sin();
            }
            let qdd = solve2(&m, rhs);
            dy[..2].copy_from_slice(&qd);
            dy[2..].copy_from_slice(&qdd);
        };
        rk4(&mut y, t, h, &mut f);
        out.push(lyap(t + h, &y));
    }
    out
}

proptest! {
    #![proptest_config(config(16))]

    /// (a) Exact model compensation and μ ≥ |F| + |τ_d|: L₁ is non-increasing.
    #[test]
    fn l1_decreases_under_exact_compensation(
        kv in prop::array::uniform2(2.0f64..50.0), lambda in prop::array::uniform2(2.0f64..50.0),
        q0 in prop::array::uniform2(-0.3f64..0.3), qd0 in prop::array::uniform2(-0.5f64..0.5),
        c in 0.0f64..0.05, d in prop::array::uniform2(0.0f64..0.3), w in 0.5f64..5.0,
        margin in 0.0f64..0.1,
    ) {
        let mu = c + d[0].max(d[1]) + margin;
        let gains = Gains::new(kv.to_vec(), lambda.to_vec(), mu).unwrap();
        let l = computed_torque_run(gains, q0, qd0, c, d, w, 1.0, 2e-4);
        let inc = max_relative_increase(&l);
        prop_assert!(inc <= TOL, "L₁ increased by {inc:e} (relative to L₁(0) = {})", l[0]);
        prop_assert!(l[l.len() - 1] < l[0]);
    }
}

/// (a) can fail: without the robust term the disturbance makes L₁ grow
/// again once α is small.
#[test]
fn l1_check_fails_without_robust_term() {
    let gains = Gains::new(vec![20.0, 20.0], vec![40.0, 40.0], 0.0).unwrap();
    let l = computed_torque_run(
        gains,
        [0.09, -0.09],
        [0.0, 0.0],
        0.02,
        [0.5, 0.5],
        1.0,
        6.0,
        2e-4,
    );
    let inc = max_relative_increase(&l);
    assert!(inc > TOL, "the checker must fail: {inc:e}");
}

/// Builds the (b)/(c) experiment: the plant's unknown term is exactly the
/// TFCMAC `g*(X) = f*(x)` with parameters `star`; the controller starts from
/// the same means and widths (held fixed: η₂ = η₃ = 0) and zero consequents.
/// Returns `L₂` along the trajectory. `sign = −1` flips law (22).
fn ratfc_run(
    star: &Tfcmac,
    gains: Gains,
    eta1: f64,
    gamma: Vec<f64>,
    q0: [f64; 2],
    d: [f64; 2],
    sign: f64,
    t_end: f64,
    h: f64,
) -> Vec<f64> {
    let arm = TwoLinkArm::paper();
    let mut start = star.clone();
    let cons = star.group(ParamKind::Consequents).unwrap();
    let mut theta0 = star.params().to_vec();
    theta0[cons.clone()].fill(0.0);
    start.set_params(&theta0).unwrap();
    let rates = LearningRates {
        gamma: Some(gamma),
        ..LearningRates::ratfc(eta1, 0.0, 0.0)
    };
    let mut ctl = NeuralController::new(
        start,
        InputVector::Lewis,
        gains,
        rates,
        AdaptOptions::default(),
    )
    .unwrap();
    let opt = star.clone();
    let theta_star = star.params().to_vec();
    let reference = SineReference::paper();
    let sample = |t: f64| {
        let (mut a, mut b, mut cc) = ([0.0; 2], [0.0; 2], [0.0; 2]);
        reference.sample_into(t, &mut a, &mut b, &mut cc);
        (a, b, cc)
    };
    let np = theta0.len();
    let mut y = vec![q0[0], q0[1], 0.0, 0.0];
    y.extend_from_slice(&theta0);
    let mut theta_dot = vec![0.0; np];
    // Evaluates τ, α, L₂ and the closed-loop derivative at (t, y).
    let mut eval = |t: f64, y: &[f64], dy: Option<&mut [f64]>| -> f64 {
        let (rq, rqd, rqdd) = sample(t);
        let (q, qd) = ([y[0], y[1]], [y[2], y[3]]);
        ctl.approximator_mut().set_params(&y[4..]).unwrap();
        let mut tau = [0.0; 2];
        ctl.update(
            t,
            0.0,
            Measurement { q: &q, dq: &qd },
            ReferenceSample {
                q: &rq,
                dq: &rqd,
                ddq: &rqdd,
            },
            &mut tau,
        )
        .unwrap();
        let alpha = [ctl.telemetry().alpha[0], ctl.telemetry().alpha[1]];
        let (m, v, _) = mvg(&arm, &q, &qd);
        let lyap = l2(&m, &alpha, ctl.law(), &y[4..], &theta_star).unwrap();
        if let Some(dy) = dy {
            let g = opt.evaluate(ctl.input()).unwrap();
            // M α̇ = −V α − τ + f* + τ_d with f* = g*(X).
            let mut rhs = [0.0; 2];
            for i in 0..2 {
                rhs[i] = -v[(i, 0)] * alpha[0] - v[(i, 1)] * alpha[1] - tau[i]
                    + g[i]
                    + d[i] * (1.3 * t).sin();
            }
            let alpha_dot = solve2(&m, rhs);
            let lambda = &ctl.gains().lambda;
            for i in 0..2 {
                let qddr = rqdd[i] + lambda[i] * (rqd[i] - qd[i]);
                dy[i] = qd[i];
                dy[2 + i] = qddr - alpha_dot[i];
            }
            ctl.parameter_rate_into(&mut theta_dot).unwrap();
            for k in 0..np {
                dy[4 + k] = sign * theta_dot[k];
            }
        }
        lyap
    };
    let mut out = vec![eval(0.0, &y, None)];
    let steps = (t_end / h).round() as usize;
    for k in 0..steps {
        let t = k as f64 * h;
        rk4(&mut y, t, h, &mut |t, y, dy| {
            eval(t, y, Some(dy));
        });
        out.push(eval(t + h, &y, None));
    }
    out
}

fn star_net(seed: u64, amplitude: f64) -> Tfcmac {
    common::tfcmac(10, 2, 2, 2, 1.0, Init::Uniform { amplitude, seed })
}

proptest! {
    #![proptest_config(config(12))]

    /// (b) Exactly representable unknown term, means and widths at their
    /// optimum: L₂ is non-increasing under law (22) when μ bounds τ_d.
    /// (c) The same check fails when the sign of the law is flipped.
    #[test]
    fn l2_decreases_under_law_22_and_the_check_detects_a_sign_error(
        seed in any::<u64>(), amplitude in 50.0f64..100.0,
        kv in prop::array::uniform2(5.0f64..30.0), lambda in prop::array::uniform2(5.0f64..40.0),
        eta1 in 5.0f64..50.0, gamma in prop::collection::vec(0.5f64..2.0, 4),
        q0 in prop::array::uniform2(-0.05f64..0.05), d in prop::array::uniform2(0.0f64..0.3),
        margin in 0.0f64..0.1,
    ) {
        let star = star_net(seed, amplitude);
        let mu = d[0].max(d[1]) + margin;
        let gains = Gains::new(kv.to_vec(), lambda.to_vec(), mu).unwrap();
        let l = ratfc_run(&star, gains.clone(), eta1, gamma.clone(), q0, d, 1.0, 2.0, 2e-4);
        let inc = max_relative_increase(&l);
        prop_assert!(inc <= TOL, "(b): L₂ increased by {inc:e}");
        let flipped = ratfc_run(&star, gains, eta1, gamma, q0, d, -1.0, 2.0, 2e-4);
        let inc = max_relative_increase(&flipped);
        prop_assert!(inc > TOL, "(c): the flipped law was not detected ({inc:e})");
    }
}

/// Identity (27) pointwise: with means and widths at the optimum and
/// f* = g*(X) + ε, L̇₁ + d/dt(parameter energy) = −αᵀK_vα + αᵀ(ε + u_R + τ_d).
#[test]
fn identity_27_pointwise() {
    let arm = TwoLinkArm::paper();
    let star = star_net(42, 10.0);
    let mut start = star.clone();
    let mut theta = star.params().to_vec();
    let cons = star.group(ParamKind::Consequents).unwrap();
    for (k, t) in theta[cons.clone()].iter_mut().enumerate() {
        *t = 0.3 * ((k as f64) * 0.7).sin();
    }
    start.set_params(&theta).unwrap();
    let gains = Gains::new(vec![7.0, 11.0], vec![3.0, 5.0], 0.25).unwrap();
    let rates = LearningRates {
        gamma: Some(vec![1.0, 2.0, 0.5, 1.5]),
        ..LearningRates::ratfc(3.0, 0.0, 0.0)
    };
    let mut ctl = NeuralController::new(
        start,
        InputVector::Lewis,
        gains.clone(),
        rates,
        AdaptOptions::default(),
    )
    .unwrap();
    let (q, qd) = ([0.2, -0.1], [0.3, 0.5]);
    let (rq, rqd, rqdd) = ([0.05, 0.1], [-0.2, 0.4], [0.3, -0.2]);
    let mut tau = [0.0; 2];
    ctl.update(
        0.0,
        0.0,
        Measurement { q: &q, dq: &qd },
        ReferenceSample {
            q: &rq,
            dq: &rqd,
            ddq: &rqdd,
        },
        &mut tau,
    )
    .unwrap();
    let alpha = ctl.telemetry().alpha.to_vec();
    let u_r = ctl.telemetry().u_r.to_vec();
    let (eps, taud) = ([0.03, -0.02], [0.1, 0.05]);
    let opt = star.clone();
    let g = opt.evaluate(ctl.input()).unwrap();
    let (m, v, _) = mvg(&arm, &q, &qd);
    let mut rhs = [0.0; 2];
    for i in 0..2 {
        rhs[i] = -v[(i, 0)] * alpha[0] - v[(i, 1)] * alpha[1] - tau[i] + g[i] + eps[i] + taud[i];
    }
    let alpha_dot = solve2(&m, rhs);
    let l1d = l1_dot_direct(&arm, &q, &qd, &alpha, &alpha_dot);
    // d/dt parameter energy by a central difference along θ̇.
    let mut theta_dot = vec![0.0; theta.len()];
    ctl.parameter_rate_into(&mut theta_dot).unwrap();
    let h = 1e-6;
    let plus: Vec<f64> = theta
        .iter()
        .zip(&theta_dot)
        .map(|(t, d)| t + h * d)
        .collect();
    let minus: Vec<f64> = theta
        .iter()
        .zip(&theta_dot)
        .map(|(t, d)| t - h * d)
        .collect();
    let law = ctl.law();
    let ed = (law.parameter_energy(&plus, star.params()).unwrap()
        - law.parameter_energy(&minus, star.params()).unwrap())
        / (2.0 * h);
    let formula = l2_dot(&alpha, &gains.kv, &eps, &u_r, &taud).unwrap();
    assert_relative_eq!(l1d + ed, formula, epsilon = 1e-6, max_relative = 1e-6);
    // It fails for a wrong Γ in the energy: Γ enters both sides.
    let rates = LearningRates {
        gamma: Some(vec![1.0; 4]),
        ..LearningRates::ratfc(3.0, 0.0, 0.0)
    };
    let wrong = adaptive_control::AdaptationLaw::new(&star, &rates, Default::default()).unwrap();
    let ed_wrong = (wrong.parameter_energy(&plus, star.params()).unwrap()
        - wrong.parameter_energy(&minus, star.params()).unwrap())
        / (2.0 * h);
    assert!((l1d + ed_wrong - formula).abs() > 1e-4);
}

/// The (b) plant driven by a RATFC either in continuous time (`ts = None`:
/// torque and law evaluated at every RK4 stage, θ integrated with the
/// state) or sampled at `ts` (torque held, forward-Euler law of
/// `Controller::update`, plant RK4 substeps of `h`). Returns θ at `t_end`.
fn final_params(star: &Tfcmac, ts: Option<f64>, t_end: f64, h: f64) -> Vec<f64> {
    use adaptive_control::RobustTerm;
    let arm = TwoLinkArm::paper();
    let gains = Gains::new(vec![10.0, 10.0], vec![5.0, 5.0], 0.1).unwrap();
    let lambda = gains.lambda.clone();
    let mut start = star.clone();
    let mut theta0 = star.params().to_vec();
    theta0[star.group(ParamKind::Consequents).unwrap()].fill(0.0);
    start.set_params(&theta0).unwrap();
    let options = AdaptOptions {
        robust: RobustTerm::BoundaryLayer { phi: 0.05 },
        ..AdaptOptions::default()
    };
    let mut ctl = NeuralController::new(
        start,
        InputVector::Lewis,
        gains,
        LearningRates::ratfc(20.0, 0.0, 0.0),
        options,
    )
    .unwrap();
    let opt = star.clone();
    let reference = SineReference::paper();
    // q̈ of the (b) plant for a torque τ: M α̇ = −V α − τ + g*(X).
    let plant = |t: f64, q: [f64; 2], qd: [f64; 2], tau: &[f64]| -> [f64; 2] {
        let (mut rq, mut rqd, mut rqdd) = ([0.0; 2], [0.0; 2], [0.0; 2]);
        reference.sample_into(t, &mut rq, &mut rqd, &mut rqdd);
        let e = [rq[0] - q[0], rq[1] - q[1]];
        let ed = [rqd[0] - qd[0], rqd[1] - qd[1]];
        let alpha = [ed[0] + lambda[0] * e[0], ed[1] + lambda[1] * e[1]];
        let x = [
            e[0], e[1], ed[0], ed[1], rq[0], rq[1], rqd[0], rqd[1], rqdd[0], rqdd[1],
        ];
        let g = opt.evaluate(&x).unwrap();
        let (m, v, _) = mvg(&arm, &q, &qd);
        let rhs: [f64; 2] =
            std::array::from_fn(|i| -v[(i, 0)] * alpha[0] - v[(i, 1)] * alpha[1] - tau[i] + g[i]);
        let ad = solve2(&m, rhs);
        [
            rqdd[0] + lambda[0] * ed[0] - ad[0],
            rqdd[1] + lambda[1] * ed[1] - ad[1],
        ]
    };
    let torque = |ctl: &mut NeuralController<Tfcmac>, t: f64, y: &[f64], period: f64| -> [f64; 2] {
        let (mut rq, mut rqd, mut rqdd) = ([0.0; 2], [0.0; 2], [0.0; 2]);
        reference.sample_into(t, &mut rq, &mut rqd, &mut rqdd);
        let mut tau = [0.0; 2];
        ctl.update(
            t,
            period,
            Measurement {
                q: &y[..2],
                dq: &y[2..4],
            },
            ReferenceSample {
                q: &rq,
                dq: &rqd,
                ddq: &rqdd,
            },
            &mut tau,
        )
        .unwrap();
        tau
    };
    let y0 = [0.05, -0.05, 0.0, 0.0];
    match ts {
        None => {
            let mut y = y0.to_vec();
            y.extend_from_slice(&theta0);
            let mut theta_dot = vec![0.0; theta0.len()];
            let steps = (t_end / h).round() as usize;
            for k in 0..steps {
                rk4(&mut y, k as f64 * h, h, &mut |t, y, dy| {
                    ctl.approximator_mut().set_params(&y[4..]).unwrap();
                    let tau = torque(&mut ctl, t, y, 0.0);
                    let qdd = plant(t, [y[0], y[1]], [y[2], y[3]], &tau);
                    dy[..2].copy_from_slice(&y[2..4]);
                    dy[2..4].copy_from_slice(&qdd);
                    ctl.parameter_rate_into(&mut theta_dot).unwrap();
                    dy[4..].copy_from_slice(&theta_dot);
                });
            }
            y[4..].to_vec()
        }
        Some(ts) => {
            let mut y = y0.to_vec();
            let samples = (t_end / ts).round() as usize;
            let sub = (ts / h).round() as usize;
            for k in 0..samples {
                let t = k as f64 * ts;
                let tau = torque(&mut ctl, t, &y, ts);
                for s in 0..sub {
                    rk4(&mut y, t + s as f64 * h, h, &mut |t, y, dy| {
                        let qdd = plant(t, [y[0], y[1]], [y[2], y[3]], &tau);
                        dy[..2].copy_from_slice(&y[2..4]);
                        dy[2..4].copy_from_slice(&qdd);
                    });
                }
            }
            ctl.approximator().params().to_vec()
        }
    }
}

/// The forward-Euler discretisation of `update` converges to the
/// continuous-time law at first order in `T_s` (halving `T_s` halves the
/// parameter error), and the error is small at the paper's 1 ms.
#[test]
fn sampled_law_converges_to_continuous_law_at_first_order() {
    let star = star_net(7, 30.0);
    let (t_end, h) = (0.5, 1e-4);
    let reference = final_params(&star, None, t_end, h);
    let err = |ts: f64| {
        let p = final_params(&star, Some(ts), t_end, h);
        let d: f64 = p.iter().zip(&reference).map(|(a, b)| (a - b).powi(2)).sum();
        d.sqrt()
    };
    let scale = reference.iter().map(|v| v * v).sum::<f64>().sqrt();
    let (e4, e2, e1) = (err(4e-3), err(2e-3), err(1e-3));
    eprintln!(
        "‖θ_sampled − θ_continuous‖ / ‖θ‖: T_s = 4 ms {:e}, 2 ms {:e}, 1 ms {:e}",
        e4 / scale,
        e2 / scale,
        e1 / scale
    );
    for ratio in [e4 / e2, e2 / e1] {
        assert!(
            (1.6..2.5).contains(&ratio),
            "order-1 ratio expected, got {ratio}"
        );
    }
    assert!(e1 < 0.05 * scale);
}
