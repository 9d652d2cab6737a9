//! The library entry points beside `sim::run`: `run_on_body` (a scenario's
//! controller on a caller-given rigid body) and `compare_each` (every
//! controller, every outcome). Checked against `sim::run` on scenarios that
//! carry the same body, not against recorded numbers.

use nalgebra::DMatrix;
use robot_dynamics::{Coriolis, DynamicsError, Gravity, Inertia, Model, SerialChain, TwoLinkArm};
use sim::scenario::ModelSpec;
use sim::{Scenario, SimError};

fn paper(duration: f64) -> Scenario {
    let mut s = Scenario::load(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper.toml"),
    )
    .unwrap();
    s.duration = duration;
    s
}

fn arm_of(s: &Scenario) -> TwoLinkArm {
    match &s.plant.model {
        ModelSpec::TwoLink(arm) => *arm,
        other => panic!("the paper's plant is the two-link arm, not {other:?}"),
    }
}

/// A rigid body of a type `sim` has never seen: the two-link arm behind a
/// wrapper that delegates every term.
#[derive(Debug, Clone, Copy)]
struct Wrapped(TwoLinkArm);

impl Model for Wrapped {
    type Workspace = <TwoLinkArm as Model>::Workspace;
    fn dof(&self) -> usize {
        self.0.dof()
    }
    fn workspace(&self) -> Self::Workspace {
        self.0.workspace()
    }
}

impl Inertia for Wrapped {
    fn inertia_into(
        &self,
        ws: &mut Self::Workspace,
        q: &[f64],
        m: &mut DMatrix<f64>,
    ) -> Result<(), DynamicsError> {
        self.0.inertia_into(ws, q, m)
    }
}

impl Coriolis for Wrapped {
    fn coriolis_into(
        &self,
        ws: &mut Self::Workspace,
        q: &[f64],
        qd: &[f64],
        v: &mut DMatrix<f64>,
    ) -> Result<(), DynamicsError> {
        self.0.coriolis_into(ws, q, qd, v)
    }
}

impl Gravity for Wrapped {
    fn gravity_into(
        &self,
        ws: &mut Self::Workspace,
        q: &[f64],
        g: &mut [f64],
    ) -> Result<(), DynamicsError> {
        self.0.gravity_into(ws, q, g)
    }
}

/// A one-joint pendulum `m l² q̈ + m g l sin q = τ`: a body with the wrong
/// number of joints for the paper's scenario.
#[derive(Debug, Clone, Copy)]
struct Pendulum;

impl Model for Pendulum {
    type Workspace = ();
    fn dof(&self) -> usize {
        1
    }
    fn workspace(&self) {}
}

impl Inertia for Pendulum {
    fn inertia_into(
        &self,
        (): &mut (),
        _: &[f64],
        m: &mut DMatrix<f64>,
    ) -> Result<(), DynamicsError> {
        m[(0, 0)] = 1.0;
        Ok(())
    }
}

impl Coriolis for Pendulum {
    fn coriolis_into(
        &self,
        (): &mut (),
        _: &[f64],
        _: &[f64],
        v: &mut DMatrix<f64>,
    ) -> Result<(), DynamicsError> {
        v[(0, 0)] = 0.0;
        Ok(())
    }
}

impl Gravity for Pendulum {
    fn gravity_into(&self, (): &mut (), q: &[f64], g: &mut [f64]) -> Result<(), DynamicsError> {
        g[0] = 9.81 * q[0].sin();
        Ok(())
    }
}

#[test]
fn run_on_body_with_the_scenarios_own_body_is_run_bit_for_bit() {
    let s = paper(0.3);
    let arm = arm_of(&s);
    let names = s.controller_names();
    assert_eq!(names.len(), 6);
    for name in &names {
        let expected = sim::run(&s, name).unwrap();
        assert_eq!(sim::run_on_body(&s, name, arm).unwrap(), expected, "{name}");
        // Another type with the same dynamics: the same bits.
        assert_eq!(
            sim::run_on_body(&s, name, Wrapped(arm)).unwrap(),
            expected,
            "{name} (wrapped)"
        );
    }
}

#[test]
fn run_on_body_is_run_on_the_scenario_that_carries_the_body() {
    // A heavier second link given to `run_on_body` equals `run` of the
    // scenario whose plant is that arm, for every controller: so the plant
    // is the given body, and `computed-torque` uses it as its exact model
    // (in the edited scenario it is built on that arm).
    let s = paper(0.3);
    let heavier = TwoLinkArm {
        m2: 1.5 * arm_of(&s).m2,
        ..arm_of(&s)
    };
    let mut edited = s.clone();
    edited.plant.model = ModelSpec::TwoLink(heavier);
    for name in s.controller_names() {
        let on_body = sim::run_on_body(&s, &name, Wrapped(heavier)).unwrap();
        assert_eq!(on_body, sim::run(&edited, &name).unwrap(), "{name}");
        assert_ne!(
            on_body.trace,
            sim::run(&s, &name).unwrap().trace,
            "{name}: the body is used"
        );
    }
}

#[test]
fn run_on_body_with_a_chain_is_run_of_the_chain_scenario() {
    let mut s = paper(0.1);
    s.plant.model = ModelSpec::Chain(SerialChain::paper_arm());
    for name in ["pd", "computed-torque", "tfcmac"] {
        assert_eq!(
            sim::run_on_body(&s, name, SerialChain::paper_arm()).unwrap(),
            sim::run(&s, name).unwrap(),
            "{name}"
        );
    }
}

#[test]
fn run_on_body_rejects_bad_input_with_typed_errors() {
    let s = paper(0.1);
    let arm = arm_of(&s);
    let err = sim::run_on_body(&s, "pd", Pendulum).unwrap_err();
    match &err {
        SimError::InvalidScenario { key, reason } => {
            assert_eq!(key, "plant.model");
            assert!(
                reason.contains("1 joints") && reason.contains("scenario 2"),
                "{reason}"
            );
        }
        other => panic!("expected InvalidScenario, got {other:?}"),
    }
    assert_eq!(err.exit_code(), 2);
    assert!(matches!(
        sim::run_on_body(&s, "lqr", arm),
        Err(SimError::UnknownController { .. })
    ));
    let mut bad = s.clone();
    bad.sample_time = -1.0;
    assert!(matches!(
        sim::run_on_body(&bad, "pd", arm),
        Err(SimError::InvalidScenario { .. })
    ));
}

/// The paper's scenario (0.5 s) with absurd consequent learning rates
/// `(controller, rate)`, which make those controllers fail: `1e12` diverges
/// (a non-finite plant acceleration), `1e30` makes the TFCMAC's gradient
/// non-finite (a controller error).
fn diverging(rates: &[(&str, f64)]) -> Scenario {
    let mut s = paper(0.5);
    for c in &mut s.controllers {
        if let Some(&(_, rate)) = rates.iter().find(|(n, _)| *n == c.name) {
            c.rates.as_mut().unwrap().consequents = rate;
            c.options.width_floor = None;
        }
    }
    s
}

#[test]
fn compare_each_reports_every_controller_past_a_diverging_one() {
    let s = diverging(&[("rbf", 1e12)]);
    let each = sim::compare_each(&s).unwrap();
    let names: Vec<&str> = each.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        names,
        ["pd", "computed-torque", "rbf", "cmac", "rcmac", "tfcmac"]
    );
    for (name, r) in &each {
        if name == "rbf" {
            let e = r.as_ref().unwrap_err();
            assert_eq!(e.exit_code(), 3);
        } else {
            // The runs after the diverging one happened, and are `run`'s.
            assert_eq!(r.as_ref().unwrap(), &sim::run(&s, name).unwrap(), "{name}");
        }
    }
}

#[test]
fn compare_is_every_output_or_the_first_failure_in_file_order() {
    let s = paper(0.2);
    let outs = sim::compare(&s).unwrap();
    let each: Vec<sim::RunOutput> = sim::compare_each(&s)
        .unwrap()
        .into_iter()
        .map(|(_, r)| r.unwrap())
        .collect();
    assert_eq!(outs, each);

    // Two fail, differently: `compare` reports the first in file order,
    // the same error as `run` of that controller; with the file order
    // swapped, the other one.
    let s = diverging(&[("rbf", 1e12), ("tfcmac", 1e30)]);
    let rbf = sim::run(&s, "rbf").unwrap_err().to_string();
    let tfcmac = sim::run(&s, "tfcmac").unwrap_err().to_string();
    assert_ne!(rbf, tfcmac, "the two failures must differ for this check");
    assert_eq!(sim::compare(&s).unwrap_err().to_string(), rbf);
    let mut swapped = s.clone();
    let (r, t) = (
        swapped
            .controllers
            .iter()
            .position(|c| c.name == "rbf")
            .unwrap(),
        swapped
            .controllers
            .iter()
            .position(|c| c.name == "tfcmac")
            .unwrap(),
    );
    swapped.controllers.swap(r, t);
    assert_eq!(sim::compare(&swapped).unwrap_err().to_string(), tfcmac);
    // Every entry of `compare_each` is still there, in the swapped order.
    let each = sim::compare_each(&swapped).unwrap();
    assert_eq!(each[r].0, "tfcmac");
    assert_eq!(each[t].0, "rbf");
    assert_eq!(each.iter().filter(|(_, r)| r.is_err()).count(), 2);
}

#[test]
fn compare_each_refuses_an_invalid_scenario_before_running() {
    let mut s = paper(0.2);
    s.duration = f64::NAN;
    assert!(matches!(
        sim::compare_each(&s),
        Err(SimError::InvalidScenario { .. })
    ));
    assert!(matches!(
        sim::compare(&s),
        Err(SimError::InvalidScenario { .. })
    ));
}
