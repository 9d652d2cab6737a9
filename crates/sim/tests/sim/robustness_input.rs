//! Bad `[faults]` and `[sweep]` input: each case is a one-line error naming
//! the key path, with exit code 2, never a panic.

use sim::{Scenario, SimError};

const PAPER: &str = include_str!("../../scenarios/paper.toml");

#[track_caller]
fn rejected(extra: &str, key: &str, reason: &str) {
    let text = format!("{PAPER}\n{extra}\n");
    let err = Scenario::from_toml_str(&text).expect_err("must be rejected");
    let (k, msg) = match &err {
        SimError::ScenarioParse { key, message, .. } => {
            (key.clone().unwrap_or_default(), message.clone())
        }
        SimError::InvalidScenario { key, reason, .. } => (key.clone(), reason.clone()),
        other => panic!("unexpected {other:?}"),
    };
    assert!(k.starts_with(key), "key `{k}` vs `{key}` ({err})");
    assert!(msg.contains(reason), "`{msg}` lacks `{reason}`");
    assert_eq!(err.kind(), sim::ErrorKind::BadInput);
    assert!(!err.to_string().contains('\n'), "one line: {err}");
}

#[test]
fn bad_fault_tables_name_their_key() {
    rejected(
        "[faults]\ntorque_limit = [1.0]",
        "faults.torque_limit",
        "2 entries",
    );
    rejected(
        "[faults]\ntorque_limit = [1.0, 0.0]",
        "faults.torque_limit[1]",
        "positive",
    );
    rejected(
        "[faults]\nerror_bound = -1.0",
        "faults.error_bound",
        "positive",
    );
    rejected(
        "[faults]\nerror_bound = nan",
        "faults.error_bound",
        "positive",
    );
    rejected("[faults]\ndelay_samples = -1", "faults.delay_samples", "");
    rejected(
        "[faults]\ndelay_samples = 20000",
        "faults.delay_samples",
        "exceeds",
    );
    rejected("[faults]\ndelay_samples = 1.5", "faults.delay_samples", "");
    rejected(
        "[faults]\nnoise = { q_std = [-1.0, 0.0] }",
        "faults.noise.q_std[0]",
        "non-negative",
    );
    rejected(
        "[faults]\nnoise = { q_std = [1.0] }",
        "faults.noise.q_std",
        "2 entries",
    );
    rejected(
        "[faults]\npayload = { at = -1.0 }",
        "faults.payload.at",
        "non-negative",
    );
    rejected(
        "[faults]\npayload = { at = 1.0, m2_factor = 0.0 }",
        "faults.payload.m2_factor",
        "positive",
    );
    rejected(
        "[faults]\npayload = { at = 1.0, mass = 2.0 }",
        "faults.payload.mass",
        "chain and URDF plants",
    );
    rejected(
        "[faults]\npayload = { at = 1.0, com = [0.0, 0.1, 0.0] }",
        "faults.payload.com",
        "chain and URDF plants",
    );
    rejected(
        "[faults]\ncontroller_model = { l1 = -1.0 }",
        "faults.controller_model.l1_factor",
        "positive",
    );
    rejected(
        "[[faults.disturbances]]\nstart = 1.0\ntorque = [1.0]",
        "faults.disturbances[0].torque",
        "2 entries",
    );
    rejected(
        "[[faults.disturbances]]\nstart = 1.0\nduration = 0.0\ntorque = [1.0, 1.0]",
        "faults.disturbances[0].duration",
        "positive",
    );
    rejected("[faults]\npayloda = 1.0", "faults", "unknown field");
    rejected("[faults]\nerror_bound = \"big\"", "faults.error_bound", "");
}

#[test]
fn bad_sweep_tables_name_their_key() {
    rejected("[sweep]\nparams = []", "sweep.params", "empty");
    let p = |key: &str, dist: &str| format!("[[sweep.params]]\nkey = \"{key}\"\ndist = {dist}");
    rejected(
        &p("plant.model.two_link.m2", "{ uniform = [1.0, 1.0] }"),
        "sweep.params[0].dist.uniform",
        "empty range",
    );
    rejected(
        &p("plant.model.two_link.m2", "{ normal = [1.0, 0.0] }"),
        "sweep.params[0].dist.normal[1]",
        "std > 0",
    );
    rejected(
        &p("plant.model.two_link.m2", "{ uniform = [1.0, nan] }"),
        "sweep.params[0].dist.uniform[1]",
        "must be finite",
    );
    rejected(
        &p("plant.model.two_link.m2", "{ normal = [-inf, 1.0] }"),
        "sweep.params[0].dist.normal[0]",
        "must be finite",
    );
    rejected(
        &p("plant.model.two_link.m2", "{ normal = [2.3, 0.5] }"),
        "sweep.params[0].dist",
        "can draw `plant.model.two_link.m2` = -1.98",
    );
    // An empty truncation keeps nothing of the distribution.
    rejected(
        &format!(
            "{}\ntruncate = [4.0, 0.5]",
            p("plant.model.two_link.m2", "{ normal = [2.3, 0.5] }")
        ),
        "sweep.params[0].truncate",
        "at least 1 %",
    );
    rejected(
        &p("plant.model.two_link.m9", "{ uniform = [1.0, 2.0] }"),
        "sweep.params[0].key",
        "no key `m9`",
    );
    rejected(
        &p("initial_state.q[5]", "{ uniform = [1.0, 2.0] }"),
        "sweep.params[0].key",
        "no entry [5]",
    );
    rejected(
        &p("integrator.substeps", "{ uniform = [1.0, 2.0] }"),
        "sweep.params[0].key",
        "not a floating-point",
    );
    rejected(
        &p("plant.model.two_link.m2", "{ triangle = [1.0, 2.0] }"),
        "sweep.params[0].dist",
        "unknown variant",
    );
    rejected(
        &p("plant.model.two_link.m2", "{ uniform = [1.0] }"),
        "sweep.params[0].dist.uniform",
        "",
    );
    rejected(
        &format!(
            "[sweep]\ncontrollers = [\"lqr\"]\n{}",
            p("plant.model.two_link.m2", "{ uniform = [1.0, 2.0] }")
        ),
        "sweep.controllers[0]",
        "no controller named `lqr`",
    );
}

#[test]
fn good_tables_are_accepted() {
    let text = format!(
        "{PAPER}\n[faults]\ntorque_limit = [60.0, 30.0]\nerror_bound = 1.0\n\n[sweep]\n[[sweep.params]]\nkey = \"initial_state.q[0]\"\ndist = {{ normal = [0.09, 0.01] }}\n"
    );
    let s = Scenario::from_toml_str(&text).unwrap();
    assert_eq!(
        s.faults.clone().unwrap().torque_limit,
        Some(vec![60.0, 30.0])
    );
    // And the fault and sweep tables survive the TOML round trip.
    let s = Scenario::from_toml_str(&text).unwrap();
    let back = Scenario::from_toml_str(&s.to_toml_string().unwrap()).unwrap();
    assert_eq!(back, s);
}
