//! Networks against independent, directly-written references of the paper's
//! equations; CMAC-style placement; and the reductions named after Eq. (17).

use crate::common::config;
use fcmac::{
    ApproxWorkspace, Approximator, Cmac, CmacParts, CmacSpec, ConsequentForm, Init, ParamKind, Rbf,
    RbfCentres, RbfSpec, RecurrentCmac, RecurrentCmacParts, Tfcmac, TfcmacParts, TfcmacSpec,
};
use proptest::prelude::*;

/// Eqs. (12)–(17) written with the paper's three indices, one output per
/// consequent matrix: `m[i][j][k]`, `v[i][j][k]`, `p[o][j][k][t]`.
struct PaperTfcmac {
    m: Vec<Vec<Vec<f64>>>,
    v: Vec<Vec<Vec<f64>>>,
    p: Vec<Vec<Vec<Vec<f64>>>>,
    affine: bool,
}

impl PaperTfcmac {
    fn eval(&self, x: &[f64]) -> Vec<f64> {
        let (n_i, n_j, n_k) = (self.m.len(), self.m[0].len(), self.m[0][0].len());
        self.p
            .iter()
            .map(|p_o| {
                let mut u = 0.0;
                for j in 0..n_j {
                    for k in 0..n_k {
                        let mut r_jk = 1.0;
                        for i in 0..n_i {
                            let f = (x[i] - self.m[i][j][k]) / self.v[i][j][k];
                            r_jk *= (-(f * f)).exp();
                        }
                        let w_jk: f64 = if self.affine {
                            p_o[j][k][0] + (0..n_i).map(|i| p_o[j][k][i + 1] * x[i]).sum::<f64>()
                        } else {
                            (0..n_i).map(|i| p_o[j][k][i] * x[i]).sum()
                        };
                        u += w_jk * r_jk;
                    }
                }
                u
            })
            .collect()
    }

    /// Converts the flat layouts of the crate into the paper's indices.
    fn from_flat(n_i: usize, n_j: usize, n_k: usize, parts: &TfcmacParts) -> Self {
        let n_t = if parts.consequent == ConsequentForm::Affine {
            n_i + 1
        } else {
            n_i
        };
        let n_l = n_j * n_k;
        let three = |flat: &[f64]| -> Vec<Vec<Vec<f64>>> {
            (0..n_i)
                .map(|i| {
                    (0..n_j)
                        .map(|j| (0..n_k).map(|k| flat[(j * n_k + k) * n_i + i]).collect())
                        .collect()
                })
                .collect()
        };
        PaperTfcmac {
            m: three(&parts.means),
            v: three(&parts.widths),
            p: (0..parts.n_outputs)
                .map(|o| {
                    (0..n_j)
                        .map(|j| {
                            (0..n_k)
                                .map(|k| {
                                    let base = (o * n_l + j * n_k + k) * n_t;
                                    parts.consequents[base..base + n_t].to_vec()
                                })
                                .collect()
                        })
                        .collect()
                })
                .collect(),
            affine: parts.consequent == ConsequentForm::Affine,
        }
    }
}

fn spec(
    n_i: usize,
    layers: usize,
    blocks: usize,
    n_o: usize,
    form: ConsequentForm,
    seed: u64,
) -> TfcmacSpec {
    TfcmacSpec {
        ranges: (0..n_i)
            .map(|i| [-1.0 - i as f64 * 0.5, 1.0 + i as f64])
            .collect(),
        layers,
        blocks,
        n_outputs: n_o,
        width_scale: 1.3,
        consequent: form,
        init: Init::Uniform {
            amplitude: 1.0,
            seed,
        },
    }
}

proptest! {
    #![proptest_config(config(128))]

    /// The flat implementation equals the three-index transcription of the paper.
    #[test]
    fn tfcmac_matches_paper_equations(
        n_i in 1usize..=4, layers in 1usize..=4, blocks in 1usize..=4, n_o in 1usize..=3,
        affine in any::<bool>(), seed in any::<u64>(),
        x in prop::collection::vec(-2.0f64..2.0, 4),
    ) {
        let form = if affine { ConsequentForm::Affine } else { ConsequentForm::PaperLinear };
        let net = Tfcmac::from_spec(&spec(n_i, layers, blocks, n_o, form, seed)).unwrap();
        let reference = PaperTfcmac::from_flat(n_i, layers, blocks, &net.parts());
        let x = &x[..n_i];
        let y = net.evaluate(x).unwrap();
        let want = reference.eval(x);
        for o in 0..n_o {
            prop_assert!((y[o] - want[o]).abs() <= 1e-12 * (1.0 + want[o].abs()), "{:?} vs {:?}", y, want);
        }
    }

    /// Reduction: an affine TFCMAC whose consequents keep only the constant
    /// term equals the singleton CMAC with those weights — outputs and the
    /// gradients of the shared groups.
    #[test]
    fn constant_only_tfcmac_is_singleton_cmac(
        n_i in 1usize..=4, layers in 1usize..=3, blocks in 1usize..=4, n_o in 1usize..=3,
        seed in any::<u64>(),
        x in prop::collection::vec(-2.0f64..2.0, 4),
        c in prop::collection::vec(-1.0f64..1.0, 3),
    ) {
        let mut t = Tfcmac::from_spec(&spec(n_i, layers, blocks, n_o, ConsequentForm::Affine, seed)).unwrap();
        let n_l = t.n_rules();
        let n_t = n_i + 1;
        let mut theta = t.params().to_vec();
        let mut weights = vec![0.0; n_o * n_l];
        for o in 0..n_o {
            for l in 0..n_l {
                weights[o * n_l + l] = theta[(o * n_l + l) * n_t];
                for tt in 1..n_t {
                    theta[(o * n_l + l) * n_t + tt] = 0.0;
                }
            }
        }
        t.set_params(&theta).unwrap();
        let cmac = Cmac::from_parts(CmacParts {
            n_inputs: n_i,
            n_outputs: n_o,
            means: t.means().to_vec(),
            widths: t.widths().to_vec(),
            weights,
        }).unwrap();
        let (x, c) = (&x[..n_i], &c[..n_o]);
        let (yt, yc) = (t.evaluate(x).unwrap(), cmac.evaluate(x).unwrap());
        for o in 0..n_o {
            prop_assert!((yt[o] - yc[o]).abs() <= 1e-13 * (1.0 + yc[o].abs()));
        }
        let (gt, gc) = (t.vjp(x, c).unwrap(), cmac.vjp(x, c).unwrap());
        for kind in [ParamKind::Means, ParamKind::Widths] {
            let (rt, rc) = (t.group(kind).unwrap(), cmac.group(kind).unwrap());
            for (a, b) in gt[rt].iter().zip(&gc[rc]) {
                prop_assert!((a - b).abs() <= 1e-13 * (1.0 + b.abs()));
            }
        }
        for ol in 0..n_o * n_l {
            prop_assert!((gt[ol * n_t] - gc[ol]).abs() <= 1e-15);
        }
    }

    /// Reduction: a one-layer TFCMAC (one element per block) is a TSK fuzzy
    /// neural network: n_k rules, Gaussians at the block centres with width
    /// width_scale × block, rule output Σ_i p_ki X_i.
    #[test]
    fn one_layer_tfcmac_is_tsk_fuzzy_neural_network(
        n_i in 1usize..=4, blocks in 1usize..=6, seed in any::<u64>(),
        x in prop::collection::vec(-2.0f64..2.0, 4),
    ) {
        let sp = spec(n_i, 1, blocks, 1, ConsequentForm::PaperLinear, seed);
        let net = Tfcmac::from_spec(&sp).unwrap();
        let p = net.consequents().to_vec();
        let x = &x[..n_i];
        // Independent TSK FNN: rule k, membership centred at the middle of block k.
        let mut want = 0.0;
        for k in 0..blocks {
            let mut fire = 1.0;
            let mut w = 0.0;
            for i in 0..n_i {
                let [a, b] = sp.ranges[i];
                let s = (b - a) / blocks as f64;
                let centre = a + (k as f64 + 0.5) * s;
                fire *= (-((x[i] - centre) / (sp.width_scale * s)).powi(2)).exp();
                w += p[k * n_i + i] * x[i];
            }
            want += fire * w;
        }
        let y = net.evaluate(x).unwrap();
        prop_assert!((y[0] - want).abs() <= 1e-12 * (1.0 + want.abs()));
    }
}

/// The reduction check can fail: one non-zero linear term breaks it.
#[test]
fn reduction_check_detects_a_linear_term() {
    let mut t = Tfcmac::from_spec(&spec(2, 2, 3, 1, ConsequentForm::Affine, 9)).unwrap();
    let n_l = t.n_rules();
    let mut theta = t.params().to_vec();
    let mut weights = vec![0.0; n_l];
    for l in 0..n_l {
        weights[l] = theta[l * 3];
        theta[l * 3 + 1] = 0.0;
        theta[l * 3 + 2] = 0.0;
    }
    theta[2 * 3 + 1] = 0.5; // rule 2, coefficient of X_1
    t.set_params(&theta).unwrap();
    let cmac = Cmac::from_parts(CmacParts {
        n_inputs: 2,
        n_outputs: 1,
        means: t.means().to_vec(),
        widths: t.widths().to_vec(),
        weights,
    })
    .unwrap();
    let x = [0.3, -0.2];
    let diff = t.evaluate(&x).unwrap()[0] - cmac.evaluate(&x).unwrap()[0];
    assert!(diff.abs() > 1e-3, "diff {diff}");
}

/// CMAC-style placement, closed form: range [0, 4], 2 blocks (s = 2), 2 layers:
/// m = a + (k + (j + ½)/n_j)·s → layer 0 at 0.5, 2.5; layer 1 at 1.5, 3.5.
#[test]
fn placement_closed_form() {
    let net = Cmac::from_spec(&CmacSpec {
        ranges: vec![[0.0, 4.0], [-1.0, 1.0]],
        layers: 2,
        blocks: 2,
        n_outputs: 1,
        width_scale: 0.5,
        init: Init::Zeros,
    })
    .unwrap();
    // Rule-major (l · n_i + i), l = j·n_k + k.
    let want_m = [0.5, -0.75, 2.5, 0.25, 1.5, -0.25, 3.5, 0.75];
    let want_v = [1.0, 0.5, 1.0, 0.5, 1.0, 0.5, 1.0, 0.5];
    for (a, b) in net.means().iter().zip(want_m) {
        assert!((a - b).abs() < 1e-15, "{:?}", net.means());
    }
    for (a, b) in net.widths().iter().zip(want_v) {
        assert!((a - b).abs() < 1e-15, "{:?}", net.widths());
    }
    assert_eq!(net.n_rules(), 4);
}

/// Placement is symmetric about the range centre and stays inside the range.
#[test]
fn placement_symmetric_and_inside() {
    for (layers, blocks) in [(1, 1), (3, 4), (5, 2), (4, 7)] {
        let net = Cmac::from_spec(&CmacSpec {
            ranges: vec![[-2.0, 6.0]],
            layers,
            blocks,
            n_outputs: 1,
            width_scale: 1.0,
            init: Init::Zeros,
        })
        .unwrap();
        let mut m = net.means().to_vec();
        m.sort_by(f64::total_cmp);
        let n = m.len();
        for q in 0..n {
            assert!(m[q] > -2.0 && m[q] < 6.0);
            assert!((m[q] + m[n - 1 - q] - 4.0).abs() < 1e-12, "{m:?}");
        }
        // Equally spaced at s / n_j: the layers interleave.
        let step = 8.0 / blocks as f64 / layers as f64;
        for q in 1..n {
            assert!((m[q] - m[q - 1] - step).abs() < 1e-12, "{m:?}");
        }
    }
}

fn rcmac_parts() -> RecurrentCmacParts {
    let cmac = Cmac::from_spec(&CmacSpec {
        ranges: vec![[-1.0, 1.0], [-1.0, 1.0]],
        layers: 2,
        blocks: 3,
        n_outputs: 2,
        width_scale: 1.0,
        init: Init::Uniform {
            amplitude: 1.0,
            seed: 11,
        },
    })
    .unwrap()
    .parts();
    let n = cmac.means.len();
    RecurrentCmacParts {
        n_inputs: 2,
        n_outputs: 2,
        means: cmac.means,
        widths: cmac.widths,
        weights: cmac.weights,
        recurrent_weights: (0..n).map(|k| 0.3 * (k as f64 - 5.0) / 5.0).collect(),
    }
}

/// Recurrent CMAC: with zero memory it is the CMAC; evaluation reads the
/// memory without changing it; `advance` stores exp(−F²) of the last
/// evaluation; the next output follows the recurrent formula; `reset_state`
/// restores the CMAC.
#[test]
fn recurrent_cmac_semantics() {
    let parts = rcmac_parts();
    let mut rc = RecurrentCmac::from_parts(parts.clone()).unwrap();
    let cmac = Cmac::from_parts(CmacParts {
        n_inputs: 2,
        n_outputs: 2,
        means: parts.means.clone(),
        widths: parts.widths.clone(),
        weights: parts.weights.clone(),
    })
    .unwrap();
    let x1 = [0.4, -0.3];
    let x2 = [-0.1, 0.6];
    let mut ws = rc.workspace();
    let eval = |rc: &RecurrentCmac, ws: &mut ApproxWorkspace, x: &[f64]| {
        let mut y = vec![0.0; 2];
        rc.evaluate_into(ws, x, &mut y).unwrap();
        y
    };
    assert_eq!(eval(&rc, &mut ws, &x1), cmac.evaluate(&x1).unwrap());
    // Evaluating again without advance gives the same (memory unchanged).
    assert_eq!(eval(&rc, &mut ws, &x1), cmac.evaluate(&x1).unwrap());
    assert!(rc.memory().iter().all(|&m| m == 0.0));
    rc.advance(&ws);
    let (n_i, n_l) = (2, rc.n_rules());
    for l in 0..n_l {
        for i in 0..n_i {
            let k = l * n_i + i;
            let want = (-((x1[i] - parts.means[k]) / parts.widths[k]).powi(2)).exp();
            assert!((rc.memory()[k] - want).abs() < 1e-15);
        }
    }
    // Reference for step 2: z_il = x_i + μ_il · wʳ_il.
    let mem = rc.memory().to_vec();
    let mut want = [0.0; 2];
    for l in 0..n_l {
        let mut s = 0.0;
        for i in 0..n_i {
            let k = l * n_i + i;
            let z = x2[i] + mem[k] * parts.recurrent_weights[k];
            s += ((z - parts.means[k]) / parts.widths[k]).powi(2);
        }
        for o in 0..2 {
            want[o] += parts.weights[o * n_l + l] * (-s).exp();
        }
    }
    let y2 = eval(&rc, &mut ws, &x2);
    for o in 0..2 {
        assert!((y2[o] - want[o]).abs() < 1e-14);
    }
    let plain = cmac.evaluate(&x2).unwrap();
    assert!((y2[0] - plain[0]).abs() > 1e-6, "memory must matter");
    rc.reset_state();
    assert_eq!(eval(&rc, &mut ws, &x2), plain);
    // advance() after a reset with no evaluation leaves zero memory ...
    rc.reset_state();
    rc.advance(&ws);
    assert!(rc.memory().iter().all(|&m| m == 0.0));
    // ... and a VJP counts as an evaluation: its memberships are stored.
    let mut g = vec![0.0; rc.n_params()];
    rc.vjp_into(&mut ws, &x1, &[1.0, -1.0], &mut g).unwrap();
    rc.advance(&ws);
    for k in 0..n_l * n_i {
        let want = (-((x1[k % n_i] - parts.means[k]) / parts.widths[k]).powi(2)).exp();
        assert!((rc.memory()[k] - want).abs() < 1e-15);
    }
}

/// RBF on a 3 × 3 grid over [0, 3]²: centres at the cell centres, output
/// Σ_l w_l exp(−‖x − c_l‖²/σ²) with σ = width_scale · 1.
#[test]
fn rbf_grid_matches_closed_form() {
    let net = Rbf::from_spec(&RbfSpec {
        ranges: vec![[0.0, 3.0], [0.0, 3.0]],
        centres: RbfCentres::Grid { points: 3 },
        n_outputs: 1,
        width_scale: 0.8,
        adaptive_centres: false,
        init: Init::Uniform {
            amplitude: 1.0,
            seed: 5,
        },
    })
    .unwrap();
    assert_eq!(net.n_rules(), 9);
    assert_eq!(net.param_groups().len(), 1, "fixed centres: weights only");
    let w = net.consequents().to_vec();
    let x = [1.2, 2.9];
    let mut want = 0.0;
    for l in 0..9 {
        let c = [0.5 + (l % 3) as f64, 0.5 + (l / 3) as f64];
        let d2 = (x[0] - c[0]).powi(2) + (x[1] - c[1]).powi(2);
        want += w[l] * (-d2 / 0.64).exp();
    }
    let y = net.evaluate(&x).unwrap();
    assert!((y[0] - want).abs() < 1e-14, "{} vs {want}", y[0]);
}

/// Adaptive-centre RBF exposes the centres as the Means group.
#[test]
fn rbf_adaptive_centres_groups() {
    let net = Rbf::from_spec(&RbfSpec {
        ranges: vec![[0.0, 1.0]; 3],
        centres: RbfCentres::Explicit {
            centres: vec![vec![0.1, 0.2, 0.3], vec![0.9, 0.8, 0.7]],
            width: 0.5,
        },
        n_outputs: 2,
        width_scale: 1.0,
        adaptive_centres: true,
        init: Init::Zeros,
    })
    .unwrap();
    assert_eq!(net.group(ParamKind::Means), Some(4..10));
    assert_eq!(net.group(ParamKind::Widths), None);
    assert_eq!(net.means(), &[0.1, 0.2, 0.3, 0.9, 0.8, 0.7]);
}

/// Deterministic uniform initialisation: same seed, same values, inside the interval.
#[test]
fn uniform_init_is_deterministic_and_bounded() {
    let a = Tfcmac::from_spec(&spec(3, 2, 3, 2, ConsequentForm::Affine, 42)).unwrap();
    let b = Tfcmac::from_spec(&spec(3, 2, 3, 2, ConsequentForm::Affine, 42)).unwrap();
    let c = Tfcmac::from_spec(&spec(3, 2, 3, 2, ConsequentForm::Affine, 43)).unwrap();
    assert_eq!(a.consequents(), b.consequents());
    assert_ne!(a.consequents(), c.consequents());
    assert!(a.consequents().iter().all(|p| p.abs() <= 1.0));
    let mean: f64 = a.consequents().iter().sum::<f64>() / a.consequents().len() as f64;
    assert!(mean.abs() < 0.35, "mean {mean}");
}
