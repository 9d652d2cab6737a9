//! Exact derivatives against central finite differences, over proptest-generated
//! specs, inputs, cotangents and parameters, for all four approximators; and
//! the receptive-field Jacobians r_m, r_v of Eq. (21).

use crate::common::{check_gradient, config, shaped_theta};
use fcmac::{
    Approximator, Cmac, CmacSpec, ConsequentForm, Init, ParamKind, Rbf, RbfCentres, RbfSpec,
    RecurrentCmac, RecurrentCmacSpec, Tfcmac, TfcmacSpec,
};
use proptest::prelude::*;

/// Which network a case builds.
#[derive(Debug, Clone, Copy)]
enum Kind {
    TfcmacPaper,
    TfcmacAffine,
    Cmac,
    Rcmac,
    RbfFixed,
    RbfAdaptive,
}

fn build(
    kind: Kind,
    n_i: usize,
    layers: usize,
    blocks: usize,
    n_o: usize,
) -> Box<dyn Approximator> {
    let ranges = vec![[-1.0, 1.0]; n_i];
    match kind {
        Kind::TfcmacPaper | Kind::TfcmacAffine => Box::new(
            Tfcmac::from_spec(&TfcmacSpec {
                ranges,
                layers,
                blocks,
                n_outputs: n_o,
                width_scale: 1.0,
                consequent: if matches!(kind, Kind::TfcmacPaper) {
                    ConsequentForm::PaperLinear
                } else {
                    ConsequentForm::Affine
                },
                init: Init::Zeros,
            })
            .unwrap(),
        ),
        Kind::Cmac => Box::new(
            Cmac::from_spec(&CmacSpec {
                ranges,
                layers,
                blocks,
                n_outputs: n_o,
                width_scale: 1.0,
                init: Init::Zeros,
            })
            .unwrap(),
        ),
        Kind::Rcmac => Box::new(
            RecurrentCmac::from_spec(&RecurrentCmacSpec {
                ranges,
                layers,
                blocks,
                n_outputs: n_o,
                width_scale: 1.0,
                init: Init::Zeros,
                recurrent_init: Init::Zeros,
            })
            .unwrap(),
        ),
        Kind::RbfFixed | Kind::RbfAdaptive => Box::new(
            Rbf::from_spec(&RbfSpec {
                ranges,
                centres: RbfCentres::Diagonal {
                    count: layers * blocks,
                },
                n_outputs: n_o,
                width_scale: 1.5,
                adaptive_centres: matches!(kind, Kind::RbfAdaptive),
                init: Init::Zeros,
            })
            .unwrap(),
        ),
    }
}

fn kind_strategy() -> impl Strategy<Value = Kind> {
    prop_oneof![
        Just(Kind::TfcmacPaper),
        Just(Kind::TfcmacAffine),
        Just(Kind::Cmac),
        Just(Kind::Rcmac),
        Just(Kind::RbfFixed),
        Just(Kind::RbfAdaptive),
    ]
}

proptest! {
    #![proptest_config(config(96))]

    /// (∂y/∂θ)ᵀc from `vjp_into` equals central differences of cᵀ`evaluate_into`.
    #[test]
    fn vjp_matches_finite_differences(
        kind in kind_strategy(),
        n_i in 1usize..=4,
        layers in 1usize..=3,
        blocks in 1usize..=4,
        n_o in 1usize..=3,
        raw in prop::collection::vec(-1.0f64..1.0, 400),
        x in prop::collection::vec(-1.3f64..1.3, 4),
        c in prop::collection::vec(-1.0f64..1.0, 3),
        memory in prop::collection::vec(0.0f64..1.0, 48),
    ) {
        let mut net = build(kind, n_i, layers, blocks, n_o);
        let theta = shaped_theta(net.as_ref(), &raw);
        net.set_params(&theta).unwrap();
        let mut ws = net.workspace();
        if let Kind::Rcmac = kind {
            // Give the memory non-trivial values through the public path: an
            // evaluation at a random point followed by advance().
            let x0: Vec<f64> = memory[..n_i].iter().map(|m| 2.0 * m - 1.0).collect();
            let mut y = vec![0.0; n_o];
            net.evaluate_into(&mut ws, &x0, &mut y).unwrap();
            net.advance(&ws);
        }
        let (x, c) = (&x[..n_i], &c[..n_o]);
        let mut g = vec![0.0; net.n_params()];
        net.vjp_into(&mut ws, x, c, &mut g).unwrap();
        prop_assert!(check_gradient(net.as_mut(), x, c, &g).is_ok(),
            "{:?}: {}", kind, check_gradient(net.as_mut(), x, c, &g).unwrap_err());
    }

    /// r_m, r_v (Eq. (21)) equal central differences of r, and r_l depends on
    /// its own means and widths only.
    #[test]
    fn receptive_field_jacobians_match_finite_differences(
        n_i in 1usize..=4,
        layers in 1usize..=3,
        blocks in 1usize..=4,
        raw in prop::collection::vec(-1.0f64..1.0, 400),
        x in prop::collection::vec(-1.3f64..1.3, 4),
    ) {
        let mut t = Tfcmac::from_spec(&TfcmacSpec {
            ranges: vec![[-1.0, 1.0]; n_i],
            layers,
            blocks,
            n_outputs: 1,
            width_scale: 1.0,
            consequent: ConsequentForm::Affine,
            init: Init::Zeros,
        })
        .unwrap();
        let theta = shaped_theta(&t, &raw);
        t.set_params(&theta).unwrap();
        let x = &x[..n_i];
        let n_l = t.n_rules();
        let mut ws = t.workspace();
        let (mut r, mut r_m, mut r_v) = (vec![0.0; n_l], vec![0.0; n_l * n_i], vec![0.0; n_l * n_i]);
        t.receptive_field_jacobians_into(&mut ws, x, &mut r, &mut r_m, &mut r_v).unwrap();
        let base = t.params().to_vec();
        for (kind, jac) in [(ParamKind::Means, &r_m), (ParamKind::Widths, &r_v)] {
            let range = t.group(kind).unwrap();
            for idx in 0..n_l * n_i {
                let h = 1e-6;
                let mut th = base.clone();
                th[range.start + idx] += h;
                t.set_params(&th).unwrap();
                let mut rp = vec![0.0; n_l];
                t.receptive_fields_into(&mut ws, x, &mut rp).unwrap();
                th[range.start + idx] -= 2.0 * h;
                t.set_params(&th).unwrap();
                let mut rm = vec![0.0; n_l];
                t.receptive_fields_into(&mut ws, x, &mut rm).unwrap();
                for l in 0..n_l {
                    let fd = (rp[l] - rm[l]) / (2.0 * h);
                    let expect = if l == idx / n_i { jac[idx] } else { 0.0 };
                    prop_assert!((fd - expect).abs() <= 1e-7 + 1e-6 * fd.abs().max(expect.abs()),
                        "{:?} entry {} rule {}: fd {} vs {}", kind, idx, l, fd, expect);
                }
            }
        }
        t.set_params(&base).unwrap();
        // r itself is the product of the Gaussians, Eq. (13).
        let (m, v) = (t.means(), t.widths());
        for l in 0..n_l {
            let direct: f64 = (0..n_i).map(|i| (-((x[i] - m[l * n_i + i]) / v[l * n_i + i]).powi(2)).exp()).product();
            prop_assert!((direct - r[l]).abs() <= 1e-14);
        }
    }
}

/// A fixed affine TFCMAC with random consequents, an input, a cotangent and
/// the analytic gradient there.
fn sample_tfcmac() -> (Tfcmac, Vec<f64>, Vec<f64>, Vec<f64>) {
    let net = Tfcmac::from_spec(&TfcmacSpec {
        ranges: vec![[-1.0, 1.0], [0.0, 2.0], [-0.5, 0.5]],
        layers: 3,
        blocks: 2,
        n_outputs: 2,
        width_scale: 1.0,
        consequent: ConsequentForm::Affine,
        init: Init::Uniform {
            amplitude: 1.0,
            seed: 3,
        },
    })
    .unwrap();
    let x = vec![0.2, 1.1, -0.1];
    let c = vec![0.7, -0.4];
    let g = net.vjp(&x, &c).unwrap();
    (net, x, c, g)
}

/// The checker accepts the exact gradient.
#[test]
fn checker_accepts_exact_gradient() {
    let (mut net, x, c, g) = sample_tfcmac();
    check_gradient(&mut net, &x, &c, &g).unwrap();
}

/// The checker rejects a gradient with one entry off by 0.1 %.
#[test]
fn checker_rejects_perturbed_entry() {
    let (mut net, x, c, mut g) = sample_tfcmac();
    let k = net.group(ParamKind::Widths).unwrap().start + 4;
    assert!(g[k].abs() > 1e-4, "pick an entry with a sizeable gradient");
    g[k] *= 1.001;
    assert!(check_gradient(&mut net, &x, &c, &g).is_err());
}

/// The checker rejects a plausible formula error: the mean gradient without
/// the factor 2 of d/dF exp(−F²).
#[test]
fn checker_rejects_missing_factor_two() {
    let (mut net, x, c, mut g) = sample_tfcmac();
    for k in net.group(ParamKind::Means).unwrap() {
        g[k] *= 0.5;
    }
    assert!(check_gradient(&mut net, &x, &c, &g).is_err());
}

/// vjp is linear in the cotangent: one output at a time sums to the whole.
#[test]
fn vjp_is_linear_in_cotangent() {
    let (net, x, c, g) = sample_tfcmac();
    let g0 = net.vjp(&x, &[c[0], 0.0]).unwrap();
    let g1 = net.vjp(&x, &[0.0, c[1]]).unwrap();
    for k in 0..g.len() {
        assert!((g0[k] + g1[k] - g[k]).abs() <= 1e-14 * (1.0 + g[k].abs()));
    }
}

proptest! {
    #![proptest_config(config(64))]

    /// The VJP blocks are the right-hand sides of the paper's update laws for
    /// a paper-literal TFCMAC: (22) `r Xᵀ α` for the consequents of each
    /// output, (23) `r_m P̂ X α`, (24) `r_v P̂ X α`, with `c = α`.
    #[test]
    fn vjp_blocks_are_update_law_terms(
        n_i in 1usize..=4, layers in 1usize..=3, blocks in 1usize..=4, n_o in 1usize..=3,
        seed in any::<u64>(),
        x in prop::collection::vec(-1.3f64..1.3, 4),
        alpha in prop::collection::vec(-1.0f64..1.0, 3),
    ) {
        let net = Tfcmac::from_spec(&TfcmacSpec {
            ranges: vec![[-1.0, 1.0]; n_i],
            layers,
            blocks,
            n_outputs: n_o,
            width_scale: 1.0,
            consequent: ConsequentForm::PaperLinear,
            init: Init::Uniform { amplitude: 1.0, seed },
        }).unwrap();
        let (x, alpha) = (&x[..n_i], &alpha[..n_o]);
        let n_l = net.n_rules();
        let g = net.vjp(x, alpha).unwrap();
        let mut ws = net.workspace();
        let (mut r, mut r_m, mut r_v) = (vec![0.0; n_l], vec![0.0; n_l * n_i], vec![0.0; n_l * n_i]);
        net.receptive_field_jacobians_into(&mut ws, x, &mut r, &mut r_m, &mut r_v).unwrap();
        let p = net.consequents().to_vec();
        // (P̂ X α)_l = Σ_o α_o Σ_i p_oli X_i
        let pxa: Vec<f64> = (0..n_l)
            .map(|l| (0..n_o).map(|o| alpha[o] * (0..n_i).map(|i| p[(o * n_l + l) * n_i + i] * x[i]).sum::<f64>()).sum())
            .collect();
        let cons = net.group(ParamKind::Consequents).unwrap();
        for o in 0..n_o {
            for l in 0..n_l {
                for i in 0..n_i {
                    let want = r[l] * x[i] * alpha[o];
                    prop_assert!((g[cons.start + (o * n_l + l) * n_i + i] - want).abs() <= 1e-14);
                }
            }
        }
        for (kind, jac) in [(ParamKind::Means, &r_m), (ParamKind::Widths, &r_v)] {
            let range = net.group(kind).unwrap();
            for k in 0..n_l * n_i {
                let want = jac[k] * pxa[k / n_i];
                prop_assert!((g[range.start + k] - want).abs() <= 1e-13 * (1.0 + want.abs()));
            }
        }
    }
}
