//! Bad input returns typed errors naming the offending field; θ is unchanged
//! after a rejected step.

use fcmac::{
    Approximator, Cmac, CmacSpec, ConsequentForm, FcmacError, Init, ParamKind, Rbf, RbfCentres,
    RbfSpec, RecurrentCmac, RecurrentCmacSpec, Tfcmac, TfcmacParts, TfcmacSpec,
};

fn good() -> TfcmacSpec {
    TfcmacSpec {
        ranges: vec![[-1.0, 1.0], [0.0, 2.0]],
        layers: 2,
        blocks: 3,
        n_outputs: 2,
        width_scale: 1.0,
        consequent: ConsequentForm::Affine,
        init: Init::Zeros,
    }
}

fn spec_field(e: FcmacError) -> String {
    match e {
        FcmacError::InvalidSpec { field, .. } => field,
        other => panic!("expected InvalidSpec, got {other:?}"),
    }
}

#[test]
fn good_spec_builds() {
    let net = Tfcmac::from_spec(&good()).unwrap();
    assert_eq!(
        (
            net.n_inputs(),
            net.n_outputs(),
            net.n_rules(),
            net.n_terms()
        ),
        (2, 2, 6, 3)
    );
}

#[test]
fn zero_layers_or_blocks() {
    let e = Tfcmac::from_spec(&TfcmacSpec {
        layers: 0,
        ..good()
    })
    .unwrap_err();
    assert_eq!(spec_field(e), "layers");
    let e = Tfcmac::from_spec(&TfcmacSpec {
        blocks: 0,
        ..good()
    })
    .unwrap_err();
    assert_eq!(spec_field(e), "blocks");
    let e = Cmac::from_spec(&CmacSpec {
        ranges: vec![[0.0, 1.0]],
        layers: 0,
        blocks: 2,
        n_outputs: 1,
        width_scale: 1.0,
        init: Init::Zeros,
    })
    .unwrap_err();
    assert_eq!(spec_field(e), "layers");
    let e = RecurrentCmac::from_spec(&RecurrentCmacSpec {
        ranges: vec![[0.0, 1.0]],
        layers: 1,
        blocks: 0,
        n_outputs: 1,
        width_scale: 1.0,
        init: Init::Zeros,
        recurrent_init: Init::Zeros,
    })
    .unwrap_err();
    assert_eq!(spec_field(e), "blocks");
}

#[test]
fn bad_ranges() {
    let e = Tfcmac::from_spec(&TfcmacSpec {
        ranges: vec![[-1.0, 1.0], [2.0, 2.0]],
        ..good()
    })
    .unwrap_err();
    assert_eq!(spec_field(e), "ranges[1]");
    let e = Tfcmac::from_spec(&TfcmacSpec {
        ranges: vec![[3.0, 1.0]],
        ..good()
    })
    .unwrap_err();
    assert_eq!(spec_field(e), "ranges[0]");
    let e = Tfcmac::from_spec(&TfcmacSpec {
        ranges: vec![[0.0, f64::NAN]],
        ..good()
    })
    .unwrap_err();
    assert_eq!(spec_field(e), "ranges[0][1]");
    let e = Tfcmac::from_spec(&TfcmacSpec {
        ranges: vec![[f64::NEG_INFINITY, 0.0]],
        ..good()
    })
    .unwrap_err();
    assert_eq!(spec_field(e), "ranges[0][0]");
    let e = Tfcmac::from_spec(&TfcmacSpec {
        ranges: vec![],
        ..good()
    })
    .unwrap_err();
    assert_eq!(spec_field(e), "ranges");
}

#[test]
fn bad_widths_and_scales() {
    for s in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = Tfcmac::from_spec(&TfcmacSpec {
            width_scale: s,
            ..good()
        })
        .unwrap_err();
        assert_eq!(spec_field(e), "width_scale");
    }
    let mut parts = Tfcmac::from_spec(&good()).unwrap().parts();
    for bad in [0.0, -0.5, f64::NAN, f64::INFINITY] {
        parts.widths[5] = bad;
        let e = Tfcmac::from_parts(parts.clone()).unwrap_err();
        assert_eq!(spec_field(e), "widths[5]");
    }
    let e = Rbf::from_spec(&RbfSpec {
        ranges: vec![[0.0, 1.0]],
        centres: RbfCentres::Explicit {
            centres: vec![vec![0.5]],
            width: -1.0,
        },
        n_outputs: 1,
        width_scale: 1.0,
        adaptive_centres: false,
        init: Init::Zeros,
    })
    .unwrap_err();
    assert_eq!(spec_field(e), "centres.width");
}

#[test]
fn bad_counts_and_init() {
    let e = Tfcmac::from_spec(&TfcmacSpec {
        n_outputs: 0,
        ..good()
    })
    .unwrap_err();
    assert_eq!(spec_field(e), "n_outputs");
    let e = Tfcmac::from_spec(&TfcmacSpec {
        init: Init::Uniform {
            amplitude: f64::NAN,
            seed: 1,
        },
        ..good()
    })
    .unwrap_err();
    assert_eq!(spec_field(e), "init.amplitude");
    let e = Tfcmac::from_spec(&TfcmacSpec {
        init: Init::Constant {
            value: f64::INFINITY,
        },
        ..good()
    })
    .unwrap_err();
    assert_eq!(spec_field(e), "init.value");
    let grid = |points| RbfSpec {
        ranges: vec![[0.0, 1.0]; 10],
        centres: RbfCentres::Grid { points },
        n_outputs: 1,
        width_scale: 1.0,
        adaptive_centres: false,
        init: Init::Zeros,
    };
    assert_eq!(
        spec_field(Rbf::from_spec(&grid(0)).unwrap_err()),
        "centres.points"
    );
    assert_eq!(
        spec_field(Rbf::from_spec(&grid(5)).unwrap_err()),
        "centres.points"
    );
    assert_eq!(Rbf::from_spec(&grid(2)).unwrap().n_rules(), 1024);
    // A diagonal layout is bounded the same way: a huge count is a typed
    // error, not an overflow of `count · n_inputs`.
    let diagonal = |count| RbfSpec {
        centres: RbfCentres::Diagonal { count },
        ..grid(1)
    };
    for count in [0, fcmac::MAX_GRID_CENTRES + 1, usize::MAX] {
        assert_eq!(
            spec_field(Rbf::from_spec(&diagonal(count)).unwrap_err()),
            "centres.count",
            "{count}"
        );
    }
    assert_eq!(
        Rbf::from_spec(&diagonal(fcmac::MAX_GRID_CENTRES))
            .unwrap()
            .n_rules(),
        fcmac::MAX_GRID_CENTRES
    );
    let e = Rbf::from_spec(&RbfSpec {
        ranges: vec![[0.0, 1.0]; 2],
        centres: RbfCentres::Explicit {
            centres: vec![vec![0.5, 0.5], vec![0.5]],
            width: 1.0,
        },
        n_outputs: 1,
        width_scale: 1.0,
        adaptive_centres: false,
        init: Init::Zeros,
    })
    .unwrap_err();
    assert_eq!(spec_field(e), "centres.centres[1]");
}

#[test]
fn bad_parts_lengths() {
    let good_parts = Tfcmac::from_spec(&good()).unwrap().parts();
    let mut p = good_parts.clone();
    p.consequents.pop();
    assert_eq!(
        Tfcmac::from_parts(p).unwrap_err(),
        FcmacError::DimensionMismatch {
            what: "consequents",
            expected: 36,
            got: 35
        }
    );
    let mut p = good_parts.clone();
    p.widths.push(1.0);
    assert!(matches!(
        Tfcmac::from_parts(p),
        Err(FcmacError::DimensionMismatch { what: "widths", .. })
    ));
    let mut p = good_parts.clone();
    p.means.pop();
    assert_eq!(spec_field(Tfcmac::from_parts(p).unwrap_err()), "means");
    let p = TfcmacParts {
        means: good_parts.means.iter().map(|_| f64::NAN).collect(),
        ..good_parts
    };
    assert!(matches!(
        Tfcmac::from_parts(p),
        Err(FcmacError::NonFinite {
            what: "means",
            index: 0,
            ..
        })
    ));
}

#[test]
fn wrong_dimensions_at_evaluation() {
    let mut net = Tfcmac::from_spec(&good()).unwrap();
    let mut ws = net.workspace();
    let mut y = [0.0; 2];
    assert_eq!(
        net.evaluate_into(&mut ws, &[0.0; 3], &mut y),
        Err(FcmacError::DimensionMismatch {
            what: "x",
            expected: 2,
            got: 3
        })
    );
    assert_eq!(
        net.evaluate_into(&mut ws, &[0.0; 2], &mut [0.0; 1]),
        Err(FcmacError::DimensionMismatch {
            what: "y",
            expected: 2,
            got: 1
        })
    );
    let n = net.n_params();
    let mut g = vec![0.0; n];
    assert_eq!(
        net.vjp_into(&mut ws, &[0.0; 2], &[1.0], &mut g),
        Err(FcmacError::DimensionMismatch {
            what: "c",
            expected: 2,
            got: 1
        })
    );
    assert_eq!(
        net.vjp_into(&mut ws, &[0.0; 2], &[1.0, 0.0], &mut g[..n - 1]),
        Err(FcmacError::DimensionMismatch {
            what: "grad",
            expected: n,
            got: n - 1
        })
    );
    assert_eq!(
        net.apply_step(&mut ws, &vec![0.0; n + 1]),
        Err(FcmacError::DimensionMismatch {
            what: "step",
            expected: n,
            got: n + 1
        })
    );
    assert!(matches!(
        net.set_params(&[0.0]),
        Err(FcmacError::DimensionMismatch { what: "theta", .. })
    ));
}

#[test]
fn nan_input_and_cotangent() {
    let net = Tfcmac::from_spec(&good()).unwrap();
    let e = net.evaluate(&[0.0, f64::NAN]).unwrap_err();
    assert!(
        matches!(
            e,
            FcmacError::NonFinite {
                what: "x",
                index: 1,
                ..
            }
        ),
        "{e:?}"
    );
    let e = net.vjp(&[f64::INFINITY, 0.0], &[1.0, 1.0]).unwrap_err();
    assert!(
        matches!(
            e,
            FcmacError::NonFinite {
                what: "x",
                index: 0,
                ..
            }
        ),
        "{e:?}"
    );
    let e = net.vjp(&[0.0, 0.0], &[1.0, f64::NAN]).unwrap_err();
    assert!(
        matches!(
            e,
            FcmacError::NonFinite {
                what: "c",
                index: 1,
                ..
            }
        ),
        "{e:?}"
    );
    // Messages name the field.
    assert!(e.to_string().contains("`c`"), "{e}");
}

#[test]
fn rejected_step_leaves_theta_unchanged() {
    let mut net = Tfcmac::from_spec(&good()).unwrap();
    let mut ws = net.workspace();
    let before = net.params().to_vec();
    let widths = net.group(ParamKind::Widths).unwrap();
    // A step that drives width 3 to −0.1.
    let mut step = vec![0.01; net.n_params()];
    step[widths.start + 3] = -(before[widths.start + 3] + 0.1);
    let e = net.apply_step(&mut ws, &step).unwrap_err();
    assert_eq!(spec_field(e), "widths[3]");
    assert_eq!(net.params(), &before[..]);
    // Non-finite step entries are named.
    let mut step = vec![0.0; net.n_params()];
    step[7] = f64::NAN;
    assert!(matches!(
        net.apply_step(&mut ws, &step),
        Err(FcmacError::NonFinite {
            what: "step",
            index: 7,
            ..
        })
    ));
    assert_eq!(net.params(), &before[..]);
    // A finite step whose sum with θ overflows to ∞ is rejected as well
    // (the fast path reads non-finiteness off Σθ²).
    let cons = net.group(ParamKind::Consequents).unwrap();
    let mut big = before.clone();
    big[cons.start] = 1e308;
    net.set_params(&big).unwrap();
    let mut step = vec![0.0; net.n_params()];
    step[cons.start] = 1e308;
    assert!(net.apply_step(&mut ws, &step).is_err());
    assert_eq!(net.params(), &big[..]);
    net.set_params(&before).unwrap();
    // Every entry finite but Σθ² beyond f64: accepted, and the norm says ∞.
    let mut step = vec![0.0; net.n_params()];
    step[cons.start] = 1e200;
    net.apply_step(&mut ws, &step).unwrap();
    assert_eq!(
        net.params()[cons.start].to_bits(),
        (before[cons.start] + 1e200).to_bits()
    );
    assert!(net.param_norm_squared().is_infinite());
    net.set_params(&before).unwrap();
    // A valid step is applied exactly.
    let step: Vec<f64> = (0..net.n_params()).map(|k| 1e-3 * k as f64).collect();
    net.apply_step(&mut ws, &step).unwrap();
    for k in 0..before.len() {
        assert_eq!(net.params()[k].to_bits(), (before[k] + step[k]).to_bits());
    }
    // set_params rejects a non-positive width likewise.
    let mut theta = net.params().to_vec();
    theta[widths.start] = 0.0;
    assert_eq!(spec_field(net.set_params(&theta).unwrap_err()), "widths[0]");
}

#[test]
fn recurrent_memory_is_validated() {
    let mut rc = RecurrentCmac::from_spec(&RecurrentCmacSpec {
        ranges: vec![[0.0, 1.0]],
        layers: 1,
        blocks: 2,
        n_outputs: 1,
        width_scale: 1.0,
        init: Init::Zeros,
        recurrent_init: Init::Zeros,
    })
    .unwrap();
    assert!(matches!(
        rc.set_memory(&[0.0]),
        Err(FcmacError::DimensionMismatch { what: "memory", .. })
    ));
    assert!(matches!(
        rc.set_memory(&[0.0, f64::NAN]),
        Err(FcmacError::NonFinite {
            what: "memory",
            index: 1,
            ..
        })
    ));
    rc.set_memory(&[0.5, 0.25]).unwrap();
    assert_eq!(rc.memory(), &[0.5, 0.25]);
}
