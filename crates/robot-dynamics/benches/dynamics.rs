//! `M`, `V`, `G`, the nonlinear effects `V q̇ + G`, forward and inverse
//! dynamics and the passivity term `f*` for the closed-form arm, the same arm
//! as a chain, the 7-link Pinocchio fixture chain and UR5-like (6 joints) and
//! Panda-like (7 joints) chains, every evaluation with a workspace (no
//! allocation). The chains go through the generic entry points
//! (`forward_dynamics_into`, `inverse_dynamics_into`, `passivity_into`), so
//! that the numbers are what a caller of the crate gets. The `*_paths`
//! groups time `SerialChain`'s own recursions and the two forward-dynamics
//! routes, ABA against CRBA + nonlinear effects + Cholesky.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{Cholesky, DMatrix, DVector};
use robot_dynamics::{
    ChainSpec, DynamicsWorkspace, Inertia, Model, NoFriction, RigidBody, SerialChain, TwoLinkArm,
    forward_dynamics_into, inverse_dynamics_into, passivity_into,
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

/// A UR5-like arm: the joint placements of the `ur_description` URDF, its
/// link masses and centres of mass, diagonal inertias of that size.
const UR5: &str = r#"{
  "joints": [
    {"kind": "revolute", "origin": {"xyz": [0, 0, 0.089159]}, "axis": [0, 0, 1]},
    {"kind": "revolute", "origin": {"xyz": [0, 0.13585, 0], "rpy": [0, 1.5707963267948966, 0]}, "axis": [0, 1, 0]},
    {"kind": "revolute", "origin": {"xyz": [0, -0.1197, 0.425]}, "axis": [0, 1, 0]},
    {"kind": "revolute", "origin": {"xyz": [0, 0, 0.39225], "rpy": [0, 1.5707963267948966, 0]}, "axis": [0, 1, 0]},
    {"kind": "revolute", "origin": {"xyz": [0, 0.093, 0]}, "axis": [0, 0, 1]},
    {"kind": "revolute", "origin": {"xyz": [0, 0, 0.09465]}, "axis": [0, 1, 0]}
  ],
  "links": [
    {"mass": 3.7, "com": [0, 0, 0], "inertia": [[0.010267, 0, 0], [0, 0.010267, 0], [0, 0, 0.00666]]},
    {"mass": 8.393, "com": [0, 0, 0.28], "inertia": [[0.22689, 0, 0], [0, 0.22689, 0], [0, 0, 0.0151074]]},
    {"mass": 2.275, "com": [0, 0, 0.25], "inertia": [[0.049443, 0, 0], [0, 0.049443, 0], [0, 0, 0.004095]]},
    {"mass": 1.219, "com": [0, 0, 0], "inertia": [[0.00255, 0, 0], [0, 0.00255, 0], [0, 0, 0.00217]]},
    {"mass": 1.219, "com": [0, 0, 0], "inertia": [[0.00255, 0, 0], [0, 0.00255, 0], [0, 0, 0.00217]]},
    {"mass": 0.1879, "com": [0, 0, 0], "inertia": [[0.000084, 0, 0], [0, 0.000084, 0], [0, 0, 0.00013]]}
  ]
}"#;

/// A Panda-like arm: the joint placements of `franka_description`, the link
/// masses and centres of mass identified by Gaz et al. (2019), diagonal
/// inertias of that size.
const PANDA: &str = r#"{
  "joints": [
    {"kind": "revolute", "origin": {"xyz": [0, 0, 0.333]}, "axis": [0, 0, 1]},
    {"kind": "revolute", "origin": {"rpy": [-1.5707963267948966, 0, 0]}, "axis": [0, 0, 1]},
    {"kind": "revolute", "origin": {"xyz": [0, -0.316, 0], "rpy": [1.5707963267948966, 0, 0]}, "axis": [0, 0, 1]},
    {"kind": "revolute", "origin": {"xyz": [0.0825, 0, 0], "rpy": [1.5707963267948966, 0, 0]}, "axis": [0, 0, 1]},
    {"kind": "revolute", "origin": {"xyz": [-0.0825, 0.384, 0], "rpy": [-1.5707963267948966, 0, 0]}, "axis": [0, 0, 1]},
    {"kind": "revolute", "origin": {"rpy": [1.5707963267948966, 0, 0]}, "axis": [0, 0, 1]},
    {"kind": "revolute", "origin": {"xyz": [0.088, 0, 0], "rpy": [1.5707963267948966, 0, 0]}, "axis": [0, 0, 1]}
  ],
  "links": [
    {"mass": 4.970684, "com": [0.003875, 0.002081, -0.04762], "inertia": [[0.70337, 0, 0], [0, 0.70661, 0], [0, 0, 0.0091170]]},
    {"mass": 0.646926, "com": [-0.003141, -0.02872, 0.003495], "inertia": [[0.0079620, 0, 0], [0, 0.02811, 0], [0, 0, 0.025995]]},
    {"mass": 3.228604, "com": [0.027518, 0.039252, -0.066502], "inertia": [[0.037242, 0, 0], [0, 0.036155, 0], [0, 0, 0.01083]]},
    {"mass": 3.587895, "com": [-0.05317, 0.104419, 0.027454], "inertia": [[0.025853, 0, 0], [0, 0.019552, 0], [0, 0, 0.028323]]},
    {"mass": 1.225946, "com": [-0.011953, 0.041065, -0.038437], "inertia": [[0.035549, 0, 0], [0, 0.029474, 0], [0, 0, 0.008627]]},
    {"mass": 1.666555, "com": [0.060149, -0.014117, -0.010517], "inertia": [[0.0019640, 0, 0], [0, 0.004354, 0], [0, 0, 0.005433]]},
    {"mass": 0.735522, "com": [0.010517, -0.004252, 0.061597], "inertia": [[0.012516, 0, 0], [0, 0.010027, 0], [0, 0, 0.004815]]}
  ]
}"#;

fn chain(json: &str) -> SerialChain {
    SerialChain::new(serde_json::from_str(json).unwrap()).unwrap()
}

fn bench_model<R: RigidBody>(c: &mut Criterion, name: &str, model: &R) {
    let n = model.dof();
    let q: Vec<f64> = (0..n).map(|i| 0.3 * i as f64 - 0.5).collect();
    let qd: Vec<f64> = (0..n).map(|i| 0.7 - 0.2 * i as f64).collect();
    let tau: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
    let qd_r: Vec<f64> = (0..n).map(|i| 0.5 - 0.1 * i as f64).collect();
    let zero = vec![0.0; n];
    let mut ws = model.workspace();
    let mut m = DMatrix::zeros(n, n);
    let mut g = vec![0.0; n];
    let mut qdd = vec![0.0; n];
    let mut out = vec![0.0; n];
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
    // V q̇ + G: inverse dynamics at q̈ = 0.
    group.bench_function("nle", |b| {
        b.iter(|| {
            inverse_dynamics_into(
                model,
                &NoFriction,
                &mut dws,
                black_box(&q),
                black_box(&qd),
                &zero,
                &mut out,
            )
            .unwrap()
        })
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
    group.bench_function("inverse", |b| {
        b.iter(|| {
            inverse_dynamics_into(
                model,
                &NoFriction,
                &mut dws,
                black_box(&q),
                black_box(&qd),
                black_box(&tau),
                &mut out,
            )
            .unwrap()
        })
    });
    group.bench_function("passivity", |b| {
        b.iter(|| {
            passivity_into(
                model,
                &NoFriction,
                &mut dws,
                black_box(&q),
                black_box(&qd),
                black_box(&qd_r),
                black_box(&tau),
                &mut out,
            )
            .unwrap()
        })
    });
    group.finish();
}

/// `SerialChain`'s own methods, and forward dynamics by CRBA + Cholesky.
fn bench_chain_paths(c: &mut Criterion, name: &str, chain: &SerialChain) {
    let n = chain.dof();
    let q: Vec<f64> = (0..n).map(|i| 0.3 * i as f64 - 0.5).collect();
    let qd: Vec<f64> = (0..n).map(|i| 0.7 - 0.2 * i as f64).collect();
    let tau: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
    let qd_r: Vec<f64> = (0..n).map(|i| 0.5 - 0.1 * i as f64).collect();
    let mut ws = chain.workspace();
    let mut out = vec![0.0; n];
    let mut m = DMatrix::zeros(n, n);
    let mut rhs = DVector::zeros(n);
    let mut group = c.benchmark_group(format!("{name}_paths"));
    group.bench_function("rnea", |b| {
        b.iter(|| {
            chain
                .rnea_into(
                    &mut ws,
                    black_box(&q),
                    black_box(&qd),
                    black_box(&tau),
                    &mut out,
                )
                .unwrap()
        })
    });
    group.bench_function("passivity_rnea", |b| {
        b.iter(|| {
            chain
                .passivity_rnea_into(
                    &mut ws,
                    black_box(&q),
                    black_box(&qd),
                    black_box(&qd_r),
                    black_box(&tau),
                    &mut out,
                )
                .unwrap()
        })
    });
    group.bench_function("aba", |b| {
        b.iter(|| {
            chain
                .aba_into(
                    &mut ws,
                    black_box(&q),
                    black_box(&qd),
                    black_box(&tau),
                    &mut out,
                )
                .unwrap()
        })
    });
    group.bench_function("crba_cholesky", |b| {
        b.iter(|| {
            chain.inertia_into(&mut ws, black_box(&q), &mut m).unwrap();
            chain
                .nonlinear_effects_into(&mut ws, black_box(&q), black_box(&qd), &mut out)
                .unwrap();
            for i in 0..n {
                rhs[i] = tau[i] - out[i];
            }
            let chol = Cholesky::new(std::mem::replace(&mut m, DMatrix::zeros(0, 0))).unwrap();
            chol.solve_mut(&mut rhs);
            m = chol.unpack_dirty();
        })
    });
    group.finish();
}

fn benches(c: &mut Criterion) {
    let arm = TwoLinkArm::paper();
    bench_model(c, "two_link_closed_form", &arm);
    bench_model(c, "two_link_chain", &SerialChain::paper_arm());
    bench_model(c, "seven_link_chain", &seven_link());
    bench_model(c, "ur5_chain", &chain(UR5));
    bench_model(c, "panda_chain", &chain(PANDA));
    bench_chain_paths(c, "ur5", &chain(UR5));
    bench_chain_paths(c, "panda", &chain(PANDA));
}

criterion_group!(dynamics, benches);
criterion_main!(dynamics);
