//! Specs deserialise with documented defaults and reject unknown fields;
//! networks save and load exactly, and loading validates.

use fcmac::{
    Approximator, Cmac, ConsequentForm, DEFAULT_WIDTH_SCALE, Init, Rbf, RbfCentres, RbfSpec,
    RecurrentCmac, RecurrentCmacSpec, Tfcmac, TfcmacSpec,
};

#[test]
fn spec_defaults() {
    let spec: TfcmacSpec = serde_json::from_str(
        r#"{"ranges": [[-1, 1], [0, 2]], "layers": 3, "blocks": 4, "n_outputs": 2}"#,
    )
    .unwrap();
    assert_eq!(spec.width_scale.to_bits(), DEFAULT_WIDTH_SCALE.to_bits());
    assert_eq!(spec.consequent, ConsequentForm::PaperLinear);
    assert_eq!(spec.init, Init::Zeros);
    let rbf: RbfSpec = serde_json::from_str(
        r#"{"ranges": [[0, 1]], "centres": {"kind": "grid", "points": 5}, "n_outputs": 1}"#,
    )
    .unwrap();
    assert!(!rbf.adaptive_centres);
    assert_eq!(rbf.centres, RbfCentres::Grid { points: 5 });
}

#[test]
fn unknown_fields_rejected() {
    let e = serde_json::from_str::<TfcmacSpec>(
        r#"{"ranges": [[-1, 1]], "layers": 3, "blocks": 4, "n_outputs": 2, "layer": 1}"#,
    )
    .unwrap_err();
    assert!(e.to_string().contains("layer"), "{e}");
    let e = serde_json::from_str::<TfcmacSpec>(
        r#"{"ranges": [[-1, 1]], "layers": 3, "blocks": 4, "n_outputs": 2, "init": {"kind": "uniform", "amplitude": 1, "seed": 1, "sed": 2}}"#,
    )
    .unwrap_err();
    assert!(e.to_string().contains("sed"), "{e}");
}

#[test]
fn recurrent_spec_with_constant_init() {
    let spec: RecurrentCmacSpec = rcmac_spec();
    let net = RecurrentCmac::from_spec(&spec).unwrap();
    assert_eq!(net.n_rules(), 8);
    assert!(
        net.recurrent_weights()
            .iter()
            .all(|&w| w.to_bits() == 0.1f64.to_bits())
    );
    assert_eq!(net.recurrent_weights().len(), 16);
}

/// A recurrent CMAC spec from JSON (TOML specs are loaded in the workspace
/// integration tests).
fn rcmac_spec() -> RecurrentCmacSpec {
    serde_json::from_str(
        r#"{"ranges": [[-1, 1], [-2, 2]], "layers": 2, "blocks": 4, "n_outputs": 2,
            "recurrent_init": {"kind": "constant", "value": 0.1}}"#,
    )
    .unwrap()
}

#[test]
fn round_trip_is_exact_and_validated() {
    let mut t = Tfcmac::from_spec(&TfcmacSpec {
        ranges: vec![[-1.0, 1.0]; 3],
        layers: 3,
        blocks: 3,
        n_outputs: 2,
        width_scale: 0.9,
        consequent: ConsequentForm::Affine,
        init: Init::Uniform {
            amplitude: 0.7,
            seed: 3,
        },
    })
    .unwrap();
    // Train a little so that θ is not the spec's.
    let step: Vec<f64> = (0..t.n_params()).map(|k| 1e-3 * (k as f64).sin()).collect();
    t.apply_step(&mut t.workspace(), &step).unwrap();
    let json = serde_json::to_string(&t).unwrap();
    let back: Tfcmac = serde_json::from_str(&json).unwrap();
    assert_eq!(back.parts(), t.parts());
    assert_eq!(back.params(), t.params());
    let x = [0.2, -0.4, 0.9];
    assert_eq!(back.evaluate(&x).unwrap(), t.evaluate(&x).unwrap());

    // Loading validates: a negative width is rejected by name.
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    v["widths"][2] = serde_json::json!(-1.0);
    let e = serde_json::from_value::<Tfcmac>(v).unwrap_err();
    assert!(e.to_string().contains("widths[2]"), "{e}");

    let rc = RecurrentCmac::from_spec(&rcmac_spec()).unwrap();
    let back: RecurrentCmac = serde_json::from_str(&serde_json::to_string(&rc).unwrap()).unwrap();
    assert_eq!(back.parts(), rc.parts());
    let cm = Cmac::from_parts(fcmac::CmacParts {
        n_inputs: 1,
        n_outputs: 1,
        means: vec![0.0, 1.0],
        widths: vec![0.5, 0.5],
        weights: vec![1.0, -1.0],
    })
    .unwrap();
    let back: Cmac = serde_json::from_str(&serde_json::to_string(&cm).unwrap()).unwrap();
    assert_eq!(back.parts(), cm.parts());
    let rbf = Rbf::from_spec(&RbfSpec {
        ranges: vec![[0.0, 1.0]; 2],
        centres: RbfCentres::Grid { points: 3 },
        n_outputs: 2,
        width_scale: 1.0,
        adaptive_centres: true,
        init: Init::Uniform {
            amplitude: 1.0,
            seed: 8,
        },
    })
    .unwrap();
    let back: Rbf = serde_json::from_str(&serde_json::to_string(&rbf).unwrap()).unwrap();
    assert_eq!(back.parts(), rbf.parts());
    assert!(back.adaptive_centres());
}
