//! The whole paper run (Section V: 10 s simulated, 1 kHz control, RK4 with one
//! substep) for each controller of `scenarios/paper.toml`, through the public
//! library API `sim::run` (scenario validation, controller construction,
//! simulation, metrics).

#![allow(missing_docs)] // reason: criterion_group! generates undocumented public items

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use sim::Scenario;

fn paper_run(c: &mut Criterion) {
    let scenario = Scenario::from_toml_str(include_str!("../scenarios/paper.toml")).unwrap();
    let mut group = c.benchmark_group("paper_run_10s_1kHz");
    group.sample_size(20);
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
    targets = paper_run
}
criterion_main!(benches);
