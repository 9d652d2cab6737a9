//! Integration tests: fcmac.
//!
//! The four approximators, built from TOML specs the way a scenario file
//! would give them, are trained through `&mut dyn Approximator` alone by
//! gradient descent on a smooth two-output function; the learned network is
//! saved and loaded through JSON.

use fcmac::{
    Approximator, Cmac, CmacSpec, ParamKind, Rbf, RbfSpec, RecurrentCmac, RecurrentCmacSpec,
    Tfcmac, TfcmacSpec,
};

const TFCMAC: &str = r#"
ranges = [[-1.0, 1.0], [-1.0, 1.0]]
layers = 3
blocks = 4
n_outputs = 2
consequent = "affine"
"#;

const CMAC: &str = r#"
ranges = [[-1.0, 1.0], [-1.0, 1.0]]
layers = 3
blocks = 4
n_outputs = 2
"#;

const RCMAC: &str = r#"
ranges = [[-1.0, 1.0], [-1.0, 1.0]]
layers = 3
blocks = 4
n_outputs = 2
recurrent_init = { kind = "constant", value = 0.05 }
"#;

const RBF: &str = r#"
ranges = [[-1.0, 1.0], [-1.0, 1.0]]
centres = { kind = "grid", points = 4 }
n_outputs = 2
width_scale = 1.2
adaptive_centres = true
"#;

fn target(x: &[f64]) -> [f64; 2] {
    [
        (std::f64::consts::PI * x[0]).sin() * x[1].cos(),
        0.5 * x[0] * x[1] + 0.3,
    ]
}

fn samples() -> Vec<[f64; 2]> {
    let n = 7;
    let mut v = Vec::new();
    for a in 0..n {
        for b in 0..n {
            v.push([
                -0.9 + 1.8 * a as f64 / (n - 1) as f64,
                -0.9 + 1.8 * b as f64 / (n - 1) as f64,
            ]);
        }
    }
    v
}

/// Mean squared error over the samples, visited in order as one sequence
/// from a reset memory, with `advance` after each (a no-op for static networks).
fn mse(net: &mut dyn Approximator) -> f64 {
    let mut y = [0.0; 2];
    let pts = samples();
    let mut s = 0.0;
    let mut ws = net.workspace();
    net.reset_state();
    for x in &pts {
        net.evaluate_into(&mut ws, x, &mut y).unwrap();
        net.advance(&ws);
        let t = target(x);
        s += (y[0] - t[0]).powi(2) + (y[1] - t[1]).powi(2);
    }
    s / pts.len() as f64
}

/// Stochastic gradient descent on ½‖y − f‖², with per-group rates, through
/// the trait only; each epoch is one sequence from a reset memory. `sign = -1` descends; `+1` is the wrong direction.
fn train(net: &mut dyn Approximator, epochs: usize, sign: f64) {
    let mut y = [0.0; 2];
    let mut g = vec![0.0; net.n_params()];
    let mut step = vec![0.0; net.n_params()];
    let mut ws = net.workspace();
    let rates: Vec<f64> = (0..net.n_params())
        .map(|k| {
            let kind = net
                .param_groups()
                .iter()
                .find(|gr| gr.range.contains(&k))
                .unwrap()
                .kind;
            match kind {
                ParamKind::Consequents => 0.2,
                _ => 0.01,
            }
        })
        .collect();
    for _ in 0..epochs {
        net.reset_state();
        for x in samples() {
            net.evaluate_into(&mut ws, &x, &mut y).unwrap();
            let t = target(&x);
            let c = [y[0] - t[0], y[1] - t[1]];
            net.vjp_into(&mut ws, &x, &c, &mut g).unwrap();
            for k in 0..g.len() {
                step[k] = sign * rates[k] * g[k];
            }
            if net.apply_step(&mut ws, &step).is_err() {
                // A step that would make a width non-positive is refused and
                // θ kept; stop this run (only the wrong-direction run gets here).
                return;
            }
            // The recurrent memory follows the sequence (the gradient holds it fixed).
            net.advance(&ws);
        }
    }
}

fn all() -> Vec<(&'static str, Box<dyn Approximator>)> {
    vec![
        (
            "tfcmac",
            Box::new(Tfcmac::from_spec(&toml::from_str::<TfcmacSpec>(TFCMAC).unwrap()).unwrap()),
        ),
        (
            "cmac",
            Box::new(Cmac::from_spec(&toml::from_str::<CmacSpec>(CMAC).unwrap()).unwrap()),
        ),
        (
            "rcmac",
            Box::new(
                RecurrentCmac::from_spec(&toml::from_str::<RecurrentCmacSpec>(RCMAC).unwrap())
                    .unwrap(),
            ),
        ),
        (
            "rbf",
            Box::new(Rbf::from_spec(&toml::from_str::<RbfSpec>(RBF).unwrap()).unwrap()),
        ),
    ]
}

#[test]
fn every_approximator_learns_through_the_trait() {
    for (name, mut net) in all() {
        let before = mse(net.as_mut());
        train(net.as_mut(), 150, -1.0);
        let after = mse(net.as_mut());
        eprintln!("{name}: mse {before:.4e} -> {after:.4e}");
        assert!(after < 0.1 * before, "{name}: mse {before} -> {after}");
    }
}

/// The learning check can fail: stepping along +gradient does not reduce the error.
#[test]
fn wrong_direction_does_not_learn() {
    for (name, mut net) in all() {
        let before = mse(net.as_mut());
        train(net.as_mut(), 2, 1.0);
        let after = mse(net.as_mut());
        eprintln!("{name} (wrong direction): mse {before:.4e} -> {after:.4e}");
        assert!(after >= before, "{name}: mse {before} -> {after}");
    }
}

#[test]
fn trained_tfcmac_saves_and_loads() {
    let spec: TfcmacSpec = toml::from_str(TFCMAC).unwrap();
    let mut net = Tfcmac::from_spec(&spec).unwrap();
    train(&mut net, 20, -1.0);
    let json = serde_json::to_string(&net).unwrap();
    let back: Tfcmac = serde_json::from_str(&json).unwrap();
    let (mut a, mut b) = ([0.0; 2], [0.0; 2]);
    let (mut ws_a, mut ws_b) = (net.workspace(), back.workspace());
    for x in samples() {
        net.evaluate_into(&mut ws_a, &x, &mut a).unwrap();
        back.evaluate_into(&mut ws_b, &x, &mut b).unwrap();
        for o in 0..2 {
            // serde_json's default parser may differ from the written value
            // by one ulp; the fcmac crate's own tests check bit-exactness.
            assert!((a[o] - b[o]).abs() <= 1e-12 * (1.0 + a[o].abs()));
        }
    }
}

#[test]
fn unknown_toml_field_is_rejected() {
    let bad = format!("{TFCMAC}\nlayres = 2\n");
    let e = toml::from_str::<TfcmacSpec>(&bad).unwrap_err();
    assert!(e.to_string().contains("layres"), "{e}");
}
