//! A 10 s run at 1 kHz of every controller of `scenarios/panda.toml` on the
//! 7-joint Franka Panda (RK4 with one substep, the URDF chain as the plant),
//! through the public library API, as `benches/paper.rs` does for the paper
//! arm: construction of the controller, 10 001 samples, trace and metrics.

#![allow(missing_docs)] // reason: criterion_group! generates undocumented public items

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use sim::Scenario;

fn panda_run(c: &mut Criterion) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/panda.toml");
    let scenario = Scenario::load(std::path::Path::new(path)).unwrap();
    let mut group = c.benchmark_group("panda_run_10s_1kHz");
    group.sample_size(10);
    for name in scenario.controller_names() {
        group.bench_with_input(BenchmarkId::from_parameter(&name), &name, |b, name| {
            b.iter(|| {
                let run = sim::Experiment::new(&scenario).run(name, sim::RunOptions::new());
                black_box(run.unwrap().completed().unwrap())
            });
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    // No HTML/SVG report: plotters' text rendering needs a registered font.
    config = Criterion::default().without_plots();
    targets = panda_run
}
criterion_main!(benches);
