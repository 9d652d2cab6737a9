//! The build layer: from a checked [`Scenario`] to runs.
//!
//! [`Experiment`] is the one construction of a run: the plant (with the
//! `[faults]` table's payload change and disturbance events), the
//! controller (built by [`crate::spec::ControllerSpec::build`], on the
//! mismatched model when `faults.controller_model` says so), the
//! reference, the loop configuration and the fault hooks. Nominal runs,
//! faulted runs, comparisons, sweeps, `xtask` and the `sim` command all go
//! through [`Experiment::run`]; [`sweep`] is the one sweep entry point.

mod sweep;

pub(crate) use sweep::one_field;
pub use sweep::{
    ControllerStats, FailedSample, Record, Shard, SweepOptions, SweepSummary, controllers,
    job_count, summarize, sweep,
};

use adaptive_control::Controller;
use rayon::prelude::*;
use robot_dynamics::{FrictionModel, RigidBody, TwoLinkArm};
use serde::{Deserialize, Serialize};

use crate::SimError;
use crate::engine::{
    Failure, FailureKind, FaultedDisturbance, LoopConfig, LoopFaults, Metrics, Plant, Trace,
    simulate_faulted,
};
use crate::spec::{ControllerKind, FaultSpec, ModelSpec, Scenario};

/// A completed run: every sample recorded, and its metrics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunOutput {
    /// Controller name.
    pub controller: String,
    /// Everything recorded at the controller samples.
    pub trace: Trace,
    /// The summary.
    pub metrics: Metrics,
}

/// A run as it ended: the trace up to where it ended, and why it ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Run {
    /// Controller name.
    pub controller: String,
    /// The trace (complete, or up to the last good sample).
    pub trace: Trace,
    /// Metrics of the trace (`None` when fewer than two samples were kept).
    pub metrics: Option<Metrics>,
    /// Why the run stopped early; `None` for a complete run.
    pub failure: Option<Failure>,
    /// Per joint, the number of samples at which `faults.torque_limit`
    /// clipped the commanded torque (zeros without a limit).
    pub saturated_samples: Vec<usize>,
}

impl Run {
    /// The completed run, or [`SimError::Stopped`] with the diagnosis when
    /// it stopped early (or kept fewer than two samples).
    pub fn completed(self) -> Result<RunOutput, SimError> {
        match (self.failure, self.metrics) {
            (None, Some(metrics)) => Ok(RunOutput {
                controller: self.controller,
                trace: self.trace,
                metrics,
            }),
            (failure, _) => Err(SimError::Stopped(Box::new(failure.unwrap_or_else(|| {
                Failure {
                    kind: FailureKind::RunError {
                        message: "fewer than two samples".to_owned(),
                    },
                    t: 0.0,
                    signal: "run".to_owned(),
                    index: 0,
                    value: f64::NAN,
                    last_finite: Vec::new(),
                    samples_kept: self.trace.len(),
                }
            })))),
        }
    }
}

/// Options of [`Experiment::run`].
#[derive(Default)]
pub struct RunOptions<'a> {
    progress: Option<&'a mut dyn FnMut(usize, usize)>,
}

impl std::fmt::Debug for RunOptions<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RunOptions")
            .field("progress", &self.progress.is_some())
            .finish()
    }
}

impl<'a> RunOptions<'a> {
    /// The defaults: no progress callback.
    pub fn new() -> Self {
        Self::default()
    }

    /// Calls `progress(samples_done, samples_total)` every 100 samples and
    /// at the end.
    pub fn progress(mut self, progress: &'a mut dyn FnMut(usize, usize)) -> Self {
        self.progress = Some(progress);
        self
    }
}

/// Where the rigid body of an [`Experiment`] comes from: the scenario's
/// `plant.model` ([`ScenarioModel`]) or a caller's body ([`GivenBody`]).
pub trait BodySource: Sync + private::Sealed {
    #[doc(hidden)]
    fn with_bodies<V: BodiesVisitor>(
        &self,
        model: &ModelSpec,
        faults: &FaultSpec,
        v: V,
    ) -> Result<V::Output, SimError>;
}

mod private {
    pub trait Sealed {}
    impl Sealed for super::ScenarioModel {}
    impl<R> Sealed for super::GivenBody<R> {}
}

/// The body of the scenario's `plant.model` (the default of [`Experiment`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct ScenarioModel;

/// A caller's rigid body in place of the scenario's `plant.model`
/// ([`Experiment::with_body`]).
#[derive(Debug, Clone)]
pub struct GivenBody<R>(R);

/// The rigid bodies of one run: the plant's, the plant's after a payload
/// change, and the one `computed-torque` takes as its model.
#[doc(hidden)]
pub struct Bodies<'b, R> {
    plant: &'b R,
    after: Option<(f64, R)>,
    model: &'b R,
}

#[doc(hidden)]
pub trait BodiesVisitor {
    type Output;
    fn visit<R>(self, bodies: Bodies<'_, R>) -> Self::Output
    where
        R: RigidBody + Clone + Send + Sync + 'static,
        R::Workspace: Send;
}

impl BodySource for ScenarioModel {
    fn with_bodies<V: BodiesVisitor>(
        &self,
        model: &ModelSpec,
        faults: &FaultSpec,
        v: V,
    ) -> Result<V::Output, SimError> {
        match model {
            ModelSpec::TwoLink(arm) => {
                let after = faults.payload.map(|p| {
                    let heavier = TwoLinkArm {
                        m1: arm.m1 * p.m1,
                        m2: arm.m2 * p.m2,
                        ..*arm
                    };
                    (p.at, heavier)
                });
                let scaled = faults.controller_model.map(|s| s.apply(arm));
                Ok(v.visit(Bodies {
                    plant: arm,
                    after,
                    model: scaled.as_ref().unwrap_or(arm),
                }))
            }
            // Model scaling needs a two-link plant (checked when the
            // scenario was made); a chain's payload is a point mass on its
            // last link.
            ModelSpec::Chain(_) | ModelSpec::Urdf(_) => {
                let chain = model.chain().expect("a chain model");
                let after = match faults.payload {
                    Some(p) => Some((p.at, p.loaded(chain)?)),
                    None => None,
                };
                Ok(v.visit(Bodies {
                    plant: chain,
                    after,
                    model: chain,
                }))
            }
        }
    }
}

impl<R> BodySource for GivenBody<R>
where
    R: RigidBody + Clone + Send + Sync + 'static,
    R::Workspace: Send,
{
    fn with_bodies<V: BodiesVisitor>(
        &self,
        _: &ModelSpec,
        _: &FaultSpec,
        v: V,
    ) -> Result<V::Output, SimError> {
        Ok(v.visit(Bodies {
            plant: &self.0,
            after: None,
            model: &self.0,
        }))
    }
}

/// Everything one run is made of, built from a checked [`Scenario`].
///
/// ```
/// # fn main() -> Result<(), sim::SimError> {
/// use sim::{Experiment, RunOptions, Scenario};
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/paper.toml");
/// let scenario = Scenario::load(std::path::Path::new(path))?.edit(|s| s.duration = 0.2)?;
/// let run = Experiment::new(&scenario).run("tfcmac", RunOptions::new())?;
/// assert!(run.failure.is_none());
/// let out = run.completed()?;
/// assert_eq!((out.controller.as_str(), out.trace.len()), ("tfcmac", 201));
/// # Ok(())
/// # }
/// ```
#[derive(Debug, Clone)]
pub struct Experiment<'s, B = ScenarioModel> {
    scenario: &'s Scenario,
    body: B,
}

impl<'s> Experiment<'s> {
    /// The experiment of `scenario` on its own `plant.model`.
    pub fn new(scenario: &'s Scenario) -> Self {
        Self {
            scenario,
            body: ScenarioModel,
        }
    }

    /// The same experiment on the rigid body `body` instead of the
    /// scenario's `plant.model`; everything else (friction, disturbance,
    /// reference, initial state, timing, controllers, metrics, the
    /// loop-level faults) comes from the scenario. `computed-torque` uses
    /// `body` (with the scenario's friction) as its exact model. `body` may
    /// be any [`RigidBody`], for instance a deliberately wrong model.
    ///
    /// # Errors
    ///
    /// [`SimError::InvalidScenario`] at `plant.model` when `body` does not
    /// have the scenario's number of joints, and at `faults.payload` or
    /// `faults.controller_model` when the scenario changes the two-link
    /// model (those need the scenario's own body).
    pub fn with_body<R>(self, body: R) -> Result<Experiment<'s, GivenBody<R>>, SimError>
    where
        R: RigidBody + Clone + Send + Sync + 'static,
        R::Workspace: Send,
    {
        let n = self.scenario.dof();
        if body.dof() != n {
            return Err(SimError::invalid(
                "plant.model",
                format!(
                    "the given rigid body has {} joints, the scenario {n}",
                    body.dof()
                ),
            ));
        }
        if let Some(f) = &self.scenario.faults {
            for (key, set) in [
                ("faults.payload", f.payload.is_some()),
                ("faults.controller_model", f.controller_model.is_some()),
            ] {
                if set {
                    return Err(SimError::invalid(
                        key,
                        "changes the scenario's own model: not available with a given body",
                    ));
                }
            }
        }
        Ok(Experiment {
            scenario: self.scenario,
            body: GivenBody(body),
        })
    }
}

impl<B: BodySource> Experiment<'_, B> {
    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        self.scenario
    }

    /// Runs the controller called `controller` under the scenario's
    /// `[faults]` (none: the nominal run), failing safe: anything that goes
    /// wrong during the run (non-finite state or torque, controller or
    /// integrator error, `faults.error_bound`) ends it with a
    /// [`Failure`] in [`Run::failure`] and the trace up to the last good
    /// sample.
    ///
    /// # Errors
    ///
    /// [`SimError::UnknownController`] for a name the scenario does not have.
    pub fn run(&self, controller: &str, opts: RunOptions<'_>) -> Result<Run, SimError> {
        let scn = self.scenario;
        let index = self.index_of(controller)?;
        let mut none = |_: usize, _: usize| {};
        let progress = match opts.progress {
            Some(p) => p,
            None => &mut none,
        };
        let faults = scn.faults.clone().unwrap_or_default();
        self.body.with_bodies(
            &scn.plant.model,
            &faults,
            RunOne {
                scn,
                index,
                faults: &faults,
                progress,
            },
        )?
    }

    /// The controller called `name`, built exactly as [`Experiment::run`]
    /// builds it (for `computed-torque`: on this experiment's model, with
    /// `faults.controller_model` and `faults.controller_friction` applied),
    /// for use in a loop of your own: on a real robot, or on another
    /// simulator.
    ///
    /// ```
    /// # fn main() -> Result<(), sim::SimError> {
    /// use adaptive_control::{Measurement, ReferenceSample};
    /// use sim::{Experiment, Scenario};
    /// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/paper.toml");
    /// let scenario = Scenario::load(std::path::Path::new(path))?;
    /// let mut ratfc = Experiment::new(&scenario).controller("tfcmac")?;
    /// let mut tau = [0.0; 2];
    /// ratfc
    ///     .update(
    ///         0.0,
    ///         scenario.sample_time,
    ///         Measurement { q: &[0.09, -0.09], dq: &[0.0, 0.0] },
    ///         ReferenceSample { q: &[0.0, 0.0], dq: &[0.1, 0.1], ddq: &[0.0, 0.0] },
    ///         &mut tau,
    ///     )
    ///     .expect("finite inputs give a finite torque");
    /// assert!(tau.iter().all(|t| t.is_finite()));
    /// # Ok(())
    /// # }
    /// ```
    ///
    /// # Errors
    ///
    /// [`SimError::UnknownController`] for a name the scenario does not have.
    pub fn controller(&self, name: &str) -> Result<Box<dyn Controller + Send>, SimError> {
        let scn = self.scenario;
        let index = self.index_of(name)?;
        let faults = scn.faults.clone().unwrap_or_default();
        self.body.with_bodies(
            &scn.plant.model,
            &faults,
            BuildOne {
                scn,
                index,
                faults: &faults,
            },
        )?
    }

    fn index_of(&self, controller: &str) -> Result<usize, SimError> {
        let scn = self.scenario;
        let spec = scn.controller(controller)?;
        Ok(scn
            .controllers
            .iter()
            .position(|c| c.name == spec.name)
            .expect("found by name"))
    }

    /// Runs every controller of the scenario ([`Experiment::run`], in
    /// parallel; each run is deterministic on its own) and returns each
    /// outcome with its name, in file order.
    pub fn run_all(&self) -> Vec<(String, Result<Run, SimError>)> {
        self.scenario
            .controller_names()
            .into_par_iter()
            .map(|name: String| {
                let r = self.run(&name, RunOptions::new());
                (name, r)
            })
            .collect()
    }
}

/// Builds controller `index` of `scn` on the bodies of the run: the one
/// place where a run's controller is made.
struct BuildOne<'a> {
    scn: &'a Scenario,
    index: usize,
    faults: &'a FaultSpec,
}

impl BodiesVisitor for BuildOne<'_> {
    type Output = Result<Box<dyn Controller + Send>, SimError>;

    fn visit<R>(self, bodies: Bodies<'_, R>) -> Self::Output
    where
        R: RigidBody + Clone + Send + Sync + 'static,
        R::Workspace: Send,
    {
        let spec = &self.scn.controllers[self.index];
        let n = self.scn.dof();
        let friction = &self.scn.plant.friction;
        if spec.kind == ControllerKind::ComputedTorque {
            let model_friction: &FrictionModel =
                self.faults.controller_friction.as_ref().unwrap_or(friction);
            spec.build(self.index, n, bodies.model, model_friction)
        } else {
            spec.build(self.index, n, bodies.plant, friction)
        }
    }
}

struct RunOne<'a, 'p> {
    scn: &'a Scenario,
    index: usize,
    faults: &'a FaultSpec,
    progress: &'p mut dyn FnMut(usize, usize),
}

impl BodiesVisitor for RunOne<'_, '_> {
    type Output = Result<Run, SimError>;

    fn visit<R>(self, bodies: Bodies<'_, R>) -> Self::Output
    where
        R: RigidBody + Clone + Send + Sync + 'static,
        R::Workspace: Send,
    {
        let scn = self.scn;
        let spec = &scn.controllers[self.index];
        let friction = &scn.plant.friction;
        let mut c = BuildOne {
            scn,
            index: self.index,
            faults: self.faults,
        }
        .visit(Bodies {
            plant: bodies.plant,
            after: None,
            model: bodies.model,
        })?;
        let cfg = LoopConfig {
            duration: scn.duration,
            sample_time: scn.sample_time,
            integrator: scn.integrator,
            q0: scn.initial_state.q.clone(),
            dq0: scn.initial_state.dq.clone(),
            lambda: spec.gains.lambda.clone(),
        };
        let plant = Plant {
            body: bodies.plant.clone(),
            friction: friction.clone(),
            disturbance: FaultedDisturbance {
                base: scn.plant.disturbance.clone(),
                events: self.faults.disturbances.clone(),
            },
        };
        let after = bodies.after.map(|(t, body)| {
            (
                t,
                Plant {
                    body,
                    friction: plant.friction.clone(),
                    disturbance: plant.disturbance.clone(),
                },
            )
        });
        let loop_faults: LoopFaults = self.faults.loop_faults();
        let (trace, failure, saturated_samples) = simulate_faulted(
            &plant,
            after.as_ref().map(|(t, p)| (*t, p)),
            c.as_mut(),
            scn.reference.trajectory(),
            &cfg,
            &loop_faults,
            self.progress,
        );
        let metrics = (trace.len() >= 2).then(|| Metrics::from_trace(&trace, &scn.metrics));
        Ok(Run {
            controller: spec.name.clone(),
            trace,
            metrics,
            failure,
            saturated_samples,
        })
    }
}
