//! From a [`Scenario`] to runs: building the plant, reference and
//! controllers, running them, and the metrics.

use adaptive_control::{ComputedTorque, Controller, InputVector, NeuralController, Pd};
use fcmac::{Approximator, Cmac, Rbf, RecurrentCmac, Tfcmac};
use rayon::prelude::*;
use robot_dynamics::{FrictionModel, RigidBody};
use serde::{Deserialize, Serialize};

use crate::closed_loop::{LoopConfig, simulate};
use crate::metrics::Metrics;
use crate::plant::Plant;
use crate::scenario::{
    ApproximatorSpec, ControllerKind, ModelSpec, ReferenceSpec, Scenario, approximator_key,
    control_key,
};
use crate::{SimError, Trace};

/// The result of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunOutput {
    /// Controller name.
    pub controller: String,
    /// Everything recorded at the controller samples.
    pub trace: Trace,
    /// The summary.
    pub metrics: Metrics,
}

fn neural<A: Approximator + Send + 'static>(
    approx: A,
    input: InputVector,
    spec: &crate::scenario::ControllerSpec,
    key: &str,
) -> Result<Box<dyn Controller + Send>, SimError> {
    let rates = spec.rates.clone().ok_or_else(|| {
        SimError::invalid(format!("{key}.rates"), "required for kind = \"neural\"")
    })?;
    rates
        .validate(approx.n_rules())
        .map_err(|e| control_key(key, e))?;
    let c = NeuralController::new(
        approx,
        input,
        spec.gains.clone(),
        rates,
        spec.options.clone(),
    )
    .map_err(|e| control_key(key, e))?;
    Ok(Box::new(c))
}

/// Builds controller `i` of the scenario for a plant with rigid body `body`
/// and friction `friction` (used by `computed-torque` as its exact model).
pub(crate) fn build_controller<R: RigidBody + Clone + Send + 'static>(
    scn: &Scenario,
    i: usize,
    body: &R,
    friction: &FrictionModel,
) -> Result<Box<dyn Controller + Send>, SimError>
where
    R::Workspace: Send,
{
    let spec = &scn.controllers[i];
    let key = format!("controllers[{i}]");
    let n = scn.dof();
    spec.gains
        .validate()
        .map_err(|e| control_key(&format!("{key}.gains"), e))?;
    if spec.gains.dof() != n {
        return Err(SimError::invalid(
            format!("{key}.gains.kv"),
            format!(
                "needs {n} entries (one per joint), got {}",
                spec.gains.dof()
            ),
        ));
    }
    spec.options
        .validate(n)
        .map_err(|e| control_key(&format!("{key}.options"), e))?;
    let only_neural = |what: &str, present: bool| {
        if present {
            Err(SimError::invalid(
                format!("{key}.{what}"),
                format!(
                    "only allowed with kind = \"neural\" (this is {:?})",
                    spec.kind
                ),
            ))
        } else {
            Ok(())
        }
    };
    match spec.kind {
        ControllerKind::Pd | ControllerKind::ComputedTorque => {
            only_neural("input", spec.input.is_some())?;
            only_neural("rates", spec.rates.is_some())?;
            only_neural("approximator", spec.approximator.is_some())?;
        }
        ControllerKind::Neural => {}
    }
    Ok(match spec.kind {
        ControllerKind::Pd => {
            Box::new(Pd::new(spec.gains.clone()).map_err(|e| control_key(&key, e))?)
        }
        ControllerKind::ComputedTorque => Box::new(
            ComputedTorque::new(body.clone(), friction.clone(), spec.gains.clone())
                .and_then(|c| c.with_robust(spec.options.robust))
                .map_err(|e| control_key(&key, e))?,
        ),
        ControllerKind::Neural => {
            let input = spec.input.unwrap_or_default();
            let akey = format!("{key}.approximator");
            let approx = spec
                .approximator
                .as_ref()
                .ok_or_else(|| SimError::invalid(akey.clone(), "required for kind = \"neural\""))?;
            let want_in = input.len(n);
            let (n_in, n_out) = match approx {
                ApproximatorSpec::Tfcmac(s) => (s.ranges.len(), s.n_outputs),
                ApproximatorSpec::Cmac(s) => (s.ranges.len(), s.n_outputs),
                ApproximatorSpec::Rcmac(s) => (s.ranges.len(), s.n_outputs),
                ApproximatorSpec::Rbf(s) => (s.ranges.len(), s.n_outputs),
            };
            let sub = match approx {
                ApproximatorSpec::Tfcmac(_) => "tfcmac",
                ApproximatorSpec::Cmac(_) => "cmac",
                ApproximatorSpec::Rcmac(_) => "rcmac",
                ApproximatorSpec::Rbf(_) => "rbf",
            };
            let akey = format!("{akey}.{sub}");
            if n_in != want_in {
                return Err(SimError::invalid(
                    format!("{akey}.ranges"),
                    format!(
                        "the input {input:?} has {want_in} entries for {n} joints, but {n_in} ranges are given"
                    ),
                ));
            }
            if n_out != n {
                return Err(SimError::invalid(
                    format!("{akey}.n_outputs"),
                    format!("must equal the number of joints {n}, got {n_out}"),
                ));
            }
            match approx {
                ApproximatorSpec::Tfcmac(s) => neural(
                    Tfcmac::from_spec(s).map_err(|e| approximator_key(&akey, e))?,
                    input,
                    spec,
                    &key,
                )?,
                ApproximatorSpec::Cmac(s) => neural(
                    Cmac::from_spec(s).map_err(|e| approximator_key(&akey, e))?,
                    input,
                    spec,
                    &key,
                )?,
                ApproximatorSpec::Rcmac(s) => neural(
                    RecurrentCmac::from_spec(s).map_err(|e| approximator_key(&akey, e))?,
                    input,
                    spec,
                    &key,
                )?,
                ApproximatorSpec::Rbf(s) => neural(
                    Rbf::from_spec(s).map_err(|e| approximator_key(&akey, e))?,
                    input,
                    spec,
                    &key,
                )?,
            }
        }
    })
}

/// Builds controller `i` once, to run every constructor check.
pub(crate) fn check_controller(scn: &Scenario, i: usize) -> Result<(), SimError> {
    match &scn.plant.model {
        ModelSpec::TwoLink(arm) => build_controller(scn, i, arm, &scn.plant.friction).map(|_| ()),
        ModelSpec::Chain(chain) => build_controller(scn, i, chain, &scn.plant.friction).map(|_| ()),
    }
}

/// Runs the controller called `controller` of `scenario` (nominal: the
/// `[faults]` table is not applied; [`crate::run_robust`] applies it).
///
/// ```
/// # fn main() -> Result<(), sim::SimError> {
/// let mut scenario = sim::Scenario::load(std::path::Path::new(concat!(
///     env!("CARGO_MANIFEST_DIR"),
///     "/scenarios/paper.toml"
/// )))?;
/// scenario.duration = 0.2;
/// let out = sim::run(&scenario, "pd")?;
/// assert_eq!((out.controller.as_str(), out.trace.len()), ("pd", 201));
/// # Ok(())
/// # }
/// ```
pub fn run(scenario: &Scenario, controller: &str) -> Result<RunOutput, SimError> {
    run_with_progress(scenario, controller, &mut |_, _| {})
}

/// [`run`] with a progress callback `progress(samples_done, samples_total)`.
pub fn run_with_progress(
    scenario: &Scenario,
    controller: &str,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<RunOutput, SimError> {
    scenario.validate()?;
    run_own_body(scenario, controller, progress)
}

/// Runs the controller called `controller` of `scenario` on the rigid body
/// `body` instead of the scenario's `plant.model`.
///
/// Everything else comes from the scenario, exactly as in [`run`]: the
/// friction and disturbance of the plant, the reference, the initial state,
/// the duration, sample time and integrator, the controller and the
/// metrics. The `computed-torque` controller uses `body` (with the
/// scenario's friction) as its exact model, so it stays the "model known"
/// upper bracket on the given plant. The `[faults]` table is not applied (as
/// in [`run`]). The controller is built by the same code as in [`run`]:
/// with the scenario's own body this *is* [`run`], bit for bit.
///
/// `body` may be any [`RigidBody`], for instance a model that is not in
/// `robot-dynamics` (a deliberately wrong one, to measure what a modelling
/// error does). The bounds are those of the shared controller
/// construction: `Clone` (computed torque keeps its own copy of the model)
/// and `Send + 'static` (the controller is a `Box<dyn Controller + Send>`).
///
/// # Errors
///
/// Everything [`run`] reports (an invalid scenario, an unknown controller,
/// a failed run), and [`SimError::InvalidScenario`] with key `plant.model`
/// when `body` does not have the scenario's number of joints.
///
/// ```
/// # fn main() -> Result<(), sim::SimError> {
/// use robot_dynamics::TwoLinkArm;
/// use sim::scenario::ModelSpec;
///
/// let mut scenario = sim::Scenario::load(std::path::Path::new(concat!(
///     env!("CARGO_MANIFEST_DIR"),
///     "/scenarios/paper.toml"
/// )))?;
/// scenario.duration = 0.2;
/// let ModelSpec::TwoLink(arm) = scenario.plant.model.clone() else {
///     panic!("the paper's plant is the two-link arm");
/// };
/// // The scenario's own arm: `sim::run` exactly.
/// let own = sim::run_on_body(&scenario, "tfcmac", arm)?;
/// assert_eq!(own, sim::run(&scenario, "tfcmac")?);
/// // A heavier second link changes the run (and computed torque's model).
/// let heavier = TwoLinkArm { m2: 1.5 * arm.m2, ..arm };
/// let other = sim::run_on_body(&scenario, "tfcmac", heavier)?;
/// assert_ne!(other.trace, own.trace);
/// # Ok(())
/// # }
/// ```
pub fn run_on_body<R>(scenario: &Scenario, controller: &str, body: R) -> Result<RunOutput, SimError>
where
    R: RigidBody + Clone + Send + 'static,
    R::Workspace: Send,
{
    run_on_body_with_progress(scenario, controller, body, &mut |_, _| {})
}

/// [`run_on_body`] with a progress callback `progress(samples_done,
/// samples_total)`.
pub fn run_on_body_with_progress<R>(
    scenario: &Scenario,
    controller: &str,
    body: R,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<RunOutput, SimError>
where
    R: RigidBody + Clone + Send + 'static,
    R::Workspace: Send,
{
    scenario.validate()?;
    run_validated(scenario, controller, body, progress)
}

/// [`run`] of an already validated scenario, on its own body.
fn run_own_body(
    scenario: &Scenario,
    controller: &str,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<RunOutput, SimError> {
    match &scenario.plant.model {
        ModelSpec::TwoLink(arm) => run_validated(scenario, controller, *arm, progress),
        ModelSpec::Chain(chain) => run_validated(scenario, controller, chain.clone(), progress),
    }
}

/// The one run path: the plant on `body`, controller `controller` built by
/// [`build_controller`] for `body`, simulated and summarised. `scenario`
/// must be validated.
fn run_validated<R>(
    scenario: &Scenario,
    controller: &str,
    body: R,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<RunOutput, SimError>
where
    R: RigidBody + Clone + Send + 'static,
    R::Workspace: Send,
{
    let spec = scenario.controller(controller)?;
    let n = scenario.dof();
    if body.dof() != n {
        return Err(SimError::invalid(
            "plant.model",
            format!(
                "the given rigid body has {} joints, the scenario {n}",
                body.dof()
            ),
        ));
    }
    let i = scenario
        .controllers
        .iter()
        .position(|c| c.name == spec.name)
        .expect("found by name");
    let cfg = LoopConfig {
        duration: scenario.duration,
        sample_time: scenario.sample_time,
        integrator: scenario.integrator,
        q0: scenario.initial_state.q.clone(),
        qd0: scenario.initial_state.qd.clone(),
        lambda: spec.gains.lambda.clone(),
    };
    let ReferenceSpec::Sine(reference) = &scenario.reference;
    let mut c = build_controller(scenario, i, &body, &scenario.plant.friction)?;
    let plant = Plant {
        body,
        friction: scenario.plant.friction.clone(),
        disturbance: scenario.plant.disturbance.clone(),
    };
    let trace = simulate(&plant, c.as_mut(), reference, &cfg, progress)?;
    let metrics = Metrics::from_trace(&trace, &scenario.metrics);
    Ok(RunOutput {
        controller: spec.name.clone(),
        trace,
        metrics,
    })
}

/// The outcome of one controller's run among several ([`compare_each`]):
/// its name, and its output or why it failed.
pub type Outcome = (String, Result<RunOutput, SimError>);

/// Runs every controller of the scenario as [`run`] does (in parallel;
/// each run is deterministic on its own) and returns each outcome, in file
/// order, with the controller's name: a controller that fails (diverges,
/// say) is an `Err` in its entry and does not stop the others.
///
/// # Errors
///
/// The outer error is for a scenario that is not valid (nothing is run).
///
/// ```
/// # fn main() -> Result<(), sim::SimError> {
/// let mut scenario = sim::Scenario::load(std::path::Path::new(concat!(
///     env!("CARGO_MANIFEST_DIR"),
///     "/scenarios/paper.toml"
/// )))?;
/// scenario.duration = 0.1;
/// let each = sim::compare_each(&scenario)?;
/// let names: Vec<&str> = each.iter().map(|(name, _)| name.as_str()).collect();
/// assert_eq!(names, ["pd", "computed-torque", "rbf", "cmac", "rcmac", "tfcmac"]);
/// assert!(each.iter().all(|(_, r)| r.is_ok()));
/// # Ok(())
/// # }
/// ```
pub fn compare_each(scenario: &Scenario) -> Result<Vec<Outcome>, SimError> {
    scenario.validate()?;
    Ok(scenario
        .controller_names()
        .into_par_iter()
        .map(|name| {
            let r = run_own_body(scenario, &name, &mut |_, _| {});
            (name, r)
        })
        .collect())
}

/// Runs every controller of the scenario ([`compare_each`]) and returns the
/// outputs in file order, or the first failure in file order. Every
/// controller is run either way; use [`compare_each`] to see every outcome.
pub fn compare(scenario: &Scenario) -> Result<Vec<RunOutput>, SimError> {
    compare_each(scenario)?
        .into_iter()
        .map(|(_, r)| r)
        .collect()
}

/// The JSON summary of a run: the controller's name and its metrics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Summary {
    /// Controller name.
    pub controller: String,
    /// The metrics.
    pub metrics: Metrics,
}

impl From<&RunOutput> for Summary {
    fn from(o: &RunOutput) -> Self {
        Self {
            controller: o.controller.clone(),
            metrics: o.metrics.clone(),
        }
    }
}

/// Writes `value` as pretty-printed JSON, atomically.
pub fn write_json<T: Serialize + ?Sized>(
    path: &std::path::Path,
    value: &T,
) -> Result<(), SimError> {
    // Serialise first, so that a serialisation error leaves no file at all.
    let text = serde_json::to_string_pretty(value)?;
    crate::write_atomic(path, |w| {
        w.write_all(text.as_bytes())?;
        w.write_all(b"\n")
    })
}

impl RunOutput {
    /// Writes `DIR/NAME.csv` (the trace) and `DIR/NAME.json` (the
    /// [`Summary`]), each atomically; returns both paths.
    pub fn write_files(
        &self,
        dir: &std::path::Path,
    ) -> Result<(std::path::PathBuf, std::path::PathBuf), SimError> {
        let csv = dir.join(format!("{}.csv", self.controller));
        let json = dir.join(format!("{}.json", self.controller));
        self.trace.write_csv(&csv)?;
        write_json(&json, &Summary::from(self))?;
        Ok((csv, json))
    }
}
