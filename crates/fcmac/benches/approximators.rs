//! Evaluate and vector–Jacobian product of the four approximators at a
//! paper-sized network (10 inputs, 2 outputs, 4 layers × 5 blocks = 20
//! receptive fields) and a larger one (20 inputs, 7 outputs, 10 × 10 = 100).
//!
//! As in the control loop, `X` changes at every call: `evaluate` and `vjp`
//! cycle through 64 inputs, so the workspace's forward-pass cache never
//! hits; `evaluate_then_vjp` is the loop's pair (a VJP at the input just
//! evaluated, where the cache does hit). `evaluate_cached` repeats one
//! input and times the cache hit alone.

#![allow(missing_docs)] // reason: criterion_group! generates undocumented public items

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use fcmac::{
    Approximator, Cmac, CmacSpec, ConsequentForm, Init, Rbf, RbfCentres, RbfSpec, RecurrentCmac,
    RecurrentCmacSpec, Tfcmac, TfcmacSpec,
};

struct Size {
    name: &'static str,
    n_i: usize,
    n_o: usize,
    layers: usize,
    blocks: usize,
}

const SIZES: [Size; 2] = [
    Size {
        name: "paper_10in_2out_20rf",
        n_i: 10,
        n_o: 2,
        layers: 4,
        blocks: 5,
    },
    Size {
        name: "large_20in_7out_100rf",
        n_i: 20,
        n_o: 7,
        layers: 10,
        blocks: 10,
    },
];

fn nets(s: &Size) -> Vec<(&'static str, Box<dyn Approximator>)> {
    let ranges = vec![[-1.0, 1.0]; s.n_i];
    let init = Init::Uniform {
        amplitude: 0.1,
        seed: 1,
    };
    let tfcmac = |form| {
        Tfcmac::from_spec(&TfcmacSpec {
            ranges: ranges.clone(),
            layers: s.layers,
            blocks: s.blocks,
            n_outputs: s.n_o,
            width_scale: 1.0,
            consequent: form,
            init,
        })
        .unwrap()
    };
    vec![
        (
            "tfcmac_paper",
            Box::new(tfcmac(ConsequentForm::PaperLinear)) as Box<dyn Approximator>,
        ),
        ("tfcmac_affine", Box::new(tfcmac(ConsequentForm::Affine))),
        (
            "cmac",
            Box::new(
                Cmac::from_spec(&CmacSpec {
                    ranges: ranges.clone(),
                    layers: s.layers,
                    blocks: s.blocks,
                    n_outputs: s.n_o,
                    width_scale: 1.0,
                    init,
                })
                .unwrap(),
            ),
        ),
        (
            "rcmac",
            Box::new(
                RecurrentCmac::from_spec(&RecurrentCmacSpec {
                    ranges: ranges.clone(),
                    layers: s.layers,
                    blocks: s.blocks,
                    n_outputs: s.n_o,
                    width_scale: 1.0,
                    init,
                    recurrent_init: init,
                })
                .unwrap(),
            ),
        ),
        (
            "rbf_adaptive",
            Box::new(
                Rbf::from_spec(&RbfSpec {
                    ranges,
                    centres: RbfCentres::Diagonal {
                        count: s.layers * s.blocks,
                    },
                    n_outputs: s.n_o,
                    width_scale: 2.0,
                    adaptive_centres: true,
                    init,
                })
                .unwrap(),
            ),
        ),
    ]
}

fn bench(c: &mut Criterion) {
    for s in &SIZES {
        let mut group = c.benchmark_group(s.name);
        let xs: Vec<Vec<f64>> = (0..64)
            .map(|k| {
                (0..s.n_i)
                    .map(|i| 0.8 * ((i as f64) * 0.7 + 0.1 * k as f64).sin())
                    .collect()
            })
            .collect();
        let cot: Vec<f64> = (0..s.n_o).map(|o| 1.0 - 0.2 * o as f64).collect();
        for (name, net) in nets(s) {
            let mut y = vec![0.0; s.n_o];
            let mut g = vec![0.0; net.n_params()];
            let mut ws = net.workspace();
            let mut k = 0usize;
            let mut next = || {
                k = (k + 1) % xs.len();
                k
            };
            group.bench_function(BenchmarkId::new("evaluate", name), |b| {
                b.iter(|| {
                    let x = &xs[next()];
                    net.evaluate_into(&mut ws, black_box(x), &mut y).unwrap()
                })
            });
            group.bench_function(BenchmarkId::new("vjp", name), |b| {
                b.iter(|| {
                    let x = &xs[next()];
                    net.vjp_into(&mut ws, black_box(x), black_box(&cot), &mut g)
                        .unwrap()
                })
            });
            group.bench_function(BenchmarkId::new("evaluate_then_vjp", name), |b| {
                b.iter(|| {
                    let x = black_box(&xs[next()]);
                    net.evaluate_into(&mut ws, x, &mut y).unwrap();
                    net.vjp_into(&mut ws, x, black_box(&cot), &mut g).unwrap()
                })
            });
            group.bench_function(BenchmarkId::new("evaluate_cached", name), |b| {
                b.iter(|| {
                    net.evaluate_into(&mut ws, black_box(&xs[0]), &mut y)
                        .unwrap()
                })
            });
        }
        group.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
