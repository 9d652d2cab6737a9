//! The model/workspace split: a workspace never changes a result. Any
//! workspace of the same layout gives the bits of a fresh one (its cached
//! forward pass is keyed by the network's state), and one of another layout
//! is rejected.

use fcmac::{
    ApproxWorkspace, Approximator, Cmac, CmacSpec, ConsequentForm, FcmacError, Init, RecurrentCmac,
    RecurrentCmacSpec, Tfcmac, TfcmacSpec,
};

fn tfcmac(seed: u64, n_outputs: usize) -> Tfcmac {
    Tfcmac::from_spec(&TfcmacSpec {
        ranges: vec![[-1.0, 1.0]; 3],
        layers: 2,
        blocks: 3,
        n_outputs,
        width_scale: 1.0,
        consequent: ConsequentForm::Affine,
        init: Init::Uniform {
            amplitude: 0.5,
            seed,
        },
    })
    .unwrap()
}

fn rcmac(seed: u64) -> RecurrentCmac {
    RecurrentCmac::from_spec(&RecurrentCmacSpec {
        ranges: vec![[-1.0, 1.0]; 2],
        layers: 2,
        blocks: 2,
        n_outputs: 1,
        width_scale: 1.0,
        init: Init::Uniform {
            amplitude: 0.5,
            seed,
        },
        recurrent_init: Init::Uniform {
            amplitude: 0.5,
            seed: seed + 1,
        },
    })
    .unwrap()
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn eval(net: &dyn Approximator, ws: &mut ApproxWorkspace, x: &[f64]) -> Vec<u64> {
    let mut y = vec![0.0; net.n_outputs()];
    net.evaluate_into(ws, x, &mut y).unwrap();
    bits(&y)
}

fn vjp(net: &dyn Approximator, ws: &mut ApproxWorkspace, x: &[f64], c: &[f64]) -> Vec<u64> {
    let mut g = vec![0.0; net.n_params()];
    net.vjp_into(ws, x, c, &mut g).unwrap();
    bits(&g)
}

#[test]
fn workspace_of_another_layout_is_rejected() {
    let mut net = tfcmac(1, 2);
    let x = [0.1, 0.2, 0.3];
    let err = |expected, got| {
        Err(FcmacError::DimensionMismatch {
            what: "workspace",
            expected,
            got,
        })
    };
    // Another output count, then another network type of other rule terms.
    for (mut other, (e, g)) in [
        (tfcmac(1, 1).workspace(), (2, 1)),
        (
            Cmac::from_spec(&CmacSpec {
                ranges: vec![[-1.0, 1.0]; 3],
                layers: 2,
                blocks: 3,
                n_outputs: 2,
                width_scale: 1.0,
                init: Init::Zeros,
            })
            .unwrap()
            .workspace(),
            (4, 1),
        ),
    ] {
        let (mut y, mut gr) = ([0.0; 2], vec![0.0; net.n_params()]);
        assert_eq!(net.evaluate_into(&mut other, &x, &mut y), err(e, g));
        assert_eq!(
            net.vjp_into(&mut other, &x, &[1.0, 0.0], &mut gr),
            err(e, g)
        );
        let before = net.params().to_vec();
        let step = vec![1e-3; net.n_params()];
        assert_eq!(net.apply_step(&mut other, &step), err(e, g));
        assert_eq!(net.params(), &before[..]);
        let mut r = [0.0; 6];
        assert_eq!(net.receptive_fields_into(&mut other, &x, &mut r), err(e, g));
    }
}

#[test]
fn one_workspace_serves_networks_of_the_same_layout() {
    let (a, b) = (tfcmac(1, 2), tfcmac(2, 2));
    let x = [0.3, -0.2, 0.6];
    let c = [0.7, -0.4];
    let want_a = (
        eval(&a, &mut a.workspace(), &x),
        vjp(&a, &mut a.workspace(), &x, &c),
    );
    let want_b = (
        eval(&b, &mut b.workspace(), &x),
        vjp(&b, &mut b.workspace(), &x, &c),
    );
    assert_ne!(want_a.0, want_b.0);
    let mut ws = a.workspace();
    for _ in 0..2 {
        assert_eq!(eval(&a, &mut ws, &x), want_a.0);
        assert_eq!(eval(&b, &mut ws, &x), want_b.0);
        assert_eq!(vjp(&a, &mut ws, &x, &c), want_a.1);
        // An evaluation of `b` followed by a VJP of `a` at the same input.
        assert_eq!(eval(&b, &mut ws, &x), want_b.0);
        assert_eq!(vjp(&a, &mut ws, &x, &c), want_a.1);
        assert_eq!(vjp(&b, &mut ws, &x, &c), want_b.1);
    }
}

#[test]
fn cached_forward_pass_follows_every_change_of_the_network() {
    let x = [0.3, -0.2, 0.6];
    let c = [0.7, -0.4];
    let mut net = tfcmac(3, 2);
    let mut ws = net.workspace();
    let step: Vec<f64> = (0..net.n_params())
        .map(|k| 1e-2 * (k as f64).cos())
        .collect();
    // evaluate → step → VJP at the same input: the VJP of the new θ.
    eval(&net, &mut ws, &x);
    net.apply_step(&mut ws, &step).unwrap();
    assert_eq!(
        vjp(&net, &mut ws, &x, &c),
        vjp(&net, &mut net.workspace(), &x, &c)
    );
    // A clone is a network of its own: before and after it changes, each
    // gets its own values through the shared workspace.
    eval(&net, &mut ws, &x);
    let mut twin = net.clone();
    assert_eq!(eval(&twin, &mut ws, &x), eval(&net, &mut ws, &x));
    twin.apply_step(&mut twin.workspace(), &step).unwrap();
    let fresh_twin = eval(&twin, &mut twin.workspace(), &x);
    assert_ne!(fresh_twin, eval(&net, &mut net.workspace(), &x));
    eval(&net, &mut ws, &x);
    assert_eq!(eval(&twin, &mut ws, &x), fresh_twin);
    // set_params likewise.
    let theta: Vec<f64> = net.params().iter().map(|t| t * 0.5 + 0.01).collect();
    eval(&net, &mut ws, &x);
    net.set_params(&theta).unwrap();
    assert_eq!(
        eval(&net, &mut ws, &x),
        eval(&net, &mut net.workspace(), &x)
    );

    // The recurrent memory: set_memory, advance and reset_state.
    let mut rc = rcmac(5);
    let mut ws = rc.workspace();
    let x = [0.4, -0.1];
    eval(&rc, &mut ws, &x);
    let n_mem = rc.memory().len();
    rc.set_memory(&vec![0.5; n_mem]).unwrap();
    assert_eq!(eval(&rc, &mut ws, &x), eval(&rc, &mut rc.workspace(), &x));
    rc.advance(&ws);
    assert_eq!(eval(&rc, &mut ws, &x), eval(&rc, &mut rc.workspace(), &x));
    rc.reset_state();
    assert_eq!(eval(&rc, &mut ws, &x), eval(&rc, &mut rc.workspace(), &x));
}

#[test]
fn advance_moves_only_this_networks_firing() {
    let x = [0.4, -0.1];
    let mut rc = rcmac(5);
    // A workspace that evaluated another network of the same layout holds
    // no firing of `rc`: the memory becomes zero, as after a reset.
    let other = rcmac(9);
    let mut ws = other.workspace();
    eval(&other, &mut ws, &x);
    let n_mem = rc.memory().len();
    rc.set_memory(&vec![0.5; n_mem]).unwrap();
    rc.advance(&ws);
    assert!(rc.memory().iter().all(|&m| m == 0.0));
    // Its own evaluation through the same workspace is moved.
    eval(&rc, &mut ws, &x);
    rc.advance(&ws);
    assert!(rc.memory().iter().all(|&m| m > 0.0));
    // A step between evaluation and advance does not drop the firing (the
    // controller's order: evaluate, VJP, step, advance).
    let mut a = rcmac(5);
    let mut b = rcmac(5);
    let (mut wa, mut wb) = (a.workspace(), b.workspace());
    let step = vec![1e-3; a.n_params()];
    eval(&a, &mut wa, &x);
    eval(&b, &mut wb, &x);
    a.apply_step(&mut wa, &step).unwrap();
    a.advance(&wa);
    b.advance(&wb);
    assert_eq!(bits(a.memory()), bits(b.memory()));
}
