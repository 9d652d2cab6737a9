//! One controller update (evaluate + adapt) at the paper's size and at 7 joints.

use std::hint::black_box;

use adaptive_control::{
    AdaptOptions, ComputedTorque, Controller, Gains, InputVector, LearningRates, Measurement,
    NeuralController, Pd, ReferenceSample,
};
use criterion::{Criterion, criterion_group, criterion_main};
use fcmac::{ConsequentForm, Init, Tfcmac, TfcmacSpec};
use robot_dynamics::{CoulombFriction, TwoLinkArm};

/// A RATFC for `n` joints with Lewis input (5n inputs) and 4 layers × 5 blocks = 20 rules.
fn ratfc(n: usize) -> NeuralController<Tfcmac> {
    let net = Tfcmac::from_spec(&TfcmacSpec {
        ranges: vec![[-1.0, 1.0]; 5 * n],
        layers: 4,
        blocks: 5,
        n_outputs: n,
        width_scale: 1.0,
        consequent: ConsequentForm::PaperLinear,
        init: Init::Uniform {
            amplitude: 0.1,
            seed: 1,
        },
    })
    .unwrap();
    let gains = Gains::new(vec![20.0; n], vec![40.0; n], 0.3).unwrap();
    NeuralController::new(
        net,
        InputVector::Lewis,
        gains,
        LearningRates::ratfc(10.0, 0.1, 0.1),
        AdaptOptions::default(),
    )
    .unwrap()
}

fn bench_update(c: &mut Criterion, name: &str, ctl: &mut dyn Controller) {
    let n = ctl.dof();
    let q: Vec<f64> = (0..n).map(|i| 0.05 * i as f64 - 0.1).collect();
    let qd: Vec<f64> = (0..n).map(|i| 0.02 * i as f64).collect();
    let rq: Vec<f64> = (0..n).map(|i| 0.03 * i as f64).collect();
    let rqd = vec![0.1; n];
    let rqdd = vec![-0.05; n];
    let mut tau = vec![0.0; n];
    let mut t = 0.0;
    c.bench_function(name, |b| {
        b.iter(|| {
            t += 1e-3;
            ctl.update(
                black_box(t),
                1e-3,
                Measurement {
                    q: black_box(&q),
                    dq: &qd,
                },
                ReferenceSample {
                    q: &rq,
                    dq: &rqd,
                    ddq: &rqdd,
                },
                &mut tau,
            )
            .unwrap();
            black_box(&tau);
        })
    });
}

/// The approximator alone (evaluate + VJP + step), for reference.
fn bench_approximator(c: &mut Criterion) {
    use fcmac::Approximator;
    let mut net = Tfcmac::from_spec(&TfcmacSpec {
        ranges: vec![[-1.0, 1.0]; 10],
        layers: 4,
        blocks: 5,
        n_outputs: 2,
        width_scale: 1.0,
        consequent: ConsequentForm::PaperLinear,
        init: Init::Uniform {
            amplitude: 0.1,
            seed: 1,
        },
    })
    .unwrap();
    let x: Vec<f64> = (0..10).map(|i| 0.05 * i as f64 - 0.2).collect();
    let mut y = [0.0; 2];
    let mut g = vec![0.0; net.params().len()];
    let step = vec![0.0; net.params().len()];
    let mut ws = net.workspace();
    c.bench_function("tfcmac_evaluate/10in_20rules_2out", |b| {
        b.iter(|| net.evaluate_into(&mut ws, black_box(&x), &mut y).unwrap())
    });
    c.bench_function("tfcmac_vjp/10in_20rules_2out", |b| {
        b.iter(|| {
            net.vjp_into(&mut ws, black_box(&x), &[0.1, -0.2], &mut g)
                .unwrap()
        })
    });
    c.bench_function("tfcmac_apply_step/10in_20rules_2out", |b| {
        b.iter(|| net.apply_step(&mut ws, black_box(&step)).unwrap())
    });
}

fn benches(c: &mut Criterion) {
    bench_approximator(c);
    bench_update(c, "ratfc_update/2dof_10in_20rules", &mut ratfc(2));
    bench_update(c, "ratfc_update/7dof_35in_20rules", &mut ratfc(7));
    bench_update(c, "pd_update/2dof", &mut Pd::new(Gains::paper()).unwrap());
    bench_update(
        c,
        "computed_torque_update/2dof",
        &mut ComputedTorque::new(
            TwoLinkArm::paper(),
            CoulombFriction::paper(),
            Gains::paper(),
        )
        .unwrap(),
    );
}

criterion_group!(update, benches);
criterion_main!(update);
