//! `PerOutput`, one complete network per output: the composite is exactly
//! its parts side by side (evaluation, VJP, steps, recurrent memory), in the
//! documented group-by-group layout, and refuses mismatched parts.
// Bit-for-bit equality is the claim: the composite does the parts' arithmetic.
#![allow(clippy::float_cmp)]

use fcmac::{
    Approximator, Cmac, CmacSpec, ConsequentForm, FcmacError, Init, ParamKind, PerOutput,
    RecurrentCmac, RecurrentCmacSpec, Tfcmac, TfcmacSpec,
};

fn tfcmac(seed: u64) -> Tfcmac {
    Tfcmac::from_spec(&TfcmacSpec {
        ranges: vec![[-1.0, 1.0], [-2.0, 2.0], [-0.5, 0.5]],
        layers: 2,
        blocks: 3,
        n_outputs: 1,
        width_scale: 1.0,
        consequent: ConsequentForm::Affine,
        init: Init::Uniform {
            amplitude: 0.3,
            seed,
        },
    })
    .unwrap()
}

fn rcmac(seed: u64) -> RecurrentCmac {
    RecurrentCmac::from_spec(&RecurrentCmacSpec {
        ranges: vec![[-1.0, 1.0]; 2],
        layers: 2,
        blocks: 3,
        n_outputs: 1,
        width_scale: 1.0,
        init: Init::Uniform {
            amplitude: 0.3,
            seed,
        },
        recurrent_init: Init::Uniform {
            amplitude: 0.2,
            seed: seed + 10,
        },
    })
    .unwrap()
}

const X: [f64; 3] = [0.3, -0.7, 0.1];

#[test]
fn evaluation_and_vjp_are_the_parts_side_by_side() {
    let (a, b) = (tfcmac(1), tfcmac(2));
    let net = PerOutput::new(vec![a.clone(), b.clone()]).unwrap();
    let y = net.evaluate(&X).unwrap();
    assert_eq!(y, [a.evaluate(&X).unwrap()[0], b.evaluate(&X).unwrap()[0]]);

    let c = [0.8, -1.3];
    let g = net.vjp(&X, &c).unwrap();
    let (ga, gb) = (a.vjp(&X, &c[..1]).unwrap(), b.vjp(&X, &c[1..]).unwrap());
    // Group by group, each group output 0's share then output 1's.
    let mut expected = Vec::new();
    for grp in a.param_groups() {
        expected.extend_from_slice(&ga[grp.range.clone()]);
        expected.extend_from_slice(&gb[grp.range.clone()]);
    }
    assert_eq!(g, expected);
    let mut theta = Vec::new();
    for grp in a.param_groups() {
        theta.extend_from_slice(&a.params()[grp.range.clone()]);
        theta.extend_from_slice(&b.params()[grp.range.clone()]);
    }
    assert_eq!(net.params(), &theta[..]);
}

#[test]
fn consequents_have_the_shared_network_layout() {
    let net = PerOutput::new(vec![tfcmac(1), tfcmac(2), tfcmac(3)]).unwrap();
    let part = &net.parts()[0];
    let cons = net.group(ParamKind::Consequents).unwrap();
    assert_eq!(cons.start, 0);
    assert_eq!(cons.len(), 3 * part.n_rules() * part.n_terms());
    // Entry (o · n_rules + l) · n_terms + t is part o's (l, t).
    let (l, t, o) = (4, 2, 2);
    let k = (o * part.n_rules() + l) * part.n_terms() + t;
    assert_eq!(
        net.params()[k],
        net.parts()[o].consequents()[l * part.n_terms() + t]
    );
    // Means and widths: one set per output (the shared network has one).
    let means = net.group(ParamKind::Means).unwrap();
    assert_eq!(means.len(), 3 * part.means().len());
}

#[test]
fn a_step_moves_each_part_by_its_share() {
    let (mut a, mut b) = (tfcmac(1), tfcmac(2));
    let mut net = PerOutput::new(vec![a.clone(), b.clone()]).unwrap();
    let step: Vec<f64> = (0..net.n_params())
        .map(|k| 1e-3 * (k as f64).sin())
        .collect();
    let mut ws = net.workspace();
    net.apply_step(&mut ws, &step).unwrap();
    let (mut sa, mut sb) = (vec![0.0; a.n_params()], vec![0.0; b.n_params()]);
    let mut at = 0;
    for grp in a.param_groups().to_vec() {
        let n = grp.range.len();
        sa[grp.range.clone()].copy_from_slice(&step[at..at + n]);
        sb[grp.range.clone()].copy_from_slice(&step[at + n..at + 2 * n]);
        at += 2 * n;
    }
    a.apply_step(&mut a.workspace(), &sa).unwrap();
    b.apply_step(&mut b.workspace(), &sb).unwrap();
    assert_eq!(net.parts()[0].params(), a.params());
    assert_eq!(net.parts()[1].params(), b.params());
    let y = net.evaluate(&X).unwrap();
    assert_eq!(y, [a.evaluate(&X).unwrap()[0], b.evaluate(&X).unwrap()[0]]);
    assert_eq!(
        net.param_norm_squared(),
        fcmac::sum_of_squares(net.params())
    );
}

#[test]
fn a_refused_step_leaves_every_part_unchanged() {
    let mut net = PerOutput::new(vec![tfcmac(1), tfcmac(2)]).unwrap();
    let before = net.params().to_vec();
    let y0 = net.evaluate(&X).unwrap();
    // A valid share for output 0, a negative width for output 1: output 0
    // has already moved when output 1 refuses, and must be moved back.
    let widths = net.group(ParamKind::Widths).unwrap();
    let mut step = vec![1e-3; net.n_params()];
    step[widths.end - 1] = -1e6;
    let mut ws = net.workspace();
    assert!(net.apply_step(&mut ws, &step).is_err());
    assert_eq!(net.params(), &before[..]);
    assert_eq!(net.evaluate(&X).unwrap(), y0);
    let mut theta = before.clone();
    theta[widths.end - 1] = -1.0;
    assert!(net.set_params(&theta).is_err());
    assert_eq!(net.params(), &before[..]);
    assert_eq!(net.evaluate(&X).unwrap(), y0);
}

#[test]
fn recurrent_parts_keep_their_own_memory() {
    let (mut a, mut b) = (rcmac(1), rcmac(2));
    let mut net = PerOutput::new(vec![a.clone(), b.clone()]).unwrap();
    let (mut ws, mut wa, mut wb) = (net.workspace(), a.workspace(), b.workspace());
    let mut y = [0.0; 2];
    let (mut ya, mut yb) = ([0.0], [0.0]);
    for k in 0..5 {
        let x = [0.2 * k as f64 - 0.4, 0.1 * k as f64];
        net.evaluate_into(&mut ws, &x, &mut y).unwrap();
        a.evaluate_into(&mut wa, &x, &mut ya).unwrap();
        b.evaluate_into(&mut wb, &x, &mut yb).unwrap();
        assert_eq!(y, [ya[0], yb[0]], "step {k}");
        net.advance(&ws);
        a.advance(&wa);
        b.advance(&wb);
    }
    net.reset_state();
    a.reset_state();
    net.evaluate_into(&mut ws, &[0.0, 0.0], &mut y).unwrap();
    a.evaluate_into(&mut wa, &[0.0, 0.0], &mut ya).unwrap();
    assert_eq!(y[0], ya[0]);
}

#[test]
fn mismatched_parts_and_workspaces_are_refused() {
    assert!(matches!(
        PerOutput::<Tfcmac>::new(vec![]),
        Err(FcmacError::InvalidSpec { .. })
    ));
    let two = Cmac::from_spec(&CmacSpec {
        ranges: vec![[-1.0, 1.0]; 3],
        layers: 2,
        blocks: 3,
        n_outputs: 2,
        width_scale: 1.0,
        init: Init::Zeros,
    })
    .unwrap();
    match PerOutput::new(vec![two]) {
        Err(FcmacError::InvalidSpec { field, .. }) => assert_eq!(field, "parts[0].n_outputs"),
        other => panic!("{other:?}"),
    }
    let other_inputs = Tfcmac::from_spec(&TfcmacSpec {
        ranges: vec![[-1.0, 1.0]; 2],
        layers: 2,
        blocks: 3,
        n_outputs: 1,
        width_scale: 1.0,
        consequent: ConsequentForm::Affine,
        init: Init::Zeros,
    })
    .unwrap();
    assert!(matches!(
        PerOutput::new(vec![tfcmac(1), other_inputs]),
        Err(FcmacError::DimensionMismatch {
            what: "part inputs",
            ..
        })
    ));
    // A part's own workspace does not fit the composite, nor the reverse.
    let net = PerOutput::new(vec![tfcmac(1), tfcmac(2)]).unwrap();
    let mut y = [0.0; 2];
    let mut plain = net.parts()[0].workspace();
    assert!(matches!(
        net.evaluate_into(&mut plain, &X, &mut y),
        Err(FcmacError::DimensionMismatch {
            what: "workspace",
            ..
        })
    ));
    let mut composite = net.workspace();
    assert!(matches!(
        net.parts()[0].evaluate_into(&mut composite, &X, &mut y[..1]),
        Err(FcmacError::DimensionMismatch {
            what: "workspace",
            ..
        })
    ));
}
