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
            // Guard until `fcmac` bounds it itself: a huge diagonal count
            // overflows `count · n_inputs` inside `Rbf::from_spec`.
            if let ApproximatorSpec::Rbf(s) = approx
                && let fcmac::RbfCentres::Diagonal { count } = s.centres
                && count > fcmac::MAX_GRID_CENTRES
            {
                return Err(SimError::invalid(
                    format!("{akey}.centres.count"),
                    format!(
                        "at most {} centres (the grid limit), got {count}",
                        fcmac::MAX_GRID_CENTRES
                    ),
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

/// Builds the plant on `body` and controller `i`, and simulates.
fn simulate_body<R: RigidBody + Clone + Send + 'static>(
    scenario: &Scenario,
    i: usize,
    body: &R,
    cfg: &LoopConfig,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Trace, SimError>
where
    R::Workspace: Send,
{
    let ReferenceSpec::Sine(reference) = &scenario.reference;
    let plant = Plant {
        body: body.clone(),
        friction: scenario.plant.friction.clone(),
        disturbance: scenario.plant.disturbance.clone(),
    };
    let mut c = build_controller(scenario, i, body, &scenario.plant.friction)?;
    simulate(&plant, c.as_mut(), reference, cfg, progress)
}

/// Runs the controller called `controller` on the scenario.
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
    let spec = scenario.controller(controller)?;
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
    let trace = match &scenario.plant.model {
        ModelSpec::TwoLink(arm) => simulate_body(scenario, i, arm, &cfg, progress)?,
        ModelSpec::Chain(chain) => simulate_body(scenario, i, chain, &cfg, progress)?,
    };
    let metrics = Metrics::from_trace(&trace, &scenario.metrics);
    Ok(RunOutput {
        controller: spec.name.clone(),
        trace,
        metrics,
    })
}

/// Runs every controller of the scenario (in parallel; each run is
/// deterministic on its own), in file order.
pub fn compare(scenario: &Scenario) -> Result<Vec<RunOutput>, SimError> {
    scenario.validate()?;
    scenario
        .controller_names()
        .par_iter()
        .map(|name| run(scenario, name))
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
