//! `M`, `V`, `G` and forward dynamics for the closed-form arm, the same arm
//! as a chain, and a 7-link chain (the Pinocchio fixture robot).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::DMatrix;
use robot_dynamics::{
    ChainSpec, DynamicsWorkspace, NoFriction, RigidBody, SerialChain, TwoLinkArm,
    forward_dynamics_into,
};

fn seven_link() -> SerialChain {
    #[derive(serde::Deserialize)]
    struct Robot {
        name: String,
        spec: ChainSpec,
    }
    #[derive(serde::Deserialize)]
    struct Fixtures {
        robots: Vec<Robot>,
    }
    let f: Fixtures = serde_json::from_str(include_str!("../fixtures/pinocchio.json")).unwrap();
    SerialChain::new(
        f.robots
            .into_iter()
            .find(|r| r.name == "seven_link")
            .unwrap()
            .spec,
    )
    .unwrap()
}

fn bench_model<R: RigidBody>(c: &mut Criterion, name: &str, model: &R) {
    let n = model.dof();
    let q: Vec<f64> = (0..n).map(|i| 0.3 * i as f64 - 0.5).collect();
    let qd: Vec<f64> = (0..n).map(|i| 0.7 - 0.2 * i as f64).collect();
    let tau: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
    let mut ws = model.workspace();
    let mut m = DMatrix::zeros(n, n);
    let mut g = vec![0.0; n];
    let mut qdd = vec![0.0; n];
    let mut dws = DynamicsWorkspace::new(model);
    let mut group = c.benchmark_group(name);
    group.bench_function("M", |b| {
        b.iter(|| model.inertia_into(&mut ws, black_box(&q), &mut m).unwrap())
    });
    group.bench_function("V", |b| {
        b.iter(|| {
            model
                .coriolis_into(&mut ws, black_box(&q), black_box(&qd), &mut m)
                .unwrap()
        })
    });
    group.bench_function("G", |b| {
        b.iter(|| model.gravity_into(&mut ws, black_box(&q), &mut g).unwrap())
    });
    group.bench_function("forward", |b| {
        b.iter(|| {
            forward_dynamics_into(
                model,
                &NoFriction,
                &mut dws,
                black_box(&q),
                black_box(&qd),
                black_box(&tau),
                None,
                &mut qdd,
            )
            .unwrap()
        })
    });
    group.finish();
}

fn benches(c: &mut Criterion) {
    let arm = TwoLinkArm::paper();
    bench_model(c, "two_link_closed_form", &arm);
    bench_model(c, "two_link_chain", &SerialChain::paper_arm());
    bench_model(c, "seven_link_chain", &seven_link());
}

criterion_group!(dynamics, benches);
criterion_main!(dynamics);
