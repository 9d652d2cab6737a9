//! `M`, `V`, `G`, forward and inverse dynamics of the shipped UR5 and Panda
//! URDFs (`robots/`), as a user calls them: `SerialChain::from_urdf_file`
//! with the default options, then `Inertia::inertia_into`,
//! `Coriolis::coriolis_into`, `Gravity::gravity_into`,
//! `forward_dynamics_into` and `inverse_dynamics_into` with a workspace (no
//! friction, no allocation). Each iteration takes the next of
//! [`STATES`] deterministic states, the same states as the Pinocchio timing
//! program `benches/pinocchio/timing.cpp` (`benches/pinocchio/compare.py`
//! runs both and prints the table of `docs/performance.md`).
//!
//! Before timing, each group prints a check line to stderr (`check <arm>
//! <op> <sum>`: the sum of every output over the states) that the script
//! compares with the C++ program's.

use std::hint::black_box;
use std::path::PathBuf;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::DMatrix;
use robot_dynamics::{
    Coriolis, DynamicsWorkspace, Gravity, Inertia, Model, NoFriction, SerialChain, UrdfOptions,
    forward_dynamics_into, inverse_dynamics_into,
};

/// Number of states cycled over (a power of two, as in `timing.cpp`).
const STATES: usize = 64;

/// `x − ⌊x⌋`.
fn frac(x: f64) -> f64 {
    x - x.floor()
}

/// The `k`-th quasi-random number of coordinate `i` with offset `off`:
/// `frac(off + k φ + i (√2 − 1))`, the formula `timing.cpp` evaluates in the
/// same order.
fn unit(k: usize, i: usize, off: f64) -> f64 {
    frac(off + k as f64 * 0.618_033_988_749_894_9 + i as f64 * 0.414_213_562_373_095_03)
}

/// One state: `q` within the joint limits, `v`, `a` in `[−2, 2]`, `τ` in
/// `[−20, 20]`.
struct State {
    q: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    tau: Vec<f64>,
}

fn states(lo: &[f64], hi: &[f64]) -> Vec<State> {
    let n = lo.len();
    (0..STATES)
        .map(|k| State {
            q: (0..n)
                .map(|i| lo[i] + (hi[i] - lo[i]) * unit(k, i, 0.1))
                .collect(),
            v: (0..n).map(|i| -2.0 + 4.0 * unit(k, i, 0.3)).collect(),
            a: (0..n).map(|i| -2.0 + 4.0 * unit(k, i, 0.5)).collect(),
            tau: (0..n).map(|i| -20.0 + 40.0 * unit(k, i, 0.7)).collect(),
        })
        .collect()
}

fn bench_arm(c: &mut Criterion, name: &str, file: &str) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("robots")
        .join(file);
    let arm = SerialChain::from_urdf_file(&path, &UrdfOptions::default()).unwrap();
    let chain = &arm.chain;
    let n = chain.dof();
    let lo: Vec<f64> = arm.limits.iter().map(|l| l.lower.unwrap()).collect();
    let hi: Vec<f64> = arm.limits.iter().map(|l| l.upper.unwrap()).collect();
    let states = states(&lo, &hi);
    let mut ws = chain.workspace();
    let mut dws = DynamicsWorkspace::new(chain);
    let mut m = DMatrix::zeros(n, n);
    let mut out = vec![0.0; n];

    // The check sums (M: upper triangle, as Pinocchio's crba fills it).
    let mut sums = [0.0; 5];
    for s in &states {
        chain.inertia_into(&mut ws, &s.q, &mut m).unwrap();
        sums[0] += (0..n)
            .flat_map(|c| (0..=c).map(move |r| (r, c)))
            .map(|(r, c)| m[(r, c)])
            .sum::<f64>();
        chain.coriolis_into(&mut ws, &s.q, &s.v, &mut m).unwrap();
        sums[1] += m.sum();
        chain.gravity_into(&mut ws, &s.q, &mut out).unwrap();
        sums[2] += out.iter().sum::<f64>();
        forward_dynamics_into(
            chain,
            &NoFriction,
            &mut dws,
            &s.q,
            &s.v,
            &s.tau,
            None,
            &mut out,
        )
        .unwrap();
        sums[3] += out.iter().sum::<f64>();
        inverse_dynamics_into(chain, &NoFriction, &mut dws, &s.q, &s.v, &s.a, &mut out).unwrap();
        sums[4] += out.iter().sum::<f64>();
    }
    for (op, sum) in ["crba", "coriolis", "gravity", "aba", "rnea"]
        .iter()
        .zip(sums)
    {
        eprintln!("check {name} {op} {sum:.17e}");
    }

    let mut group = c.benchmark_group(format!("urdf_{name}"));
    let mut k = 0;
    let mut next = || {
        k = (k + 1) % STATES;
        &states[k]
    };
    group.bench_function("M", |b| {
        b.iter(|| {
            let s = next();
            chain
                .inertia_into(&mut ws, black_box(&s.q), &mut m)
                .unwrap()
        })
    });
    group.bench_function("V", |b| {
        b.iter(|| {
            let s = next();
            chain
                .coriolis_into(&mut ws, black_box(&s.q), black_box(&s.v), &mut m)
                .unwrap()
        })
    });
    group.bench_function("G", |b| {
        b.iter(|| {
            let s = next();
            chain
                .gravity_into(&mut ws, black_box(&s.q), &mut out)
                .unwrap()
        })
    });
    group.bench_function("forward", |b| {
        b.iter(|| {
            let s = next();
            forward_dynamics_into(
                chain,
                &NoFriction,
                &mut dws,
                black_box(&s.q),
                black_box(&s.v),
                black_box(&s.tau),
                None,
                &mut out,
            )
            .unwrap()
        })
    });
    group.bench_function("inverse", |b| {
        b.iter(|| {
            let s = next();
            inverse_dynamics_into(
                chain,
                &NoFriction,
                &mut dws,
                black_box(&s.q),
                black_box(&s.v),
                black_box(&s.a),
                &mut out,
            )
            .unwrap()
        })
    });
    group.finish();
}

fn benches(c: &mut Criterion) {
    bench_arm(c, "ur5", "ur5.urdf");
    bench_arm(c, "panda", "panda.urdf");
}

criterion_group!(urdf_arms, benches);
criterion_main!(urdf_arms);
