//! The one run entry point, `Experiment::run`, with its variations:
//! `Experiment::with_body` (a scenario's controller on a caller-given rigid
//! body) and `Experiment::run_all` (every controller, every outcome).
//! Checked against the plain run of scenarios that carry the same body, not
//! against recorded numbers.

use nalgebra::DMatrix;
use robot_dynamics::{Coriolis, DynamicsError, Gravity, Inertia, Model, SerialChain, TwoLinkArm};
use sim::spec::ModelSpec;
use sim::{ErrorKind, Experiment, RunOptions, RunOutput, Scenario, ScenarioSpec, SimError};

fn paper_spec(duration: f64) -> ScenarioSpec {
    let mut s = Scenario::load(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper.toml"),
    )
    .unwrap()
    .into_spec();
    s.duration = duration;
    s
}

fn paper(duration: f64) -> Scenario {
    Scenario::new(paper_spec(duration)).unwrap()
}

fn arm_of(s: &Scenario) -> TwoLinkArm {
    *s.plant
        .model
        .two_link()
        .expect("the paper's plant is the two-link arm")
}

/// The completed run of `name` (a run that stopped is an error).
fn run(s: &Scenario, name: &str) -> Result<RunOutput, SimError> {
    Experiment::new(s)
        .run(name, RunOptions::new())
        .and_then(sim::Run::completed)
}

/// The completed run of `name` on `body`.
fn run_on_body<R>(s: &Scenario, name: &str, body: R) -> Result<RunOutput, SimError>
where
    R: robot_dynamics::RigidBody + Clone + Send + Sync + 'static,
    R::Workspace: Send,
{
    Experiment::new(s)
        .with_body(body)?
        .run(name, RunOptions::new())
        .and_then(sim::Run::completed)
}

/// Every controller's completed run, in file order.
fn run_all(s: &Scenario) -> Vec<(String, Result<RunOutput, SimError>)> {
    Experiment::new(s)
        .run_all()
        .into_iter()
        .map(|(n, r)| (n, r.and_then(sim::Run::completed)))
        .collect()
}

/// Every output, or the first failure in file order.
fn first_failure(s: &Scenario) -> Result<Vec<RunOutput>, SimError> {
    run_all(s).into_iter().map(|(_, r)| r).collect()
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
fn with_body_of_the_scenarios_own_body_is_run_bit_for_bit() {
    let s = paper(0.3);
    let arm = arm_of(&s);
    let names = s.controller_names();
    assert_eq!(names.len(), 6);
    for name in &names {
        let expected = run(&s, name).unwrap();
        assert_eq!(run_on_body(&s, name, arm).unwrap(), expected, "{name}");
        // Another type with the same dynamics: the same bits.
        assert_eq!(
            run_on_body(&s, name, Wrapped(arm)).unwrap(),
            expected,
            "{name} (wrapped)"
        );
    }
}

#[test]
fn with_body_is_run_on_the_scenario_that_carries_the_body() {
    // A heavier second link given to `with_body` equals the run of the
    // scenario whose plant is that arm, for every controller: so the plant
    // is the given body, and `computed-torque` uses it as its exact model
    // (in the edited scenario it is built on that arm).
    let s = paper(0.3);
    let heavier = TwoLinkArm {
        m2: 1.5 * arm_of(&s).m2,
        ..arm_of(&s)
    };
    let edited = s
        .edit(|e| e.plant.model = ModelSpec::TwoLink(heavier))
        .unwrap();
    for name in s.controller_names() {
        let on_body = run_on_body(&s, &name, Wrapped(heavier)).unwrap();
        assert_eq!(on_body, run(&edited, &name).unwrap(), "{name}");
        assert_ne!(
            on_body.trace,
            run(&s, &name).unwrap().trace,
            "{name}: the body is used"
        );
    }
}

#[test]
fn with_body_of_a_chain_is_run_of_the_chain_scenario() {
    let mut spec = paper_spec(0.1);
    spec.plant.model = ModelSpec::Chain(SerialChain::paper_arm());
    let s = Scenario::new(spec).unwrap();
    for name in ["pd", "computed-torque", "tfcmac"] {
        assert_eq!(
            run_on_body(&s, name, SerialChain::paper_arm()).unwrap(),
            run(&s, name).unwrap(),
            "{name}"
        );
    }
}

#[test]
fn with_body_rejects_bad_input_with_typed_errors() {
    let s = paper(0.1);
    let arm = arm_of(&s);
    let err = run_on_body(&s, "pd", Pendulum).unwrap_err();
    match &err {
        SimError::InvalidScenario { key, reason, .. } => {
            assert_eq!(key, "plant.model");
            assert!(
                reason.contains("1 joints") && reason.contains("scenario 2"),
                "{reason}"
            );
        }
        other => panic!("expected InvalidScenario, got {other:?}"),
    }
    assert_eq!(err.kind(), ErrorKind::BadInput);
    assert!(matches!(
        run_on_body(&s, "lqr", arm),
        Err(SimError::UnknownController { .. })
    ));
    // A bad value cannot reach a run: the scenario is refused when made.
    let mut bad = s.spec().clone();
    bad.sample_time = -1.0;
    assert!(matches!(
        Scenario::new(bad),
        Err(SimError::InvalidScenario { .. })
    ));
    // The payload change and model scaling change the scenario's own model.
    let faults = s
        .edit(|e| {
            e.faults = Some(sim::spec::FaultSpec {
                payload: Some(sim::spec::PayloadChange {
                    at: 0.05,
                    m1: 1.0,
                    m2: 2.0,
                    mass: 0.0,
                    com: [0.0; 3],
                }),
                ..Default::default()
            });
        })
        .unwrap();
    match Experiment::new(&faults).with_body(arm).unwrap_err() {
        SimError::InvalidScenario { key, .. } => assert_eq!(key, "faults.payload"),
        other => panic!("expected InvalidScenario, got {other:?}"),
    }
}

/// The paper's scenario (0.5 s) with absurd consequent learning rates
/// `(controller, rate)`, which make those controllers fail: `1e12` diverges
/// (a non-finite plant acceleration), `1e30` makes the TFCMAC's gradient
/// non-finite (a controller error).
fn diverging_spec(rates: &[(&str, f64)]) -> ScenarioSpec {
    let mut s = paper_spec(0.5);
    for c in &mut s.controllers {
        if let Some(&(_, rate)) = rates.iter().find(|(n, _)| *n == c.name) {
            c.rates.as_mut().unwrap().consequents = rate;
            c.options.width_floor = None;
        }
    }
    s
}

fn diverging(rates: &[(&str, f64)]) -> Scenario {
    Scenario::new(diverging_spec(rates)).unwrap()
}

#[test]
fn run_all_reports_every_controller_past_a_diverging_one() {
    let s = diverging(&[("rbf", 1e12)]);
    let each = run_all(&s);
    let names: Vec<&str> = each.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        names,
        ["pd", "computed-torque", "rbf", "cmac", "rcmac", "tfcmac"]
    );
    for (name, r) in &each {
        if name == "rbf" {
            let e = r.as_ref().unwrap_err();
            assert_eq!(e.kind(), ErrorKind::RunFailed);
        } else {
            // The runs after the diverging one happened, and are `run`'s.
            assert_eq!(r.as_ref().unwrap(), &run(&s, name).unwrap(), "{name}");
        }
    }
}

#[test]
fn run_all_is_every_output_and_each_failure_in_file_order() {
    let s = paper(0.2);
    let outs = first_failure(&s).unwrap();
    let each: Vec<RunOutput> = s
        .controller_names()
        .iter()
        .map(|n| run(&s, n).unwrap())
        .collect();
    assert_eq!(outs, each);

    // Two fail, differently: the first in file order is the same error as
    // `run` of that controller; with the file order swapped, the other one.
    let s = diverging(&[("rbf", 1e12), ("tfcmac", 1e30)]);
    let rbf = run(&s, "rbf").unwrap_err().to_string();
    let tfcmac = run(&s, "tfcmac").unwrap_err().to_string();
    assert_ne!(rbf, tfcmac, "the two failures must differ for this check");
    assert_eq!(first_failure(&s).unwrap_err().to_string(), rbf);
    let mut swapped = diverging_spec(&[("rbf", 1e12), ("tfcmac", 1e30)]);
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
    let swapped = Scenario::new(swapped).unwrap();
    assert_eq!(first_failure(&swapped).unwrap_err().to_string(), tfcmac);
    // Every entry is still there, in the swapped order.
    let each = run_all(&swapped);
    assert_eq!(each[r].0, "tfcmac");
    assert_eq!(each[t].0, "rbf");
    assert_eq!(each.iter().filter(|(_, r)| r.is_err()).count(), 2);
}

#[test]
fn an_invalid_scenario_is_refused_before_anything_runs() {
    let mut s = paper_spec(0.2);
    s.duration = f64::NAN;
    assert!(matches!(
        Scenario::new(s),
        Err(SimError::InvalidScenario { .. })
    ));
}
