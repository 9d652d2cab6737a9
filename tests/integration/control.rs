//! Integration tests: control.
//!
//! The controllers of `adaptive-control` on the paper's plant from
//! `robot-dynamics` (arm (29)–(30), Coulomb friction and disturbance (31)),
//! with approximators from `fcmac` and controller settings loaded from TOML
//! the way scenario files give them: a sampled-data loop at 1 ms with the
//! torque held between samples and RK4 substeps of the plant.

use adaptive_control::{
    AdaptOptions, ComputedTorque, Controller, Gains, InputVector, LearningRates, Measurement,
    NeuralController, NoFriction, Pd, ReferenceSample, ReferenceTrajectory, SineReference,
};
use fcmac::{ConsequentForm, Init, Tfcmac, TfcmacSpec};
use robot_dynamics::{CoulombFriction, DynamicsWorkspace, TwoLinkArm, forward_dynamics_into};

const PERIOD: f64 = 1e-3;
const SUBSTEPS: usize = 4;

/// Runs `ctl` on the paper's plant for `t_end` seconds from
/// `q = [0.09, −0.09], q̇ = 0`; returns the per-joint RMSE of `e` over the
/// second half and the largest |τ|.
fn run(ctl: &mut dyn Controller, t_end: f64) -> ([f64; 2], f64) {
    let arm = TwoLinkArm::paper();
    let friction = CoulombFriction::paper();
    let mut ws = DynamicsWorkspace::new(&arm);
    let reference = SineReference::paper();
    let (mut rq, mut rqd, mut rqdd) = ([0.0; 2], [0.0; 2], [0.0; 2]);
    let mut y = [0.09, -0.09, 0.0, 0.0];
    let mut tau = [0.0; 2];
    let steps = (t_end / PERIOD).round() as usize;
    let (mut sq, mut count, mut tau_max) = ([0.0; 2], 0usize, 0.0f64);
    let mut deriv = |t: f64, y: &[f64; 4], tau: &[f64; 2]| -> [f64; 4] {
        let taud = [0.2 * t.sin(), 0.2 * t.sin()];
        let mut qdd = [0.0; 2];
        forward_dynamics_into(
            &arm,
            &friction,
            &mut ws,
            &y[..2],
            &y[2..],
            tau,
            Some(&taud),
            &mut qdd,
        )
        .unwrap();
        [y[2], y[3], qdd[0], qdd[1]]
    };
    for k in 0..steps {
        let t = k as f64 * PERIOD;
        reference.sample_into(t, &mut rq, &mut rqd, &mut rqdd);
        let period = if k == 0 { 0.0 } else { PERIOD };
        ctl.update(
            t,
            period,
            Measurement {
                q: &y[..2],
                dq: &y[2..],
            },
            ReferenceSample {
                q: &rq,
                dq: &rqd,
                ddq: &rqdd,
            },
            &mut tau,
        )
        .unwrap();
        tau_max = tau_max.max(tau[0].abs()).max(tau[1].abs());
        if t >= 0.5 * t_end {
            for i in 0..2 {
                sq[i] += (rq[i] - y[i]).powi(2);
            }
            count += 1;
        }
        let h = PERIOD / SUBSTEPS as f64;
        for s in 0..SUBSTEPS {
            let ts = t + s as f64 * h;
            let k1 = deriv(ts, &y, &tau);
            let add = |a: &[f64; 4], k: &[f64; 4], c: f64| {
                std::array::from_fn::<f64, 4, _>(|i| a[i] + c * k[i])
            };
            let k2 = deriv(ts + 0.5 * h, &add(&y, &k1, 0.5 * h), &tau);
            let k3 = deriv(ts + 0.5 * h, &add(&y, &k2, 0.5 * h), &tau);
            let k4 = deriv(ts + h, &add(&y, &k3, h), &tau);
            for i in 0..4 {
                y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
    }
    let rmse = [(sq[0] / count as f64).sqrt(), (sq[1] / count as f64).sqrt()];
    (rmse, tau_max)
}

/// A RATFC configured from TOML text (the scenario-file path). State input
/// `X = [q, q̇]` and affine consequents (a constant per rule, for the
/// gravity torque, which `w = PX` cannot produce near `X = 0`): with the
/// Lewis input (10 inputs) the product of ten Gaussians fires weakly and
/// the same rates track about ten times worse on this plant.
fn ratfc_from_toml() -> NeuralController<Tfcmac> {
    let gains: Gains =
        toml::from_str("kv = [20.0, 20.0]\nlambda = [40.0, 40.0]\nmu = 0.3").unwrap();
    assert_eq!(gains, Gains::paper());
    let rates: LearningRates =
        toml::from_str("consequents = 200.0\nmeans = 0.0\nwidths = 0.0").unwrap();
    let options: AdaptOptions = toml::from_str("width_floor = 0.05\nparam_bound = 1000.0").unwrap();
    let input: InputVector = toml::from_str::<toml::Table>("input = \"state\"").unwrap()["input"]
        .clone()
        .try_into()
        .unwrap();
    let net = Tfcmac::from_spec(&TfcmacSpec {
        ranges: vec![[-0.2, 0.2], [-0.2, 0.2], [-0.5, 0.5], [-0.5, 0.5]],
        layers: 4,
        blocks: 5,
        n_outputs: 2,
        width_scale: 2.0,
        consequent: ConsequentForm::Affine,
        init: Init::Zeros,
    })
    .unwrap();
    NeuralController::new(net, input, gains, rates, options).unwrap()
}

#[test]
fn controllers_track_the_paper_reference_in_the_expected_order() {
    let t_end = 10.0;
    let (pd, pd_tau) = run(&mut Pd::new(Gains::paper()).unwrap(), t_end);
    let (ct, ct_tau) = run(
        &mut ComputedTorque::new(TwoLinkArm::paper(), NoFriction, Gains::paper()).unwrap(),
        t_end,
    );
    let mut ratfc = ratfc_from_toml();
    let (nn, nn_tau) = run(&mut ratfc, t_end);
    eprintln!("RMSE (second half): PD {pd:?}, RATFC {nn:?}, computed torque {ct:?}");
    eprintln!("max |τ|: PD {pd_tau}, RATFC {nn_tau}, computed torque {ct_tau}");
    for x in [pd_tau, ct_tau, nn_tau] {
        assert!(x.is_finite() && x < 1e4);
    }
    for i in 0..2 {
        // Exact model compensation is the best one can do; PD (no model at all) the worst.
        assert!(
            ct[i] < nn[i],
            "joint {i}: computed torque {} vs RATFC {}",
            ct[i],
            nn[i]
        );
        assert!(
            nn[i] < 0.5 * pd[i],
            "joint {i}: RATFC {} vs PD {}",
            nn[i],
            pd[i]
        );
    }
    assert!(ratfc.telemetry().param_norm.unwrap() > 0.0);
}
