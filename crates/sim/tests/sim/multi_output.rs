//! `controllers[i].multi_output`: the per-joint reading builds a complete
//! network per joint, runs, coincides with the shared reading where the
//! receptive fields do not adapt, and is refused where it means nothing.

use sim::Scenario;
use sim::spec::MultiOutput;

/// `paper.toml` shortened to `duration`, every neural controller read as
/// `multi_output`.
fn paper(duration: f64, multi_output: MultiOutput) -> Scenario {
    let mut spec = Scenario::paper().into_spec();
    spec.duration = duration;
    for c in &mut spec.controllers {
        if c.approximator.is_some() {
            c.multi_output = multi_output;
        }
    }
    Scenario::new(spec).unwrap()
}

#[test]
fn per_joint_networks_run_and_differ_where_fields_adapt() {
    let shared = paper(1.0, MultiOutput::Shared);
    let per_joint = paper(1.0, MultiOutput::PerJoint);
    for name in ["cmac", "rcmac", "tfcmac"] {
        let a = super::run(&shared, name).unwrap();
        let b = super::run(&per_joint, name).unwrap();
        assert!(b.metrics.rmse_q.iter().all(|v| v.is_finite()), "{name}");
        // Adaptive means and widths: joint 1's fields now follow joint 1's
        // error alone, so the closed loops part.
        assert_ne!(a.trace.tau, b.trace.tau, "{name}");
    }
}

#[test]
fn readings_coincide_when_only_output_weights_adapt() {
    // The shipped RBF has fixed centres and widths: one network with a
    // weight set per joint and a network per joint are the same function.
    let a = super::run(&paper(1.0, MultiOutput::Shared), "rbf").unwrap();
    let b = super::run(&paper(1.0, MultiOutput::PerJoint), "rbf").unwrap();
    assert_eq!(a.trace.tau, b.trace.tau);
    assert_eq!(a.metrics, b.metrics);
}

#[test]
fn the_key_parses_and_is_refused_outside_neural_controllers() {
    let text = Scenario::paper().spec().to_toml_string().unwrap();
    let with = |name: &str, value: &str| {
        let line = format!("name = \"{name}\"\n");
        assert!(text.contains(&line), "{name}");
        text.replace(&line, &format!("{line}multi_output = {value}\n"))
    };
    let s = Scenario::from_toml_str(&with("tfcmac", "\"per-joint\"")).unwrap();
    let c = s
        .spec()
        .controllers
        .iter()
        .find(|c| c.name == "tfcmac")
        .unwrap();
    assert_eq!(c.multi_output, MultiOutput::PerJoint);
    // The default is not written back.
    assert!(!text.contains("multi_output"));

    let e = Scenario::from_toml_str(&with("pd", "\"per-joint\""))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("controllers[0].multi_output") && e.contains("neural"),
        "{e}"
    );

    let e = Scenario::from_toml_str(&with("cmac", "\"per_joint\""))
        .unwrap_err()
        .to_string();
    assert!(e.contains("multi_output"), "{e}");
}
