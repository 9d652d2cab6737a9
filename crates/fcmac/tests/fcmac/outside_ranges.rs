//! Inputs outside the receptive-field ranges: every membership is a
//! Gaussian, so far outside every firing strength decays like
//! `exp(−d²/v²)` and the output and its gradients go to zero (a TSK
//! consequent grows only linearly in `X`). The approximator then adds
//! nothing and stops adapting, and the controller is left with `K_v α − u_R`:
//! it degrades to the PD loop with the robust term instead of extrapolating.

use crate::common::config;
use fcmac::{Approximator, Cmac, CmacSpec, ConsequentForm, Init, Tfcmac, TfcmacSpec};
use proptest::prelude::*;

fn ranges(n: usize) -> Vec<[f64; 2]> {
    (0..n)
        .map(|i| [-0.1 - 0.1 * i as f64, 0.1 + 0.05 * i as f64])
        .collect()
}

fn tfcmac(n: usize, form: ConsequentForm, seed: u64) -> Tfcmac {
    Tfcmac::from_spec(&TfcmacSpec {
        ranges: ranges(n),
        layers: 4,
        blocks: 6,
        n_outputs: 2,
        width_scale: 4.0,
        consequent: form,
        init: Init::Uniform {
            amplitude: 50.0,
            seed,
        },
    })
    .unwrap()
}

fn cmac(n: usize, seed: u64) -> Cmac {
    Cmac::from_spec(&CmacSpec {
        ranges: ranges(n),
        layers: 4,
        blocks: 6,
        n_outputs: 2,
        width_scale: 4.0,
        init: Init::Uniform {
            amplitude: 50.0,
            seed,
        },
    })
    .unwrap()
}

/// `max |y|` and `max |∂y/∂θ|` (through a VJP with unit cotangent) at `x`.
fn size(net: &impl Approximator, x: &[f64]) -> (f64, f64) {
    let y = net.evaluate(x).unwrap();
    let g = net.vjp(x, &[1.0, 1.0]).unwrap();
    let m = |v: &[f64]| v.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    assert!(y.iter().chain(&g).all(|v| v.is_finite()), "{x:?}");
    (m(&y), m(&g))
}

/// Along the ray `X = s·d` from inside the box: finite everywhere, and at 20
/// box half-widths and beyond output and gradient are below 1e-9 of their
/// largest value inside the box (and keep falling).
fn decays(net: &impl Approximator, d: &[f64]) -> Result<(), TestCaseError> {
    let inside = (0..=20)
        .map(|k| {
            let s = k as f64 / 20.0;
            size(net, &d.iter().map(|v| s * v).collect::<Vec<_>>())
        })
        .fold((0.0f64, 0.0f64), |a, b| (a.0.max(b.0), a.1.max(b.1)));
    prop_assert!(inside.0 > 0.0 && inside.1 > 0.0);
    let mut last = (f64::INFINITY, f64::INFINITY);
    for s in [20.0, 100.0, 1e3, 1e6] {
        let (y, g) = size(net, &d.iter().map(|v| s * v).collect::<Vec<_>>());
        prop_assert!(
            y <= 1e-9 * inside.0 && g <= 1e-9 * inside.1,
            "s = {s}: {y} {g}"
        );
        prop_assert!(y <= last.0 && g <= last.1);
        last = (y, g);
    }
    Ok(())
}

/// A direction whose largest component reaches the box's edge.
fn direction(raw: &[f64], n: usize) -> Vec<f64> {
    let r = ranges(n);
    let big = raw[..n]
        .iter()
        .fold(0.0f64, |a, b| a.max(b.abs()))
        .max(1e-3);
    raw[..n]
        .iter()
        .zip(&r)
        .map(|(v, [lo, hi])| v / big * if *v < 0.0 { -lo } else { *hi })
        .collect()
}

proptest! {
    #![proptest_config(config(48))]

    #[test]
    fn far_outside_the_ranges_output_and_gradient_vanish(
        n in 1usize..=6, seed in any::<u64>(), affine in any::<bool>(),
        raw in prop::collection::vec(-1.0f64..1.0, 6),
    ) {
        let d = direction(&raw, n);
        let form = if affine { ConsequentForm::Affine } else { ConsequentForm::PaperLinear };
        decays(&tfcmac(n, form, seed), &d)?;
        decays(&cmac(n, seed), &d)?;
    }
}

/// The checker fails on a network that does extrapolate: a TFCMAC whose
/// widths are so wide that its memberships are nearly flat over the ray.
#[test]
fn the_decay_check_fails_on_a_network_that_extrapolates() {
    let mut spec = TfcmacSpec {
        ranges: ranges(2),
        layers: 2,
        blocks: 2,
        n_outputs: 2,
        width_scale: 1e7,
        consequent: ConsequentForm::Affine,
        init: Init::Uniform {
            amplitude: 1.0,
            seed: 3,
        },
    };
    let wide = Tfcmac::from_spec(&spec).unwrap();
    assert!(decays(&wide, &[0.1, 0.1]).is_err());
    spec.width_scale = 4.0;
    assert!(decays(&Tfcmac::from_spec(&spec).unwrap(), &[0.1, 0.1]).is_ok());
}
