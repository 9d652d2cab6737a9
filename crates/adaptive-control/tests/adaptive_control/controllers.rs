//! Controller formulas against hand-written references: Eq. (19), the laws
//! (22)–(24) written out, the baselines' laws, the options and bad input.

// Parameters that must be unchanged, signs and untouched buffers are compared exactly on purpose.
#![allow(clippy::float_cmp)]

use super::common;

use adaptive_control::{
    AdaptOptions, ComputedTorque, ControlError, Controller, Gains, InputVector, Leakage,
    LearningRates, Measurement, NeuralController, NoFriction, Pd, ReferenceSample, RobustTerm,
};
use approx::assert_relative_eq;
use fcmac::{
    Approximator, Cmac, CmacSpec, Init, ParamKind, Rbf, RbfCentres, RbfSpec, RecurrentCmac,
    RecurrentCmacSpec, Tfcmac,
};
use robot_dynamics::{
    Coriolis, CoulombFriction, DynamicsError, Friction, Gravity, Inertia, RigidBody, SerialChain,
    TwoLinkArm,
};

const Q: [f64; 2] = [0.12, -0.05];
const QD: [f64; 2] = [0.3, -0.4];
const RQ: [f64; 2] = [0.1, 0.08];
const RQD: [f64; 2] = [0.2, 0.25];
const RQDD: [f64; 2] = [-0.3, 0.6];

fn meas() -> Measurement<'static> {
    Measurement { q: &Q, dq: &QD }
}
fn refs() -> ReferenceSample<'static> {
    ReferenceSample {
        q: &RQ,
        dq: &RQD,
        ddq: &RQDD,
    }
}

/// `α`, `X` (Lewis) by hand.
fn alpha_and_x(lambda: &[f64]) -> ([f64; 2], Vec<f64>) {
    let e = [RQ[0] - Q[0], RQ[1] - Q[1]];
    let ed = [RQD[0] - QD[0], RQD[1] - QD[1]];
    let alpha = [ed[0] + lambda[0] * e[0], ed[1] + lambda[1] * e[1]];
    let mut x = Vec::new();
    for block in [&e[..], &ed[..], &RQ[..], &RQD[..], &RQDD[..]] {
        x.extend_from_slice(block);
    }
    (alpha, x)
}

/// Receptive fields (13) and their derivatives by hand from rule-major
/// means and widths: `r_l`, `∂r_l/∂m_il`, `∂r_l/∂v_il`.
fn fields(x: &[f64], means: &[f64], widths: &[f64], n_l: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let n_i = x.len();
    let mut r = vec![0.0; n_l];
    let mut rm = vec![0.0; n_l * n_i];
    let mut rv = vec![0.0; n_l * n_i];
    for l in 0..n_l {
        let mut p = 1.0;
        for i in 0..n_i {
            let f = (x[i] - means[l * n_i + i]) / widths[l * n_i + i];
            p *= (-f * f).exp();
        }
        r[l] = p;
        for i in 0..n_i {
            let (m, v) = (means[l * n_i + i], widths[l * n_i + i]);
            rm[l * n_i + i] = p * 2.0 * (x[i] - m) / (v * v);
            rv[l * n_i + i] = p * 2.0 * (x[i] - m).powi(2) / (v * v * v);
        }
    }
    (r, rm, rv)
}

#[test]
fn pd_is_kv_alpha() {
    let gains = Gains::new(vec![5.0, 7.0], vec![2.0, 3.0], 0.3).unwrap();
    let mut pd = Pd::new(gains.clone()).unwrap();
    let mut tau = [0.0; 2];
    pd.update(0.0, 1e-3, meas(), refs(), &mut tau).unwrap();
    let (alpha, _) = alpha_and_x(&gains.lambda);
    for i in 0..2 {
        assert_relative_eq!(tau[i], gains.kv[i] * alpha[i], epsilon = 1e-14);
    }
}

/// Coulomb friction written here, independently of robot-dynamics' models.
struct Coulomb(f64);
impl Friction for Coulomb {
    fn friction_into(&self, qd: &[f64], f: &mut [f64]) -> Result<(), DynamicsError> {
        for (fi, v) in f.iter_mut().zip(qd) {
            *fi = self.0 * adaptive_control::sgn(*v);
        }
        Ok(())
    }
}

#[test]
fn computed_torque_is_f_star_plus_kv_alpha_minus_u_r() {
    let arm = TwoLinkArm::paper();
    let gains = Gains::paper();
    let mut ct = ComputedTorque::new(arm, Coulomb(0.02), gains.clone()).unwrap();
    let mut tau = [0.0; 2];
    ct.update(0.0, 1e-3, meas(), refs(), &mut tau).unwrap();
    // f* = M q̈_r + V q̇_r + G + F with M, V, G of the same arm built as a
    // generic Lagrange chain (link Jacobians and Christoffel symbols), a
    // reference independent of the closed form (29) the controller uses,
    // and F = 0.02 sgn(q̇) of Eq. (31).
    let chain = SerialChain::from_two_link_arm(&arm).unwrap();
    let (m, v, g) = (
        chain.inertia(&Q).unwrap(),
        chain.coriolis(&Q, &QD).unwrap(),
        chain.gravity(&Q).unwrap(),
    );
    let (alpha, _) = alpha_and_x(&gains.lambda);
    let e = [RQ[0] - Q[0], RQ[1] - Q[1]];
    let ed = [RQD[0] - QD[0], RQD[1] - QD[1]];
    let qdr = [RQD[0] + 40.0 * e[0], RQD[1] + 40.0 * e[1]];
    let qddr = [RQDD[0] + 40.0 * ed[0], RQDD[1] + 40.0 * ed[1]];
    for i in 0..2 {
        let f = m[(i, 0)] * qddr[0]
            + m[(i, 1)] * qddr[1]
            + v[(i, 0)] * qdr[0]
            + v[(i, 1)] * qdr[1]
            + g[i]
            + 0.02 * QD[i].signum();
        assert_relative_eq!(ct.f_star()[i], f, epsilon = 1e-12);
        let expected = f + 20.0 * alpha[i] + 0.3 * alpha[i].signum();
        assert_relative_eq!(tau[i], expected, epsilon = 1e-12);
        assert_relative_eq!(ct.telemetry().u_r[i], -0.3 * alpha[i].signum());
    }
    // Boundary layer: u_R = −μ sat(α/φ).
    let mut ct = ComputedTorque::new(arm, NoFriction, gains)
        .unwrap()
        .with_robust(RobustTerm::BoundaryLayer { phi: 100.0 })
        .unwrap();
    ct.update(0.0, 1e-3, meas(), refs(), &mut tau).unwrap();
    for i in 0..2 {
        assert_relative_eq!(
            ct.telemetry().u_r[i],
            -0.3 * alpha[i] / 100.0,
            epsilon = 1e-15
        );
    }
}

/// `f*` as `ComputedTorque` computed it before `robot_dynamics::passivity_into`
/// existed: `M`, `V`, `G`, `F` from the model, `q̇_r`, `q̈_r` as `Sliding`
/// forms them, then `(G_i + F_i) + Σ_j (M_ij q̈_r,j + V_ij q̇_r,j)`.
fn f_star_as_written_out<R: RigidBody, F: Friction>(
    model: &R,
    friction: &F,
    lambda: &[f64],
    q: &[f64; 2],
    qd: &[f64; 2],
) -> [f64; 2] {
    let mut ws = model.workspace();
    let (mut m, mut v) = (
        nalgebra::DMatrix::zeros(2, 2),
        nalgebra::DMatrix::zeros(2, 2),
    );
    let (mut g, mut fr) = ([0.0; 2], [0.0; 2]);
    model.inertia_into(&mut ws, q, &mut m).unwrap();
    model.coriolis_into(&mut ws, q, qd, &mut v).unwrap();
    model.gravity_into(&mut ws, q, &mut g).unwrap();
    friction.friction_into(qd, &mut fr).unwrap();
    let qd_r: [f64; 2] = std::array::from_fn(|j| RQD[j] + lambda[j] * (RQ[j] - q[j]));
    let qdd_r: [f64; 2] = std::array::from_fn(|j| RQDD[j] + lambda[j] * (RQD[j] - qd[j]));
    let mut f_star = [0.0; 2];
    for i in 0..2 {
        let mut f = g[i] + fr[i];
        for j in 0..2 {
            f += m[(i, j)] * qdd_r[j] + v[(i, j)] * qd_r[j];
        }
        f_star[i] = f;
    }
    f_star
}

/// `ComputedTorque`'s `f*` and `τ = f* + K_v α − u_R` equal the written-out
/// formula from the model's dense `M`, `V`, `G` within `rel` (relative to
/// the largest `|f*_i|`): bit for bit (`rel = 0`) for models whose
/// passivity term is that dense formula (the closed loop is pinned byte for
/// byte), to round-off for a chain, whose term is one recursive pass.
fn assert_computed_torque_matches<R: RigidBody + Clone, F: Friction + Clone>(
    model: R,
    friction: F,
    rel: f64,
) {
    let gains = Gains::paper();
    let mut ct = ComputedTorque::new(model.clone(), friction.clone(), gains.clone()).unwrap();
    let states = [
        (Q, QD),
        ([0.7, -1.3], [2.0, 0.4]),
        ([-2.9, 3.0], [-0.3, -4.0]),
        ([0.0, 0.0], [0.0, 0.0]),
        (RQ, RQD),
    ];
    for (q, qd) in states {
        let mut tau = [0.0; 2];
        ct.update(0.0, 1e-3, Measurement { q: &q, dq: &qd }, refs(), &mut tau)
            .unwrap();
        let want = f_star_as_written_out(&model, &friction, &gains.lambda, &q, &qd);
        let tel = ct.telemetry();
        let tau_want: Vec<f64> = (0..2)
            .map(|i| want[i] + gains.kv[i] * tel.alpha[i] - tel.u_r[i])
            .collect();
        if rel == 0.0 {
            assert_eq!(
                ct.f_star().iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                want.map(f64::to_bits),
                "q = {q:?}, qd = {qd:?}"
            );
            for i in 0..2 {
                assert_eq!(
                    tau[i].to_bits(),
                    tau_want[i].to_bits(),
                    "q = {q:?}, qd = {qd:?}"
                );
            }
        } else {
            let scale = want.iter().fold(1.0_f64, |m, x| m.max(x.abs()));
            for i in 0..2 {
                assert!(
                    (ct.f_star()[i] - want[i]).abs() <= rel * scale,
                    "q = {q:?}, qd = {qd:?}"
                );
                assert!(
                    (tau[i] - tau_want[i]).abs() <= rel * scale,
                    "q = {q:?}, qd = {qd:?}"
                );
            }
        }
    }
}

#[test]
fn computed_torque_is_the_written_out_formula_bit_for_bit() {
    let arm = TwoLinkArm::paper();
    assert_computed_torque_matches(arm, NoFriction, 0.0);
    assert_computed_torque_matches(arm, CoulombFriction::paper(), 0.0);
    // The chain's passivity term is one recursive (RNEA) pass, not the dense
    // formula: the same value to round-off.
    let chain = SerialChain::from_two_link_arm(&arm).unwrap();
    assert_computed_torque_matches(chain.clone(), NoFriction, 1e-12);
    assert_computed_torque_matches(chain, CoulombFriction::paper(), 1e-12);
}

fn ratfc(seed: u64, n_l: (usize, usize)) -> Tfcmac {
    common::tfcmac(
        10,
        2,
        n_l.0,
        n_l.1,
        1.0,
        Init::Uniform {
            amplitude: 0.5,
            seed,
        },
    )
}

#[test]
fn ratfc_torque_is_eq_19() {
    let gains = Gains::paper();
    let net = ratfc(3, (2, 3));
    let mut ctl = NeuralController::new(
        net.clone(),
        InputVector::Lewis,
        gains.clone(),
        LearningRates::ratfc(0.0, 0.0, 0.0),
        AdaptOptions::default(),
    )
    .unwrap();
    let mut tau = [0.0; 2];
    ctl.update(0.0, 1e-3, meas(), refs(), &mut tau).unwrap();
    let (alpha, x) = alpha_and_x(&gains.lambda);
    assert_eq!(ctl.input(), &x[..]);
    let (n_l, n_i) = (6, 10);
    let (r, _, _) = fields(&x, net.means(), net.widths(), n_l);
    let p = net.consequents();
    for j in 0..2 {
        // f̂_j = (P_j X)ᵀ r, Eq. (17).
        let mut f = 0.0;
        for l in 0..n_l {
            let w: f64 = (0..n_i).map(|t| p[(j * n_l + l) * n_i + t] * x[t]).sum();
            f += w * r[l];
        }
        assert_relative_eq!(ctl.f_hat()[j], f, epsilon = 1e-13);
        assert_relative_eq!(
            tau[j],
            f + 20.0 * alpha[j] + 0.3 * alpha[j].signum(),
            epsilon = 1e-12
        );
    }
    let tel = ctl.telemetry();
    assert_eq!(tel.alpha, &alpha[..]);
    assert!(!tel.saturated);
    assert_relative_eq!(
        tel.param_norm.unwrap(),
        net.params().iter().map(|v| v * v).sum::<f64>().sqrt(),
        // An in-order sum: a different rounding order than the lanes of
        // `fcmac::sum_of_squares`, so equal only to rounding.
        max_relative = 1e-14
    );
}

/// The generic law equals Eqs. (22)–(24) written out by hand, for two
/// outputs, a non-identity Γ and one forward-Euler step.
#[test]
fn generic_law_equals_eqs_22_to_24() {
    let gains = Gains::new(vec![3.0, 4.0], vec![2.0, 5.0], 0.1).unwrap();
    let net = ratfc(11, (2, 2));
    let (n_l, n_i) = (4, 10);
    let (eta1, eta2, eta3, ts) = (0.7, 0.3, 0.2, 1e-3);
    let gamma = vec![1.0, 2.0, 0.5, 3.0];
    let rates = LearningRates {
        gamma: Some(gamma.clone()),
        ..LearningRates::ratfc(eta1, eta2, eta3)
    };
    let mut ctl = NeuralController::new(
        net.clone(),
        InputVector::Lewis,
        gains.clone(),
        rates,
        AdaptOptions::default(),
    )
    .unwrap();
    let mut tau = [0.0; 2];
    ctl.update(0.0, ts, meas(), refs(), &mut tau).unwrap();
    let (alpha, x) = alpha_and_x(&gains.lambda);
    let (r, rm, rv) = fields(&x, net.means(), net.widths(), n_l);
    let p = net.consequents();
    let after = ctl.approximator();
    // (22): Ṗ_j = η₁ Γ r Xᵀ α_j.
    for j in 0..2 {
        for l in 0..n_l {
            for t in 0..n_i {
                let k = (j * n_l + l) * n_i + t;
                let dp = eta1 * gamma[l] * r[l] * x[t] * alpha[j];
                assert_relative_eq!(
                    after.consequents()[k],
                    p[k] + ts * dp,
                    epsilon = 1e-15,
                    max_relative = 1e-12
                );
            }
        }
    }
    // (23)–(24): ṁ = η₂ Σ_j r_m P_j X α_j, v̇ = η₃ Σ_j r_v P_j X α_j.
    for l in 0..n_l {
        let px: Vec<f64> = (0..2)
            .map(|j| (0..n_i).map(|t| p[(j * n_l + l) * n_i + t] * x[t]).sum())
            .collect();
        for i in 0..n_i {
            let k = l * n_i + i;
            let dm: f64 = (0..2).map(|j| eta2 * rm[k] * px[j] * alpha[j]).sum();
            let dv: f64 = (0..2).map(|j| eta3 * rv[k] * px[j] * alpha[j]).sum();
            assert_relative_eq!(
                after.means()[k],
                net.means()[k] + ts * dm,
                epsilon = 1e-15,
                max_relative = 1e-12
            );
            assert_relative_eq!(
                after.widths()[k],
                net.widths()[k] + ts * dv,
                epsilon = 1e-15,
                max_relative = 1e-12
            );
        }
    }
    // The torque used the parameters before the step.
    let before = net.clone();
    let f = before.evaluate(&x).unwrap();
    assert_relative_eq!(ctl.f_hat()[0], f[0], epsilon = 1e-14);
}

/// The check above can fail: a wrong rate is detected.
#[test]
fn law_check_detects_a_wrong_rate() {
    let gains = Gains::paper();
    let net = ratfc(11, (2, 2));
    let mut ctl = NeuralController::new(
        net.clone(),
        InputVector::Lewis,
        gains.clone(),
        LearningRates::ratfc(1.4, 0.0, 0.0),
        AdaptOptions::default(),
    )
    .unwrap();
    let mut tau = [0.0; 2];
    ctl.update(0.0, 1e-3, meas(), refs(), &mut tau).unwrap();
    let (alpha, x) = alpha_and_x(&gains.lambda);
    let (r, _, _) = fields(&x, net.means(), net.widths(), 4);
    // Predict with η₁ = 0.7 (the wrong one): the prediction misses.
    let k = 3; // output 0, rule 0, term 3
    let predicted = net.consequents()[k] + 1e-3 * 0.7 * r[0] * x[3] * alpha[0];
    assert!((ctl.approximator().consequents()[k] - predicted).abs() > 1e-9);
}

#[test]
fn cmac_law_is_singleton_gradient() {
    // Lin and Peng (2004): ŵ̇_ol = η_w r_l α_o (means and widths fixed here).
    let gains = Gains::paper();
    let spec = CmacSpec {
        ranges: vec![[-1.0, 1.0]; 4],
        layers: 2,
        blocks: 3,
        n_outputs: 2,
        width_scale: 1.0,
        init: Init::Uniform {
            amplitude: 0.3,
            seed: 5,
        },
    };
    let net = Cmac::from_spec(&spec).unwrap();
    let mut ctl = NeuralController::new(
        net.clone(),
        InputVector::State,
        gains.clone(),
        LearningRates::cmac(2.0, 0.0, 0.0),
        AdaptOptions::default(),
    )
    .unwrap();
    let mut tau = [0.0; 2];
    ctl.update(0.0, 1e-3, meas(), refs(), &mut tau).unwrap();
    let (alpha, _) = alpha_and_x(&gains.lambda);
    let x = [Q[0], Q[1], QD[0], QD[1]];
    let (r, _, _) = fields(&x, net.means(), net.widths(), 6);
    for o in 0..2 {
        for l in 0..6 {
            let k = o * 6 + l;
            let expected = net.consequents()[k] + 1e-3 * 2.0 * r[l] * alpha[o];
            assert_relative_eq!(
                ctl.approximator().consequents()[k],
                expected,
                epsilon = 1e-15,
                max_relative = 1e-12
            );
        }
    }
    assert_eq!(ctl.approximator().means(), net.means());
}

#[test]
fn rbf_lewis_law_is_f_phi_alpha_minus_kappa_norm_alpha_f_w() {
    // Lewis et al. (1995): Ŵ̇ = F φ αᵀ − κ ‖α‖ F Ŵ with F = f·I.
    let gains = Gains::paper();
    let spec = RbfSpec {
        ranges: vec![[-1.0, 1.0]; 4],
        centres: RbfCentres::Grid { points: 2 },
        n_outputs: 2,
        width_scale: 1.0,
        adaptive_centres: false,
        init: Init::Uniform {
            amplitude: 1.0,
            seed: 9,
        },
    };
    let net = Rbf::from_spec(&spec).unwrap();
    let n_l = net.n_rules();
    let (f, kappa, ts) = (5.0, 0.8, 1e-3);
    let mut ctl =
        NeuralController::rbf_lewis(net.clone(), InputVector::State, gains.clone(), f, kappa)
            .unwrap();
    let mut tau = [0.0; 2];
    ctl.update(0.0, ts, meas(), refs(), &mut tau).unwrap();
    let (alpha, _) = alpha_and_x(&gains.lambda);
    let norm = (alpha[0] * alpha[0] + alpha[1] * alpha[1]).sqrt();
    let x = [Q[0], Q[1], QD[0], QD[1]];
    let (phi, _, _) = fields(&x, net.means(), net.widths(), n_l);
    let w = net.consequents();
    for o in 0..2 {
        for l in 0..n_l {
            let k = o * n_l + l;
            let wdot = f * phi[l] * alpha[o] - kappa * norm * f * w[k];
            assert_relative_eq!(
                ctl.approximator().consequents()[k],
                w[k] + ts * wdot,
                epsilon = 1e-15,
                max_relative = 1e-12
            );
        }
    }
}

#[test]
fn rcmac_adapts_recurrent_weights_and_advances_memory() {
    let gains = Gains::paper();
    let spec = RecurrentCmacSpec {
        ranges: vec![[-1.0, 1.0]; 4],
        layers: 2,
        blocks: 2,
        n_outputs: 2,
        width_scale: 1.0,
        init: Init::Uniform {
            amplitude: 0.5,
            seed: 1,
        },
        recurrent_init: Init::Uniform {
            amplitude: 0.5,
            seed: 2,
        },
    };
    let net = RecurrentCmac::from_spec(&spec).unwrap();
    let mut ctl = NeuralController::new(
        net.clone(),
        InputVector::State,
        gains,
        LearningRates::rcmac(1.0, 0.1, 0.1, 0.5),
        AdaptOptions::default(),
    )
    .unwrap();
    assert!(ctl.approximator().memory().iter().all(|&m| m == 0.0));
    let mut tau = [0.0; 2];
    // The step on the recurrent weights is T_s η_r (∂f̂/∂wʳ)ᵀ α, from the VJP.
    let probe = net.clone();
    let (alpha, _) = alpha_and_x(&Gains::paper().lambda);
    let x = [Q[0], Q[1], QD[0], QD[1]];
    let g = probe.vjp(&x, &alpha).unwrap();
    ctl.update(0.0, 1e-3, meas(), refs(), &mut tau).unwrap();
    let rw = net.group(ParamKind::RecurrentWeights).unwrap();
    for k in rw {
        assert_relative_eq!(
            ctl.approximator().params()[k],
            net.params()[k] + 1e-3 * 0.5 * g[k],
            epsilon = 1e-15,
            max_relative = 1e-12
        );
    }
    assert!(
        ctl.approximator().memory().iter().any(|&m| m != 0.0),
        "advance() was called"
    );
    ctl.reset();
    assert!(ctl.approximator().memory().iter().all(|&m| m == 0.0));
    assert_eq!(ctl.approximator().params(), net.params());
}

#[test]
fn zero_period_does_not_adapt_and_reset_restores() {
    let net = ratfc(4, (2, 2));
    let mut ctl = NeuralController::new(
        net.clone(),
        InputVector::Lewis,
        Gains::paper(),
        LearningRates::ratfc(1.0, 1.0, 1.0),
        AdaptOptions::default(),
    )
    .unwrap();
    let mut tau = [0.0; 2];
    ctl.update(0.0, 0.0, meas(), refs(), &mut tau).unwrap();
    assert_eq!(ctl.approximator().params(), net.params());
    ctl.update(0.0, 1e-3, meas(), refs(), &mut tau).unwrap();
    assert_ne!(ctl.approximator().params(), net.params());
    ctl.reset();
    assert_eq!(ctl.approximator().params(), net.params());
    assert!(ctl.telemetry().alpha.iter().all(|&a| a == 0.0));
}

#[test]
fn options_saturation_boundary_layer_projection_leakage() {
    let gains = Gains::paper();
    let net = ratfc(4, (2, 2));
    // Torque saturation: clipped and reported.
    let opts = AdaptOptions {
        torque_limit: Some(vec![0.5, 100.0]),
        ..AdaptOptions::default()
    };
    let mut ctl = NeuralController::new(
        net.clone(),
        InputVector::Lewis,
        gains.clone(),
        LearningRates::ratfc(0.0, 0.0, 0.0),
        opts,
    )
    .unwrap();
    let mut tau = [0.0; 2];
    ctl.update(0.0, 1e-3, meas(), refs(), &mut tau).unwrap();
    let unclipped = ctl.f_hat()[0] + 20.0 * ctl.telemetry().alpha[0] - ctl.telemetry().u_r[0];
    assert!(unclipped.abs() > 0.5);
    assert_relative_eq!(tau[0].abs(), 0.5);
    assert_eq!(tau[0].signum(), unclipped.signum());
    assert!(ctl.telemetry().saturated);

    // Boundary layer.
    let opts = AdaptOptions {
        robust: RobustTerm::BoundaryLayer { phi: 10.0 },
        ..AdaptOptions::default()
    };
    let mut ctl = NeuralController::new(
        net.clone(),
        InputVector::Lewis,
        gains.clone(),
        LearningRates::ratfc(0.0, 0.0, 0.0),
        opts,
    )
    .unwrap();
    ctl.update(0.0, 1e-3, meas(), refs(), &mut tau).unwrap();
    let a = ctl.telemetry().alpha[1];
    assert_relative_eq!(ctl.telemetry().u_r[1], -0.3 * a / 10.0, epsilon = 1e-15);

    // Width floor: a huge width rate pulls widths down; they stop at the floor.
    let floor = net.widths().iter().cloned().fold(f64::INFINITY, f64::min) * 0.99;
    let opts = AdaptOptions {
        width_floor: Some(floor),
        param_bound: Some(2.0),
        ..AdaptOptions::default()
    };
    let mut ctl = NeuralController::new(
        net.clone(),
        InputVector::Lewis,
        gains.clone(),
        LearningRates::ratfc(1e6, 1e6, 1e9),
        opts,
    )
    .unwrap();
    for k in 0..20 {
        ctl.update(k as f64 * 1e-3, 1e-3, meas(), refs(), &mut tau)
            .unwrap();
    }
    let w = ctl.approximator().widths();
    assert!(w.iter().all(|&v| v >= floor && v <= 2.0));
    assert!(
        w.iter()
            .any(|&v| (v - floor).abs() < 1e-15 || (v - 2.0).abs() < 1e-15)
    );
    assert!(ctl.approximator().params().iter().all(|v| v.abs() <= 2.0));
    assert!(
        ctl.approximator()
            .params()
            .iter()
            .any(|v| (v.abs() - 2.0).abs() < 1e-15)
    );

    // σ-modification at α = 0 (on the reference): θ̇ = −η₁ σ θ on consequents only.
    let on_ref = Measurement { q: &RQ, dq: &RQD };
    let (eta, sigma, ts) = (2.0, 0.5, 1e-3);
    let opts = AdaptOptions {
        leakage: Leakage::Sigma { sigma },
        ..AdaptOptions::default()
    };
    let mut ctl = NeuralController::new(
        net.clone(),
        InputVector::Lewis,
        gains.clone(),
        LearningRates::ratfc(eta, 1.0, 1.0),
        opts,
    )
    .unwrap();
    ctl.update(0.0, ts, on_ref, refs(), &mut tau).unwrap();
    let c = net.group(ParamKind::Consequents).unwrap();
    for k in 0..net.params().len() {
        let expected = if c.contains(&k) {
            net.params()[k] * (1.0 - ts * eta * sigma)
        } else {
            net.params()[k]
        };
        assert_relative_eq!(ctl.approximator().params()[k], expected, epsilon = 1e-15);
    }
    // e-modification at α = 0 leaks nothing.
    let opts = AdaptOptions {
        leakage: Leakage::EModification { kappa: 3.0 },
        ..AdaptOptions::default()
    };
    let mut ctl = NeuralController::new(
        net.clone(),
        InputVector::Lewis,
        gains,
        LearningRates::ratfc(eta, 1.0, 1.0),
        opts,
    )
    .unwrap();
    ctl.update(0.0, ts, on_ref, refs(), &mut tau).unwrap();
    assert_eq!(ctl.approximator().params(), net.params());
}

fn expect_invalid(r: Result<impl std::fmt::Debug, ControlError>, name: &str) {
    match r {
        Err(ControlError::InvalidParameter { name: n, .. }) => assert_eq!(n, name),
        other => panic!("expected InvalidParameter({name}), got {other:?}"),
    }
}

#[test]
fn bad_construction_is_a_typed_error() {
    let net = ratfc(4, (2, 2));
    let new =
        |input, gains, rates, opts| NeuralController::new(net.clone(), input, gains, rates, opts);
    let ok_rates = LearningRates::ratfc(1.0, 0.1, 0.1);
    let d = AdaptOptions::default;
    // Non-positive-definite K_v, Λ; negative μ.
    expect_invalid(
        new(
            InputVector::Lewis,
            Gains {
                kv: vec![20.0, -1.0],
                ..Gains::paper()
            },
            ok_rates.clone(),
            d(),
        ),
        "kv[1]",
    );
    expect_invalid(
        new(
            InputVector::Lewis,
            Gains {
                lambda: vec![0.0, 40.0],
                ..Gains::paper()
            },
            ok_rates.clone(),
            d(),
        ),
        "lambda[0]",
    );
    expect_invalid(
        new(
            InputVector::Lewis,
            Gains {
                mu: -0.3,
                ..Gains::paper()
            },
            ok_rates.clone(),
            d(),
        ),
        "mu",
    );
    expect_invalid(
        Pd::new(Gains {
            kv: vec![f64::NAN, 1.0],
            ..Gains::paper()
        }),
        "kv[0]",
    );
    expect_invalid(
        ComputedTorque::new(
            TwoLinkArm::paper(),
            NoFriction,
            Gains {
                mu: -1.0,
                ..Gains::paper()
            },
        ),
        "mu",
    );
    // Negative learning rates, bad Γ.
    expect_invalid(
        new(
            InputVector::Lewis,
            Gains::paper(),
            LearningRates::ratfc(-1.0, 0.0, 0.0),
            d(),
        ),
        "rates.consequents",
    );
    expect_invalid(
        new(
            InputVector::Lewis,
            Gains::paper(),
            LearningRates::ratfc(1.0, 0.0, -0.1),
            d(),
        ),
        "rates.widths",
    );
    expect_invalid(
        new(
            InputVector::Lewis,
            Gains::paper(),
            LearningRates {
                gamma: Some(vec![1.0, 1.0, 0.0, 1.0]),
                ..ok_rates.clone()
            },
            d(),
        ),
        "rates.gamma[2]",
    );
    assert!(matches!(
        new(
            InputVector::Lewis,
            Gains::paper(),
            LearningRates {
                gamma: Some(vec![1.0]),
                ..ok_rates.clone()
            },
            d()
        ),
        Err(ControlError::DimensionMismatch {
            what: "rates.gamma",
            expected: 4,
            got: 1
        })
    ));
    // Dimension mismatches: the approximator has 10 inputs (Lewis, n = 2), not 4 (State).
    assert!(matches!(
        new(InputVector::State, Gains::paper(), ok_rates.clone(), d()),
        Err(ControlError::DimensionMismatch {
            what: "approximator inputs",
            expected: 4,
            got: 10
        })
    ));
    let three = Gains::new(vec![1.0; 3], vec![1.0; 3], 0.1).unwrap();
    assert!(matches!(
        new(InputVector::Lewis, three.clone(), ok_rates.clone(), d()),
        Err(ControlError::DimensionMismatch {
            what: "approximator outputs",
            expected: 3,
            got: 2
        })
    ));
    assert!(matches!(
        ComputedTorque::new(TwoLinkArm::paper(), NoFriction, three),
        Err(ControlError::DimensionMismatch { .. })
    ));
    // Options.
    let opts = |o: AdaptOptions| new(InputVector::Lewis, Gains::paper(), ok_rates.clone(), o);
    expect_invalid(
        opts(AdaptOptions {
            robust: RobustTerm::BoundaryLayer { phi: -1.0 },
            ..d()
        }),
        "robust.boundary_layer.phi",
    );
    expect_invalid(
        opts(AdaptOptions {
            width_floor: Some(0.0),
            ..d()
        }),
        "width_floor",
    );
    expect_invalid(
        opts(AdaptOptions {
            width_floor: Some(10.0),
            ..d()
        }),
        "initial width θ[120]",
    );
    expect_invalid(
        opts(AdaptOptions {
            param_bound: Some(f64::NAN),
            ..d()
        }),
        "param_bound",
    );
    expect_invalid(
        opts(AdaptOptions {
            leakage: Leakage::Sigma { sigma: -1.0 },
            ..d()
        }),
        "leakage.sigma.sigma",
    );
    expect_invalid(
        opts(AdaptOptions {
            leakage: Leakage::EModification { kappa: f64::NAN },
            ..d()
        }),
        "leakage.e_modification.kappa",
    );
    expect_invalid(
        opts(AdaptOptions {
            torque_limit: Some(vec![1.0, 0.0]),
            ..d()
        }),
        "torque_limit[1]",
    );
    assert!(matches!(
        opts(AdaptOptions {
            torque_limit: Some(vec![1.0]),
            ..d()
        }),
        Err(ControlError::DimensionMismatch {
            what: "torque_limit",
            ..
        })
    ));
}

#[test]
fn bad_update_input_is_a_typed_error_and_leaves_tau() {
    let net = ratfc(4, (2, 2));
    let mut ctl = NeuralController::new(
        net.clone(),
        InputVector::Lewis,
        Gains::paper(),
        LearningRates::ratfc(1.0, 0.1, 0.1),
        AdaptOptions::default(),
    )
    .unwrap();
    let mut pd = Pd::new(Gains::paper()).unwrap();
    let mut ct = ComputedTorque::new(TwoLinkArm::paper(), NoFriction, Gains::paper()).unwrap();
    let controllers: [&mut dyn Controller; 3] = [&mut ctl, &mut pd, &mut ct];
    let nan = [f64::NAN, 0.0];
    let inf = [0.0, f64::INFINITY];
    for c in controllers {
        let mut tau = [7.0; 2];
        let r = c.update(
            0.0,
            1e-3,
            Measurement { q: &nan, dq: &QD },
            refs(),
            &mut tau,
        );
        assert!(
            matches!(
                r,
                Err(ControlError::NonFinite {
                    what: "q",
                    index: 0,
                    ..
                })
            ),
            "{r:?}"
        );
        let r = c.update(0.0, 1e-3, Measurement { q: &Q, dq: &inf }, refs(), &mut tau);
        assert!(
            matches!(
                r,
                Err(ControlError::NonFinite {
                    what: "dq",
                    index: 1,
                    ..
                })
            ),
            "{r:?}"
        );
        let bad_ref = ReferenceSample {
            ddq: &nan,
            ..refs()
        };
        let r = c.update(0.0, 1e-3, meas(), bad_ref, &mut tau);
        assert!(
            matches!(
                r,
                Err(ControlError::NonFinite {
                    what: "reference.ddq",
                    ..
                })
            ),
            "{r:?}"
        );
        let r = c.update(
            0.0,
            1e-3,
            Measurement { q: &[0.0], dq: &QD },
            refs(),
            &mut tau,
        );
        assert!(
            matches!(
                r,
                Err(ControlError::DimensionMismatch {
                    what: "q",
                    expected: 2,
                    got: 1
                })
            ),
            "{r:?}"
        );
        let r = c.update(0.0, -1e-3, meas(), refs(), &mut tau);
        assert!(
            matches!(r, Err(ControlError::InvalidPeriod { .. })),
            "{r:?}"
        );
        let r = c.update(0.0, f64::NAN, meas(), refs(), &mut tau);
        assert!(
            matches!(r, Err(ControlError::InvalidPeriod { .. })),
            "{r:?}"
        );
        assert_eq!(tau, [7.0; 2], "tau untouched on error");
        let mut short = [0.0; 1];
        let r = c.update(0.0, 1e-3, meas(), refs(), &mut short);
        assert!(
            matches!(r, Err(ControlError::DimensionMismatch { what: "tau", .. })),
            "{r:?}"
        );
    }
}

#[test]
fn overflowing_approximator_is_an_error_not_a_non_finite_torque() {
    let mut net = ratfc(4, (2, 2));
    let c = net.group(ParamKind::Consequents).unwrap();
    let mut theta = net.params().to_vec();
    for k in c {
        theta[k] = 1e308;
    }
    net.set_params(&theta).unwrap();
    let mut ctl = NeuralController::new(
        net,
        InputVector::Lewis,
        Gains::paper(),
        LearningRates::ratfc(1.0, 0.0, 0.0),
        AdaptOptions::default(),
    )
    .unwrap();
    let mut tau = [7.0; 2];
    // Large but finite inputs: f̂ overflows.
    let big = [5.0, 5.0];
    let r = ctl.update(
        0.0,
        1e-3,
        Measurement {
            q: &[-5.0, -5.0],
            dq: &[-5.0, -5.0],
        },
        ReferenceSample {
            q: &big,
            dq: &big,
            ddq: &big,
        },
        &mut tau,
    );
    assert!(
        matches!(
            r,
            Err(ControlError::NonFinite {
                what: "f_hat" | "tau",
                ..
            }) | Err(ControlError::Approximator(_))
        ),
        "{r:?}"
    );
    assert_eq!(tau, [7.0; 2]);
}

#[test]
fn configs_round_trip_through_serde() {
    let opts = AdaptOptions {
        robust: RobustTerm::BoundaryLayer { phi: 0.05 },
        width_floor: Some(0.01),
        param_bound: Some(50.0),
        leakage: Leakage::EModification { kappa: 0.1 },
        torque_limit: Some(vec![100.0, 50.0]),
    };
    let s = serde_json::to_string(&opts).unwrap();
    assert_eq!(serde_json::from_str::<AdaptOptions>(&s).unwrap(), opts);
    assert_eq!(
        serde_json::from_str::<AdaptOptions>("{}").unwrap(),
        AdaptOptions::default()
    );
    assert!(serde_json::from_str::<AdaptOptions>(r#"{"robus":"sign"}"#).is_err());
    let r: LearningRates = serde_json::from_str(r#"{"consequents": 2.0}"#).unwrap();
    assert_eq!(r, LearningRates::consequents_only(2.0));
    assert!(serde_json::from_str::<LearningRates>(r#"{"consequents": 2.0, "eta": 1}"#).is_err());
    let i: InputVector = serde_json::from_str(r#""state""#).unwrap();
    assert_eq!(i, InputVector::State);
    assert_eq!(InputVector::default(), InputVector::Lewis);
    assert_eq!(InputVector::Lewis.len(7), 35);
    assert_eq!(InputVector::State.len(7), 14);
}

fn wild() -> impl proptest::strategy::Strategy<Value = f64> {
    use proptest::prelude::*;
    prop_oneof![
        4 => -2.0f64..2.0,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => prop::num::f64::NORMAL,
        1 => 1e305f64..1e308,
        1 => -1e308f64..-1e305,
    ]
}

proptest::proptest! {
    #![proptest_config(proptest::test_runner::Config {
        cases: 256,
        rng_seed: proptest::test_runner::RngSeed::Fixed(4),
        failure_persistence: None,
        ..Default::default()
    })]

    /// Whatever the measurement (NaN, ±∞, huge), every controller either
    /// writes a finite torque or returns an error and leaves τ untouched.
    #[test]
    fn never_a_non_finite_torque(q in proptest::array::uniform2(wild()), qd in proptest::array::uniform2(wild()),
                                 steps in 1usize..4) {
        let mut net = ratfc(4, (2, 2));
        let mut theta = net.params().to_vec();
        for t in &mut theta[..80] {
            *t *= 1e300;
        }
        net.set_params(&theta).unwrap();
        let mut ctl = NeuralController::new(
            net,
            InputVector::Lewis,
            Gains::paper(),
            LearningRates::ratfc(1e300, 1.0, 1.0),
            AdaptOptions::default(),
        )
        .unwrap();
        let mut pd = Pd::new(Gains::paper()).unwrap();
        let mut ct = ComputedTorque::new(TwoLinkArm::paper(), NoFriction, Gains::paper()).unwrap();
        let controllers: [&mut dyn Controller; 3] = [&mut ctl, &mut pd, &mut ct];
        for c in controllers {
            for _ in 0..steps {
                let mut tau = [7.0; 2];
                match c.update(0.0, 1e-3, Measurement { q: &q, dq: &qd }, refs(), &mut tau) {
                    Ok(()) => proptest::prop_assert!(tau.iter().all(|t| t.is_finite()), "{tau:?}"),
                    Err(_) => proptest::prop_assert_eq!(tau, [7.0; 2]),
                }
            }
        }
    }
}
