#![allow(
    clippy::float_cmp,
    reason = "tests check exact (bit-identical) values on purpose"
)]

use super::parse::{entries, key_path_at, line_column, refine};
use super::*;
use crate::ErrorKind;
use adaptive_control::Gains;

const PAPER: &str = include_str!("../../scenarios/paper.toml");

/// Inserts `line` after the first line of `text` that starts with `prefix`.
fn insert_after(text: &str, prefix: &str, line: &str) -> String {
    let mut out = String::new();
    let mut done = false;
    for l in text.lines() {
        out.push_str(l);
        out.push('\n');
        if !done && l.starts_with(prefix) {
            out.push_str(line);
            out.push('\n');
            done = true;
        }
    }
    assert!(done, "no line starts with {prefix}");
    out
}

fn parse_err(text: &str) -> SimError {
    Scenario::from_toml_str(text).expect_err("must be rejected")
}

/// Asserts that `text` is rejected with an error naming `key` (a prefix
/// match on the reported key path) and whose message contains `reason`.
#[track_caller]
fn assert_rejected(text: &str, key: &str, reason: &str) {
    let err = parse_err(text);
    let (k, msg) = match &err {
        SimError::ScenarioParse { key, message, .. } => {
            (key.clone().unwrap_or_default(), message.clone())
        }
        SimError::InvalidScenario { key, reason, .. } => (key.clone(), reason.clone()),
        other => panic!("unexpected error kind: {other:?}"),
    };
    assert!(
        k.starts_with(key),
        "key `{k}` does not start with `{key}` ({err})"
    );
    assert!(msg.contains(reason), "message `{msg}` lacks `{reason}`");
    assert_eq!(err.kind(), ErrorKind::BadInput);
}

#[test]
fn paper_scenario_parses_with_the_papers_values() {
    let s = Scenario::from_toml_str(PAPER).unwrap();
    assert_eq!(
        s.controller_names(),
        ["pd", "computed-torque", "rbf", "cmac", "rcmac", "tfcmac"]
    );
    assert_eq!(s.dof(), 2);
    assert_eq!(s.plant.model, ModelSpec::TwoLink(TwoLinkArm::paper()));
    assert_eq!(s.initial_state.q, [0.09, -0.09]);
    for c in &s.controllers {
        assert_eq!(c.gains, Gains::paper(), "{}", c.name);
    }
    assert_eq!(s.duration, 10.0);
    assert_eq!(s.sample_time, 1e-3);
}

#[test]
fn toml_round_trip() {
    let s = Scenario::from_toml_str(PAPER).unwrap();
    let text = s.to_toml_string().unwrap();
    let back = Scenario::from_toml_str(&text).unwrap();
    assert_eq!(back, s);
}

#[test]
fn defaults_apply() {
    let minimal = r#"
[plant.model.two_link]
l1 = 1.0
l2 = 1.0
m1 = 0.8
m2 = 2.3
g = 9.8
[reference.sine]
amplitude = [0.1, 0.1]
frequency = [1.0, 1.0]
phase = [0.0, 0.0]
offset = [0.0, 0.0]
[initial_state]
q = [0.0, 0.0]
qd = [0.0, 0.0]
[[controllers]]
name = "pd"
kind = "pd"
gains = { kv = [20.0, 20.0], lambda = [40.0, 40.0], mu = 0.3 }
"#;
    let s = Scenario::from_toml_str(minimal).unwrap();
    assert_eq!(s.duration, 10.0);
    assert_eq!(s.sample_time, 1e-3);
    assert_eq!(s.integrator, Integrator::Rk4 { substeps: 1 });
    assert_eq!(s.plant.friction, FrictionModel::None);
    assert_eq!(s.plant.disturbance, DisturbanceModel::None);
    assert_eq!(s.metrics, MetricsSpec::default());
}

#[test]
fn unknown_keys_name_their_path() {
    assert_rejected(
        &PAPER.replace("duration = 10.0", "durashun = 10.0"),
        "durashun",
        "unknown field",
    );
    assert_rejected(
        &PAPER.replace("m2 = 2.3", "m2 = 2.3\nm3 = 1.0"),
        "plant.model.two_link",
        "unknown field",
    );
    assert_rejected(
        &insert_after(PAPER, "[controllers.rates]", "etaa = 1.0"),
        "controllers[2].rates",
        "unknown field",
    );
    assert_rejected(
        &insert_after(PAPER, "[controllers.approximator.tfcmac]", "layerz = 3"),
        "controllers[5].approximator",
        "unknown field",
    );
    assert_rejected(
        &PAPER.replace("[plant.friction.coulomb]", "[plant.friction.coulombe]"),
        "plant.friction",
        "unknown variant",
    );
}

#[test]
fn wrong_types_and_syntax_name_their_path() {
    assert_rejected(
        &PAPER.replace("substeps = 1", "substeps = \"one\""),
        "integrator",
        "",
    );
    assert_rejected(
        &PAPER.replace("q = [0.09, -0.09]", "q = 0.09"),
        "initial_state.q",
        "",
    );
    assert_rejected(
        &PAPER.replace("kind = \"pd\"", "kind = \"pid\""),
        "controllers[0].kind",
        "unknown variant",
    );
    // Broken TOML syntax: reported with its line.
    match parse_err(&PAPER.replace("l1 = 1.0", "l1 = = 1.0")) {
        SimError::ScenarioParse { line, .. } => {
            let want = PAPER
                .lines()
                .position(|l| l.starts_with("l1 = 1.0"))
                .unwrap()
                + 1;
            assert_eq!(line, want);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn bad_values_name_key_and_reason() {
    let cases: &[(&str, &str, &str, &str)] = &[
        (
            "m1 = 0.8",
            "m1 = -0.8",
            "plant.model.two_link.m1",
            "positive",
        ),
        (
            "m1 = 0.8",
            "m1 = nan",
            "plant.model.two_link.m1",
            "positive",
        ),
        ("c = [0.02, 0.02]", "c = [0.02, -1.0]", "plant.friction", ""),
        (
            "amplitude = [0.2, 0.2]",
            "amplitude = [0.2]",
            "plant.disturbance.sine.amplitude",
            "2 entries",
        ),
        (
            "sample_time = 0.001",
            "sample_time = 0.0",
            "sample_time",
            "positive",
        ),
        (
            "duration = 10.0",
            "duration = 10.0005",
            "duration",
            "multiple",
        ),
        ("duration = 10.0", "duration = -1.0", "duration", "positive"),
        (
            "substeps = 1",
            "substeps = 0",
            "integrator.substeps",
            "at least 1",
        ),
        (
            "q = [0.09, -0.09]",
            "q = [0.09]",
            "initial_state.q",
            "2 entries",
        ),
        (
            "dq = [0.0, 0.0]",
            "dq = [0.0, inf]",
            "initial_state.dq[1]",
            "finite",
        ),
        ("band = 0.005", "band = 0.0", "metrics.band", "positive"),
        (
            "amplitude = [0.1, 0.1]",
            "amplitude = [0.1, 0.1, 0.1]",
            "reference.sine",
            "",
        ),
    ];
    for (from, to, key, reason) in cases {
        assert!(PAPER.contains(from), "{from}");
        assert_rejected(&PAPER.replacen(from, to, 1), key, reason);
    }
}

/// The paper scenario with `reference.min_jerk` in place of the sine.
fn paper_with_min_jerk(waypoints: &str, durations: &str) -> String {
    let start = PAPER.find("[reference.sine]").unwrap();
    let end = PAPER[start..].find("\n\n").unwrap() + start;
    format!(
        "{}[reference.min_jerk]\nwaypoints = {waypoints}\ndurations = {durations}{}",
        &PAPER[..start],
        &PAPER[end..]
    )
}

#[test]
fn min_jerk_references_parse_and_bad_ones_name_their_key() {
    let ok = paper_with_min_jerk("[[0.09, -0.09], [0.3, 0.2], [0.0, 0.0]]", "[4.0, 6.0]");
    let s = Scenario::from_toml_str(&ok).unwrap();
    let ReferenceSpec::MinJerk(r) = &s.reference else {
        panic!("min_jerk expected")
    };
    assert_eq!(
        (r.waypoints.len(), r.durations.as_slice()),
        (3, &[4.0, 6.0][..])
    );
    let back = Scenario::from_toml_str(&s.to_toml_string().unwrap()).unwrap();
    assert_eq!(back, s);
    let cases = [
        (
            "[[0.0, 0.0], [0.3, 0.2]]",
            "[0.0]",
            "reference.min_jerk.durations[0]",
            "positive",
        ),
        (
            "[[0.0, 0.0], [0.3, 0.2]]",
            "[1.0, 1.0]",
            "reference.min_jerk.durations",
            "needs 1 entries",
        ),
        (
            "[[0.0, 0.0], [0.3]]",
            "[1.0]",
            "reference.min_jerk.waypoints[1]",
            "as many entries",
        ),
        (
            "[[0.0, 0.0], [0.3, nan]]",
            "[1.0]",
            "reference.min_jerk.waypoints[1][1]",
            "finite",
        ),
        (
            "[[0.0, 0.0]]",
            "[]",
            "reference.min_jerk.waypoints",
            "needs 2 entries",
        ),
        (
            "[[0.0], [0.3]]",
            "[1.0]",
            "reference.min_jerk.waypoints",
            "needs 2 entries (one per joint), got 1",
        ),
    ];
    for (w, d, key, reason) in cases {
        assert_rejected(&paper_with_min_jerk(w, d), key, reason);
    }
    assert_rejected(
        &ok.replace(
            "durations = [4.0, 6.0]",
            "durations = [4.0, 6.0]\nholds = 1",
        ),
        "reference.min_jerk.holds",
        "unknown field",
    );
}

#[test]
fn a_urdf_model_in_text_is_read_from_the_current_directory_or_an_absolute_path() {
    let robots = concat!(env!("CARGO_MANIFEST_DIR"), "/../robot-dynamics/robots");
    let model = |path: &str| {
        let start = PAPER.find("[plant.model.two_link]").unwrap();
        let end = PAPER[start..].find("\n\n").unwrap() + start;
        format!(
            "{}[plant.model.urdf]\npath = \"{path}\"\n{}",
            &PAPER[..start],
            &PAPER[end..]
        )
    };
    // The paper's friction has two coefficients: the 6-joint UR5 loads (an
    // absolute path), then the rest of the scenario is refused for its size.
    let e = parse_err(&model(&format!("{robots}/ur5.urdf")));
    let SimError::InvalidScenario { key, reason, .. } = &e else {
        panic!("{e:?}")
    };
    assert_eq!(key, "plant.friction.coulomb.c");
    assert!(reason.contains("needs 6 entries"), "{reason}");
    // `cargo test` runs in the crate's directory.
    assert_rejected(
        &model("no/such/dir/ur5.urdf"),
        "plant.model.urdf.path",
        "no/such/dir/ur5.urdf: cannot read the URDF file",
    );
    let e = parse_err(&model("no/such/dir/ur5.urdf"));
    assert!(
        matches!(e, SimError::ScenarioParse { line, .. } if line > 30),
        "{e:?}"
    );
}

#[test]
fn bad_controller_values_name_key_and_reason() {
    let s = Scenario::from_toml_str(PAPER).unwrap();
    let check = |edit: &dyn Fn(&mut ScenarioSpec), key: &str, reason: &str| match s.edit(edit) {
        Err(SimError::InvalidScenario {
            key: k, reason: r, ..
        }) => {
            assert!(k.starts_with(key), "key `{k}` vs `{key}`");
            assert!(r.contains(reason), "reason `{r}` lacks `{reason}`");
        }
        other => panic!("expected InvalidScenario at {key}, got {other:?}"),
    };
    check(
        &|t| t.controllers[0].gains.kv = vec![20.0, -1.0],
        "controllers[0].gains.kv[1]",
        "",
    );
    check(
        &|t| t.controllers[1].gains.kv = vec![20.0],
        "controllers[1].gains",
        "",
    );
    check(
        &|t| t.controllers[5].rates.as_mut().unwrap().consequents = -1.0,
        "controllers[5].rates.consequents",
        "",
    );
    check(
        &|t| t.controllers[5].rates = None,
        "controllers[5].rates",
        "required",
    );
    check(
        &|t| t.controllers[5].approximator = None,
        "controllers[5].approximator",
        "required",
    );
    check(
        &|t| t.controllers[0].rates = s.controllers[5].rates.clone(),
        "controllers[0].rates",
        "only allowed",
    );
    check(
        &|t| t.controllers[3].name = "pd".into(),
        "controllers[3].name",
        "already used",
    );
    check(
        &|t| t.controllers[3].name = "Bad Name".into(),
        "controllers[3].name",
        "a-z",
    );
    check(&|t| t.controllers.clear(), "controllers", "at least one");
    check(
        &|t| {
            if let Some(ApproximatorSpec::Tfcmac(a)) = &mut t.controllers[5].approximator {
                a.ranges.pop();
            }
        },
        "controllers[5].approximator.tfcmac.ranges",
        "ranges",
    );
    check(
        &|t| {
            if let Some(ApproximatorSpec::Tfcmac(a)) = &mut t.controllers[5].approximator {
                a.layers = 0;
            }
        },
        "controllers[5].approximator.tfcmac.layers",
        "",
    );
    check(
        &|t| {
            if let Some(ApproximatorSpec::Cmac(a)) = &mut t.controllers[3].approximator {
                a.n_outputs = 3;
            }
        },
        "controllers[3].approximator.cmac.n_outputs",
        "joints",
    );
    check(
        &|t| t.controllers[4].options.width_floor = Some(-1.0),
        "controllers[4].options.width_floor",
        "",
    );
}

/// Asserts that `text` is rejected naming exactly `key`, with `reason`
/// in the message, and (for parse errors) at the line of `line_of`.
#[track_caller]
fn assert_key(text: &str, key: &str, reason: &str, line_of: Option<&str>) {
    let err = parse_err(text);
    let (k, msg, line) = match &err {
        SimError::ScenarioParse {
            key, message, line, ..
        } => (
            key.clone().unwrap_or_default(),
            message.clone(),
            Some(*line),
        ),
        SimError::InvalidScenario { key, reason, .. } => (key.clone(), reason.clone(), None),
        other => panic!("unexpected error kind: {other:?}"),
    };
    assert_eq!(k, key, "{err}");
    assert!(msg.contains(reason), "message `{msg}` lacks `{reason}`");
    if let (Some(needle), Some(line)) = (line_of, line) {
        let want = text.lines().position(|l| l.contains(needle)).unwrap() + 1;
        assert_eq!(line, want, "{err}");
    }
    assert_eq!(err.kind(), ErrorKind::BadInput);
}

const RK4: &str = "method = \"rk4\"\nsubsteps = 1\n";

/// The paper's scenario with its `[integrator]` body replaced.
fn with_integrator(body: &str) -> String {
    assert!(PAPER.contains(RK4));
    PAPER.replacen(RK4, body, 1)
}

#[test]
fn every_integrator_error_names_its_key() {
    let dp = |rtol: &str, atol: &str, max_steps: &str| {
        with_integrator(&format!(
            "method = \"dormand-prince\"\nrtol = {rtol}\natol = {atol}\nmax_steps = {max_steps}\n"
        ))
    };
    // Parse errors: the internally tagged table used to be reported as
    // a whole (`integrator`, at its header line).
    let rk4 = |line: &str| with_integrator(&format!("method = \"rk4\"\n{line}\n"));
    let cases: Vec<(String, &str, &str, Option<&str>)> = vec![
        (
            rk4("substeps = \"one\""),
            "integrator.substeps",
            "invalid type: string",
            Some("substeps"),
        ),
        (
            rk4("substeps = -1"),
            "integrator.substeps",
            "integer `-1`",
            Some("substeps"),
        ),
        (
            rk4("substeps = 1.5"),
            "integrator.substeps",
            "floating point `1.5`",
            Some("substeps"),
        ),
        (
            rk4("substepz = 1"),
            "integrator.substepz",
            "unknown field",
            Some("substepz"),
        ),
        (
            rk4("substeps = 1\nrtol = 1e-6"),
            "integrator.rtol",
            "unknown field `rtol`, expected `substeps`",
            Some("rtol"),
        ),
        (
            with_integrator("method = \"dormand-prince\"\natol = 1e-9\nmax_steps = 10\n"),
            "integrator.rtol",
            "missing field `rtol`",
            None,
        ),
        (
            with_integrator("method = \"dormand-prince\"\nsubsteps = 1\n"),
            "integrator.substeps",
            "unknown field `substeps`",
            Some("substeps"),
        ),
        (
            dp("1e-6", "\"tiny\"", "10"),
            "integrator.atol",
            "expected f64",
            Some("atol"),
        ),
        (
            dp("1e-6", "1e-9", "-10"),
            "integrator.max_steps",
            "integer `-10`",
            Some("max_steps"),
        ),
        (
            dp("1e-6", "1e-9", "true"),
            "integrator.max_steps",
            "boolean `true`",
            Some("max_steps"),
        ),
        (
            dp("[1e-6]", "1e-9", "10"),
            "integrator.rtol",
            "sequence",
            Some("rtol"),
        ),
        (
            with_integrator("substeps = 1\n"),
            "integrator.method",
            "missing field `method`",
            None,
        ),
        (
            with_integrator("method = \"euler\"\nsubsteps = 1\n"),
            "integrator.method",
            "unknown variant `euler`",
            Some("euler"),
        ),
        // Validation errors: key and why.
        (
            rk4("substeps = 0"),
            "integrator.substeps",
            "at least 1",
            None,
        ),
        (
            dp("-1e-6", "1e-9", "10"),
            "integrator.rtol",
            "must be finite and positive, got -0.000001",
            None,
        ),
        (
            dp("nan", "1e-9", "10"),
            "integrator.rtol",
            "finite and positive, got NaN",
            None,
        ),
        (
            dp("1e-6", "0.0", "10"),
            "integrator.atol",
            "finite and positive, got 0",
            None,
        ),
        (
            dp("1e-6", "inf", "10"),
            "integrator.atol",
            "finite and positive, got inf",
            None,
        ),
        (
            dp("1e-6", "1e-9", "0"),
            "integrator.max_steps",
            "at least 1",
            None,
        ),
    ];
    for (text, key, reason, line_of) in &cases {
        assert_key(text, key, reason, *line_of);
    }
    // The well-formed Dormand–Prince table is accepted.
    let ok = Scenario::from_toml_str(&dp("1e-6", "1e-9", "10")).unwrap();
    assert_eq!(
        ok.integrator,
        Integrator::DormandPrince {
            rtol: 1e-6,
            atol: 1e-9,
            max_steps: 10
        }
    );
}

#[test]
fn friction_errors_name_the_coefficient() {
    let coulomb = "c = [0.02, 0.02]";
    assert!(PAPER.contains(coulomb));
    // Validated while deserialised upstream: used to be `plant.friction`.
    assert_key(
        &PAPER.replacen(coulomb, "c = [0.02, -1.0]", 1),
        "plant.friction.coulomb.c[1]",
        "non-negative",
        Some("c = [0.02, -1.0]"),
    );
    // One entry per joint: used to be a `qd` dimension mismatch at `plant.friction`.
    assert_key(
        &PAPER.replacen(coulomb, "c = [0.02]", 1),
        "plant.friction.coulomb.c",
        "needs 2 entries (one per joint), got 1",
        None,
    );
    let header = "[plant.friction.coulomb] # Eq. (31): F(q') = 0.02 sgn(q')\nc = [0.02, 0.02]\n";
    assert!(PAPER.contains(header));
    let sum = |b: &str| {
        PAPER.replacen(
                header,
                &format!(
                    "[plant.friction]\nsum = [{{ coulomb = {{ c = [0.02, 0.02] }} }}, {{ viscous = {{ b = {b} }} }}]\n"
                ),
                1,
            )
    };
    assert!(Scenario::from_toml_str(&sum("[0.1, 0.1]")).is_ok());
    assert_key(
        &sum("[0.1]"),
        "plant.friction.sum[1].viscous.b",
        "needs 2 entries",
        None,
    );
    assert_key(
        &sum("[0.1, -0.1]"),
        "plant.friction.sum[1].viscous.b[1]",
        "non-negative",
        None,
    );
}

#[test]
fn tagged_approximator_tables_name_the_inner_key() {
    let centres = "centres = { kind = \"diagonal\", count = 9 }";
    let init = "init = { kind = \"zeros\" }";
    assert!(PAPER.contains(centres) && PAPER.contains(init));
    let rbf = "controllers[2].approximator.rbf";
    let cases = [
        (
            PAPER.replacen(
                centres,
                "centres = { kind = \"diagonal\", count = \"x\" }",
                1,
            ),
            format!("{rbf}.centres.count"),
            "invalid type",
        ),
        (
            PAPER.replacen(centres, "centres = { kind = \"diagonal\", cont = 9 }", 1),
            format!("{rbf}.centres.cont"),
            "unknown field",
        ),
        (
            PAPER.replacen(init, "init = { kind = \"constant\", value = \"x\" }", 1),
            format!("{rbf}.init.value"),
            "expected f64",
        ),
        (
            PAPER.replacen(init, "init = { kind = \"constant\" }", 1),
            format!("{rbf}.init.value"),
            "missing field `value`",
        ),
    ];
    for (text, key, reason) in &cases {
        assert_key(text, key, reason, None);
    }
    // A huge diagonal count is an error, not an overflow panic in fcmac.
    assert_key(
        &PAPER.replacen(
            centres,
            "centres = { kind = \"diagonal\", count = 9223372036854775807 }",
            1,
        ),
        &format!("{rbf}.centres.count"),
        "at most",
        None,
    );
}

#[test]
fn refinement_needs_exactly_one_fitting_key() {
    let text = "[t]\nkind = \"k\"\na = \"x\"\nb = \"x\"\nc = 1.5\n[u]\nd = 2\n";
    let all = entries(text).unwrap();
    // Two keys hold the string "x": ambiguous, the table is kept.
    assert_eq!(
        refine(&all, "t", "invalid type: string \"x\", expected f64"),
        None
    );
    let line = |p: Option<(String, usize)>| p.map(|(k, at)| (k, line_column(text, at).0));
    assert_eq!(
        line(refine(
            &all,
            "t",
            "invalid type: floating point `1.5`, expected usize"
        )),
        Some(("t.c".to_owned(), 5))
    );
    // Only keys under the table count (`u.d` is not under `t`).
    assert_eq!(
        refine(&all, "t", "invalid value: integer `2`, expected u8"),
        None
    );
    assert_eq!(
        line(refine(&all, "t", "unknown field `b`, expected `a`")),
        Some(("t.b".to_owned(), 4))
    );
    assert_eq!(
        refine(&all, "t", "missing field `e`").map(|r| r.0),
        Some("t.e".to_owned())
    );
    assert_eq!(refine(&all, "t", "something else entirely"), None);
}

#[test]
fn unknown_controller_lists_the_available_ones() {
    let s = Scenario::from_toml_str(PAPER).unwrap();
    match s.controller("lqr") {
        Err(SimError::UnknownController { name, available }) => {
            assert_eq!(name, "lqr");
            assert_eq!(available.len(), 6);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn key_path_lookup_is_exact_on_known_offsets() {
    let text = "a = 1\n[b]\nc = [1, 2]\n[[d]]\ne = 3\n[[d]]\nf = { g = 4 }\n";
    let all = entries(text).unwrap();
    let at = |needle: &str| key_path_at(&all, text.find(needle).unwrap()).unwrap();
    assert_eq!(at("a ="), "a");
    assert_eq!(at("c ="), "b.c");
    assert_eq!(at("2]"), "b.c[1]");
    assert_eq!(at("e ="), "d[0].e");
    assert_eq!(at("g ="), "d[1].f.g");
    assert_eq!(at("4 }"), "d[1].f.g");
}

#[test]
fn a_run_whose_trace_would_not_fit_in_memory_is_refused_by_the_check() {
    // 99 999 s at 1 kHz: 10⁸ samples, 16.8 GB of trace for two joints.
    let long = PAPER.replace("duration = 10.0", "duration = 99999.0");
    assert_ne!(long, PAPER, "the paper scenario states its duration");
    assert_rejected(&long, "duration", "would take 16.8 GB");
    // The largest run that fits passes: 1 GiB / 168 B ≈ 6.4·10⁶ samples.
    let fits = PAPER.replace("duration = 10.0", "duration = 6000.0");
    assert!(Scenario::from_toml_str(&fits).is_ok());
}

#[test]
fn the_embedded_paper_scenario_is_the_shipped_file() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/paper.toml");
    assert_eq!(Scenario::paper(), Scenario::load(Path::new(path)).unwrap());
}

#[test]
fn errors_of_a_loaded_scenario_name_its_file() {
    let dir = std::env::temp_dir().join(format!("sim-spec-file-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad_toml = dir.join("bad-syntax.toml");
    std::fs::write(&bad_toml, "duration = [\n").unwrap();
    let e = Scenario::load(&bad_toml).unwrap_err();
    assert!(matches!(&e, SimError::ScenarioParse { file: Some(f), .. } if f == &bad_toml));
    assert!(e.to_string().contains("bad-syntax.toml"), "{e}");
    let bad_value = dir.join("bad-value.toml");
    std::fs::write(
        &bad_value,
        PAPER.replace("sample_time = 0.001", "sample_time = -1.0"),
    )
    .unwrap();
    let e = Scenario::load(&bad_value).unwrap_err();
    assert!(
        e.to_string().starts_with(&format!(
            "scenario `{}`: key `sample_time`",
            bad_value.display()
        )),
        "{e}"
    );
    // Without a file, the message says `scenario`.
    let e = Scenario::from_toml_str("duration = [\n").unwrap_err();
    assert!(e.to_string().starts_with("scenario: "), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn former_key_names_are_still_read() {
    // `initial_state.qd` (now `dq`) and the payload / model factors without
    // their `_factor` suffix.
    let old = PAPER.replacen("dq = [0.0, 0.0]", "qd = [0.0, 0.0]", 1);
    assert_ne!(old, PAPER);
    assert_eq!(Scenario::from_toml_str(&old).unwrap(), Scenario::paper());
    let with = |faults: &str| Scenario::from_toml_str(&format!("{PAPER}\n[faults]\n{faults}\n"));
    let a = with("controller_model = { m1 = 0.8, l2 = 1.1 }").unwrap();
    let b = with("controller_model = { m1_factor = 0.8, l2_factor = 1.1 }").unwrap();
    assert_eq!(a, b);
    let scale = b.faults.as_ref().unwrap().controller_model.unwrap();
    assert_eq!((scale.m1, scale.l2, scale.m2), (0.8, 1.1, 1.0));
    // Written back, the scenario uses the current names.
    let text = b.to_toml_string().unwrap();
    assert!(
        text.contains("m1_factor") && text.contains("dq = "),
        "{text}"
    );
}

/// `extends`: composition of scenario files.
mod compose {
    use std::path::PathBuf;

    use super::super::compose::redundant_keys;
    use super::*;

    /// A fresh directory holding `paper.toml` and the given files.
    fn dir_with(name: &str, files: &[(&str, &str)]) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("sim-compose-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("paper.toml"), PAPER).unwrap();
        for (f, text) in files {
            std::fs::write(dir.join(f), text).unwrap();
        }
        dir
    }

    /// The scenarios of real arms (URDF plants), which extend nothing.
    const ARM_SCENARIOS: [&str; 2] = ["ur5.toml", "panda.toml"];

    fn shipped(name: &str) -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenarios")
            .join(name)
    }

    #[test]
    fn every_shipped_scenario_but_the_paper_and_the_arms_extends_its_base_and_repeats_nothing() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
        let (mut seen, mut arms) = (0, 0);
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            if !name.ends_with(".toml") || name == "paper.toml" {
                continue;
            }
            let text = std::fs::read_to_string(&path).unwrap();
            if ARM_SCENARIOS.contains(&name.as_str()) {
                // Another plant, reference and controllers: nothing to inherit.
                assert!(!super::super::compose::has_extends(&text), "{name}");
                arms += 1;
                continue;
            }
            seen += 1;
            // An arm's tuned controllers extend that arm's scenario.
            let base = ARM_SCENARIOS
                .iter()
                .find(|a| name == a.replace(".toml", "-tuned.toml"))
                .copied()
                .unwrap_or("paper.toml");
            assert!(
                text.contains(&format!("\nextends = \"{base}\"\n")),
                "{name} does not extend {base}"
            );
            assert_eq!(
                redundant_keys(&path).unwrap(),
                Vec::<String>::new(),
                "{name}"
            );
            let s = Scenario::load(&path).unwrap();
            // The tuned controllers are the one deliberate difference.
            if base == "paper.toml" && name != "paper-robust.toml" {
                assert_eq!(s.controllers, Scenario::paper().controllers, "{name}");
            }
        }
        assert_eq!(
            (seen, arms),
            (10 + ARM_SCENARIOS.len(), ARM_SCENARIOS.len())
        );
    }

    #[test]
    fn the_repetition_check_finds_a_copied_controller_block() {
        // A copy of the paper's TFCMAC block (one rate changed) below
        // `extends`: every key but that rate is a repetition.
        let start = PAPER.find("name = \"tfcmac\"").unwrap();
        let block = &PAPER[PAPER[..start].rfind("[[controllers]]").unwrap()..];
        let block = block.replacen("consequents = ", "consequents = 1.0 # ", 1);
        let dir = dir_with(
            "repeat",
            &[(
                "copy.toml",
                &format!("extends = \"paper.toml\"\nduration = 10.0\n{block}"),
            )],
        );
        let found = redundant_keys(&dir.join("copy.toml")).unwrap();
        assert!(found.contains(&"duration".to_owned()), "{found:?}");
        assert!(
            found.contains(&"controllers[0].gains".to_owned())
                || found.contains(&"controllers[0].gains.kv".to_owned()),
            "{found:?}"
        );
        assert!(
            found.iter().all(|k| !k.ends_with("consequents")),
            "{found:?}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn shipped_friction_scenario_is_the_paper_with_its_friction_and_faults() {
        let s = Scenario::load(&shipped("faults-friction.toml")).unwrap();
        let paper = Scenario::paper();
        let mut expected = paper.into_spec();
        expected.description = s.description.clone();
        // `plant.friction` switches variant (coulomb → sum): replaced whole.
        expected.plant.friction = s.plant.friction.clone();
        expected.faults = s.faults.clone();
        assert_eq!(s.spec(), &expected);
        assert!(
            matches!(s.plant.friction, FrictionModel::Sum(_)),
            "{:?}",
            s.plant.friction
        );
    }

    #[test]
    fn controllers_merge_by_name_and_tables_key_by_key() {
        let child = "extends = \"paper.toml\"\n\
            [plant.model.two_link]\nm2 = 3.0\n\
            [[controllers]]\nname = \"tfcmac\"\nrates = { consequents = 5000.0 }\n\
            [[controllers]]\nname = \"pd-soft\"\nkind = \"pd\"\n\
            gains = { kv = [5.0, 5.0], lambda = [10.0, 10.0], mu = 0.1 }\n";
        let dir = dir_with("merge", &[("child.toml", child)]);
        let s = Scenario::load(&dir.join("child.toml")).unwrap();
        let paper = Scenario::paper();
        let ModelSpec::TwoLink(arm) = &s.plant.model else {
            panic!("two-link model expected")
        };
        assert_eq!((arm.m1, arm.m2, arm.l2), (0.8, 3.0, 1.0));
        assert_eq!(s.controllers.len(), paper.controllers.len() + 1);
        let t = s.controllers.iter().find(|c| c.name == "tfcmac").unwrap();
        let p = paper
            .controllers
            .iter()
            .find(|c| c.name == "tfcmac")
            .unwrap();
        let (tr, pr) = (t.rates.as_ref().unwrap(), p.rates.as_ref().unwrap());
        assert_eq!(tr.consequents, 5000.0);
        assert_eq!((tr.means, tr.widths), (pr.means, pr.widths));
        assert_eq!((&t.approximator, &t.gains), (&p.approximator, &p.gains));
        assert_eq!(s.controllers.last().unwrap().name, "pd-soft");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_different_variant_replaces_the_inherited_table() {
        // `[plant.model.chain]` over the paper's `two_link`: a merge would
        // leave both keys (an error); the variant replaces it.
        let chain = serde_json::to_string(robot_dynamics::SerialChain::paper_arm().spec()).unwrap();
        let chain: toml::Value = serde_json::from_str(&chain).unwrap();
        let mut t = toml::Table::new();
        t.insert("extends".into(), "paper.toml".into());
        let mut model = toml::Table::new();
        model.insert("chain".into(), chain);
        let mut plant = toml::Table::new();
        plant.insert("model".into(), model.into());
        t.insert("plant".into(), plant.into());
        let text = toml::to_string(&t).unwrap();
        let dir = dir_with("variant", &[("chain.toml", &text)]);
        let s = Scenario::load(&dir.join("chain.toml")).unwrap();
        assert!(matches!(s.plant.model, ModelSpec::Chain(_)));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn errors_name_the_file_and_key_that_set_the_value() {
        // A bad value inherited from the base: the base file and its key,
        // and the file that extended it.
        let base = PAPER.replace("sample_time = 0.001", "sample_time = -1.0");
        let dir = dir_with(
            "errors",
            &[
                ("base.toml", &base),
                ("child.toml", "extends = \"base.toml\"\nduration = 5.0\n"),
                (
                    "typo.toml",
                    "extends = \"paper.toml\"\n\n[metrics]\nbnad = 1.0\n",
                ),
                (
                    "bad-rate.toml",
                    "extends = \"paper.toml\"\n[[controllers]]\nname = \"cmac\"\n\
                     rates = { consequents = -1.0 }\n",
                ),
            ],
        );
        let child = dir.join("child.toml");
        let e = Scenario::load(&child).unwrap_err();
        let SimError::InvalidScenario { file, key, reason } = &e else {
            panic!("{e:?}")
        };
        assert_eq!(
            (file.as_deref(), key.as_str()),
            (Some(&*dir.join("base.toml")), "sample_time")
        );
        assert!(reason.contains(&child.display().to_string()), "{e}");
        // A parse error in the extending file: its line and column there.
        let e = Scenario::load(&dir.join("typo.toml")).unwrap_err();
        let SimError::ScenarioParse {
            file,
            key,
            line,
            column,
            ..
        } = &e
        else {
            panic!("{e:?}")
        };
        assert_eq!(file.as_deref(), Some(&*dir.join("typo.toml")));
        assert_eq!(
            (key.as_deref(), *line, *column),
            (Some("metrics.bnad"), 4, 1),
            "{e}"
        );
        // A check error on a merged controller: the key as written in the
        // extending file (controllers[0]), not its merged index.
        let e = Scenario::load(&dir.join("bad-rate.toml")).unwrap_err();
        let SimError::InvalidScenario { file, key, .. } = &e else {
            panic!("{e:?}")
        };
        assert_eq!(file.as_deref(), Some(&*dir.join("bad-rate.toml")));
        assert_eq!(key, "controllers[0].rates.consequents", "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn bad_extends_are_typed_errors_at_the_key() {
        let dir = dir_with(
            "bad-extends",
            &[
                ("a.toml", "extends = \"b.toml\"\n"),
                ("b.toml", "extends = \"a.toml\"\n"),
                ("missing.toml", "extends = \"nowhere.toml\"\n"),
                ("number.toml", "extends = 3\n"),
                ("syntax.toml", "extends = \"broken.toml\"\n"),
                ("broken.toml", "extends = \"paper.toml\"\nduration = [\n"),
                (
                    "nameless.toml",
                    "extends = \"paper.toml\"\n[[controllers]]\nkind = \"pd\"\n",
                ),
            ],
        );
        let err = |f: &str| Scenario::load(&dir.join(f)).unwrap_err();
        let at_key_in = |f: &str, in_file: &str, key: &str, reason: &str| {
            let e = err(f);
            assert_eq!(e.kind(), ErrorKind::BadInput, "{e}");
            let SimError::InvalidScenario {
                file,
                key: k,
                reason: r,
            } = &e
            else {
                panic!("{f}: {e:?}")
            };
            assert_eq!(file.as_deref(), Some(&*dir.join(in_file)), "{e}");
            assert_eq!(k, key, "{e}");
            assert!(r.contains(reason), "{f}: {e}");
        };
        let at_key = |f: &str, key: &str, reason: &str| at_key_in(f, f, key, reason);
        // b extends a, whose `extends` closes the cycle.
        at_key_in("b.toml", "a.toml", "extends", "cycle");
        at_key("missing.toml", "extends", "cannot read");
        at_key("number.toml", "extends", "got integer");
        at_key("nameless.toml", "controllers[0].name", "needs a name");
        let e = err("syntax.toml");
        assert!(
            matches!(&e, SimError::ScenarioParse { file: Some(f), line: 2, .. } if f == &dir.join("broken.toml")),
            "{e:?}"
        );
        // From text there is no file to resolve `extends` against.
        let e = Scenario::from_toml_str("extends = \"paper.toml\"\n").unwrap_err();
        assert!(
            matches!(&e, SimError::InvalidScenario { key, .. } if key == "extends"),
            "{e:?}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
