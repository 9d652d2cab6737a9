//! Faults, uncertainty and fail-safe runs.
//!
//! A scenario may carry an optional `[faults]` table. Every key is optional;
//! with the table absent (or empty) a run is the nominal one, and
//! [`run_robust`] gives a trace bit-identical to [`crate::run`].
//!
//! | key | meaning | default |
//! |---|---|---|
//! | `faults.payload` | `{ at = t, m1 = s1, m2 = s2 }`: from the first sample `t_k ≥ at` the plant's point masses are `m1·s1`, `m2·s2` (a payload change; `two_link` plants only) | none |
//! | `faults.controller_model` | `{ l1, l2, m1, m2 }` scale factors of the rigid-body model the `computed-torque` controller uses (plant/model mismatch; `two_link` only; each defaults to `1.0`) | exact model |
//! | `faults.controller_friction` | friction model (`robot_dynamics::FrictionModel`) the `computed-torque` controller uses instead of the plant's | the plant's |
//! | `faults.disturbances` | list of `{ start, duration?, torque = [...], frequency? }`: `τ_d += torque·cos(frequency·(t − start))` on `start ≤ t < start + duration` (a step when `frequency = 0`, a burst when `duration` is finite) | none |
//! | `faults.noise` | `{ q_std = [...], qd_std = [...], seed = 0 }`: zero-mean Gaussian noise on the measured `q`, `q̇` (seeded, reproducible) | none |
//! | `faults.delay_samples` | the controller at `t_k` sees the measurement of `t_{k−d}` (of `t_0` while `k < d`) | `0` |
//! | `faults.torque_limit` | per joint `τ_max,j > 0`: the applied torque is `clamp(τ_j, −τ_max,j, τ_max,j)`; saturated samples are counted | none |
//! | `faults.error_bound` | stop the run when `max_j |e_j(t_k)| > bound` (rad) | none |
//!
//! # Fail-safe
//!
//! [`run_robust`] never loses a run to an error in its middle: when the plant
//! state or the torque becomes non-finite, the controller or the integrator
//! fails, or the error leaves `error_bound`, the run stops and returns the
//! trace up to the last good sample together with a [`Failure`] that names
//! the time, the signal, the value and the last finite values of that signal.
//! The trace records the true state (not the noisy, delayed measurement) and
//! the applied (limited) torque.

use adaptive_control::{ComputedTorque, Controller, ReferenceTrajectory};
use robot_dynamics::{Friction, FrictionModel, RigidBody, TwoLinkArm};
use serde::{Deserialize, Serialize};

use crate::closed_loop::{Halt, LoopConfig, SampleHooks, run_loop};
use crate::metrics::Metrics;
use crate::plant::{Disturbance, DisturbanceModel, Plant};
use crate::scenario::{ControllerKind, ModelSpec, ReferenceSpec, Scenario};
use crate::{SimError, Trace};

/// The optional `[faults]` table of a scenario (see the module docs).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultSpec {
    /// Payload change of the plant.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub payload: Option<PayloadChange>,
    /// Scale factors of the model the `computed-torque` controller uses.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller_model: Option<ModelScale>,
    /// Friction model the `computed-torque` controller uses.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller_friction: Option<FrictionModel>,
    /// Extra disturbance steps and bursts.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub disturbances: Vec<DisturbanceEvent>,
    /// Measurement noise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise: Option<NoiseSpec>,
    /// Measurement delay in samples.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub delay_samples: usize,
    /// Actuator torque limits per joint (N·m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub torque_limit: Option<Vec<f64>>,
    /// Stop when `max_j |e_j| > error_bound` (rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error_bound: Option<f64>,
}

fn is_zero(v: &usize) -> bool {
    *v == 0
}

impl FaultSpec {
    /// True when no fault is configured (the run is the nominal one).
    pub fn is_empty(&self) -> bool {
        self == &Self::default()
    }
}

/// A step change of the plant's point masses at time `at`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PayloadChange {
    /// Time of the change (s); applies from the first sample `t_k ≥ at`.
    pub at: f64,
    /// Factor on `m1`. Default `1.0`.
    #[serde(default = "one")]
    pub m1: f64,
    /// Factor on `m2`. Default `1.0`.
    #[serde(default = "one")]
    pub m2: f64,
}

/// Scale factors of a two-link model's parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelScale {
    /// Factor on `l1`. Default `1.0`.
    #[serde(default = "one")]
    pub l1: f64,
    /// Factor on `l2`. Default `1.0`.
    #[serde(default = "one")]
    pub l2: f64,
    /// Factor on `m1`. Default `1.0`.
    #[serde(default = "one")]
    pub m1: f64,
    /// Factor on `m2`. Default `1.0`.
    #[serde(default = "one")]
    pub m2: f64,
}

fn one() -> f64 {
    1.0
}

/// An additive disturbance `torque·cos(frequency·(t − start))` on
/// `start ≤ t < start + duration`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DisturbanceEvent {
    /// Start time (s).
    pub start: f64,
    /// Length (s); absent means until the end of the run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration: Option<f64>,
    /// Amplitude per joint (N·m).
    pub torque: Vec<f64>,
    /// Angular frequency (rad/s); `0` (the default) gives a step.
    #[serde(default)]
    pub frequency: f64,
}

impl DisturbanceEvent {
    /// Adds this event's torque at time `t` into `tau`.
    pub fn add_into(&self, t: f64, tau: &mut [f64]) {
        let end = self.duration.map_or(f64::INFINITY, |d| self.start + d);
        if t >= self.start && t < end {
            let c = (self.frequency * (t - self.start)).cos();
            for (o, a) in tau.iter_mut().zip(&self.torque) {
                *o += a * c;
            }
        }
    }
}

/// Seeded Gaussian measurement noise.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseSpec {
    /// Standard deviation on each `q_j` (rad); empty means none.
    #[serde(default)]
    pub q_std: Vec<f64>,
    /// Standard deviation on each `q̇_j` (rad/s); empty means none.
    #[serde(default)]
    pub qd_std: Vec<f64>,
    /// Seed of the noise generator. Default `0`.
    #[serde(default)]
    pub seed: u64,
}

/// The scenario's disturbance plus the fault events.
#[derive(Debug, Clone, PartialEq)]
pub struct FaultedDisturbance {
    /// The scenario's `plant.disturbance`.
    pub base: DisturbanceModel,
    /// Extra steps and bursts.
    pub events: Vec<DisturbanceEvent>,
}

impl Disturbance for FaultedDisturbance {
    fn torque_into(&self, t: f64, tau: &mut [f64]) {
        self.base.torque_into(t, tau);
        for e in &self.events {
            e.add_into(t, tau);
        }
    }
}

/// SplitMix64: a small, seedable, portable generator (Steele, Lea, Flood
/// 2014); used for noise and for Monte Carlo draws so that results depend
/// only on the seed.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator with state `seed`.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform on `[0, 1)` with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
    /// Standard normal (Box–Muller, one value per call).
    pub fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform(); // (0, 1]
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

/// What stopped a run early.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FailureKind {
    /// A signal became NaN or infinite.
    NonFinite,
    /// `|e_j|` exceeded `faults.error_bound`.
    ErrorBound {
        /// The bound (rad).
        bound: f64,
    },
    /// The controller, plant model or integrator returned an error.
    RunError {
        /// Its message.
        message: String,
    },
}

/// The diagnosis of a run that stopped early.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Failure {
    /// What happened.
    pub kind: FailureKind,
    /// Time at which it was detected (s).
    pub t: f64,
    /// The signal: `q`, `qd`, `tau`, `e` (or `run` for a [`FailureKind::RunError`]).
    pub signal: String,
    /// Joint index (0-based).
    pub index: usize,
    /// The offending value.
    pub value: f64,
    /// The last finite values of `signal` (all joints), at the last good
    /// sample; empty when there was none.
    pub last_finite: Vec<f64>,
    /// Number of samples kept in the trace.
    pub samples_kept: usize,
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.kind {
            FailureKind::NonFinite => write!(
                f,
                "run stopped at t = {} s: `{}`[{}] = {} is not finite",
                self.t, self.signal, self.index, self.value
            )?,
            FailureKind::ErrorBound { bound } => write!(
                f,
                "run stopped at t = {} s: |`{}`[{}]| = {} exceeds error_bound = {bound}",
                self.t,
                self.signal,
                self.index,
                self.value.abs()
            )?,
            FailureKind::RunError { message } => {
                write!(f, "run stopped at t = {} s: {message}", self.t)?;
            }
        }
        write!(
            f,
            "; last finite {} = {:?}; trace kept up to sample {}",
            self.signal,
            self.last_finite,
            self.samples_kept.saturating_sub(1)
        )
    }
}

/// A run under faults: the trace up to where it ended, and why it ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobustRun {
    /// Controller name.
    pub controller: String,
    /// The trace (complete, or up to the failure).
    pub trace: Trace,
    /// Metrics of the trace (`None` when fewer than two samples were kept).
    pub metrics: Option<Metrics>,
    /// Why the run stopped early; `None` for a complete run.
    pub failure: Option<Failure>,
    /// Per joint, the number of samples at which the torque limit clipped
    /// the commanded torque.
    pub saturated_samples: Vec<usize>,
}

/// Checks the `[faults]` table against a plant with `n` joints; errors name
/// the key path.
pub(crate) fn validate(f: &FaultSpec, scn: &Scenario) -> Result<(), SimError> {
    let n = scn.dof();
    let two_link = matches!(scn.plant.model, ModelSpec::TwoLink(_));
    let pos = |key: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(SimError::invalid(
                key,
                format!("must be finite and positive, got {v}"),
            ))
        }
    };
    let len = |key: &str, v: &[f64], allow_empty: bool| {
        if v.len() == n || (allow_empty && v.is_empty()) {
            Ok(())
        } else {
            Err(SimError::invalid(
                key,
                format!("needs {n} entries (one per joint), got {}", v.len()),
            ))
        }
    };
    if let Some(p) = &f.payload {
        if !two_link {
            return Err(SimError::invalid(
                "faults.payload",
                "needs a plant.model.two_link plant",
            ));
        }
        if !(p.at.is_finite() && p.at >= 0.0) {
            return Err(SimError::invalid(
                "faults.payload.at",
                format!("must be finite and non-negative, got {}", p.at),
            ));
        }
        pos("faults.payload.m1", p.m1)?;
        pos("faults.payload.m2", p.m2)?;
    }
    if let Some(m) = &f.controller_model {
        if !two_link {
            return Err(SimError::invalid(
                "faults.controller_model",
                "needs a plant.model.two_link plant",
            ));
        }
        pos("faults.controller_model.l1", m.l1)?;
        pos("faults.controller_model.l2", m.l2)?;
        pos("faults.controller_model.m1", m.m1)?;
        pos("faults.controller_model.m2", m.m2)?;
    }
    if let Some(fr) = &f.controller_friction {
        let z = vec![0.0; n];
        let mut out = vec![0.0; n];
        fr.friction_into(&z, &mut out)
            .map_err(|e| crate::scenario::dynamics_key("faults.controller_friction", e))?;
    }
    for (i, e) in f.disturbances.iter().enumerate() {
        let key = format!("faults.disturbances[{i}]");
        if !(e.start.is_finite() && e.start >= 0.0) {
            return Err(SimError::invalid(
                format!("{key}.start"),
                format!("must be finite and non-negative, got {}", e.start),
            ));
        }
        if let Some(d) = e.duration {
            pos(&format!("{key}.duration"), d)?;
        }
        if !e.frequency.is_finite() {
            return Err(SimError::invalid(
                format!("{key}.frequency"),
                "must be finite",
            ));
        }
        len(&format!("{key}.torque"), &e.torque, false)?;
        finite_all(&format!("{key}.torque"), &e.torque)?;
    }
    if let Some(ns) = &f.noise {
        for (k, v) in [
            ("faults.noise.q_std", &ns.q_std),
            ("faults.noise.qd_std", &ns.qd_std),
        ] {
            len(k, v, true)?;
            if let Some(j) = v.iter().position(|x| !(x.is_finite() && *x >= 0.0)) {
                return Err(SimError::invalid(
                    format!("{k}[{j}]"),
                    format!("must be finite and non-negative, got {}", v[j]),
                ));
            }
        }
    }
    let samples = (scn.duration / scn.sample_time).round();
    if f.delay_samples as f64 > samples {
        return Err(SimError::invalid(
            "faults.delay_samples",
            format!("{} exceeds the run's {samples} intervals", f.delay_samples),
        ));
    }
    if let Some(l) = &f.torque_limit {
        len("faults.torque_limit", l, false)?;
        for (j, v) in l.iter().enumerate() {
            pos(&format!("faults.torque_limit[{j}]"), *v)?;
        }
    }
    if let Some(b) = f.error_bound {
        pos("faults.error_bound", b)?;
    }
    Ok(())
}

fn finite_all(key: &str, v: &[f64]) -> Result<(), SimError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(j) => Err(SimError::invalid(
            format!("{key}[{j}]"),
            format!("must be finite, got {}", v[j]),
        )),
        None => Ok(()),
    }
}

fn scaled(arm: &TwoLinkArm, s: &ModelScale) -> TwoLinkArm {
    TwoLinkArm {
        l1: arm.l1 * s.l1,
        l2: arm.l2 * s.l2,
        m1: arm.m1 * s.m1,
        m2: arm.m2 * s.m2,
        g: arm.g,
    }
}

/// Runs controller `controller` of `scenario` under its `[faults]`, failing
/// safe (see the module docs). Bad scenarios and unknown controllers are
/// errors; anything that goes wrong during the run is a [`Failure`].
pub fn run_robust(scenario: &Scenario, controller: &str) -> Result<RobustRun, SimError> {
    run_robust_with_progress(scenario, controller, &mut |_, _| {})
}

/// [`run_robust`] with a progress callback `progress(samples_done, total)`.
pub fn run_robust_with_progress(
    scenario: &Scenario,
    controller: &str,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<RobustRun, SimError> {
    scenario.validate()?;
    let spec = scenario.controller(controller)?;
    let i = scenario
        .controllers
        .iter()
        .position(|c| c.name == spec.name)
        .expect("found by name");
    let faults = scenario.faults.clone().unwrap_or_default();
    let cfg = LoopConfig {
        duration: scenario.duration,
        sample_time: scenario.sample_time,
        integrator: scenario.integrator,
        q0: scenario.initial_state.q.clone(),
        qd0: scenario.initial_state.qd.clone(),
        lambda: spec.gains.lambda.clone(),
    };
    let ReferenceSpec::Sine(reference) = &scenario.reference;
    let disturbance = FaultedDisturbance {
        base: scenario.plant.disturbance.clone(),
        events: faults.disturbances.clone(),
    };
    let friction = scenario.plant.friction.clone();
    let ctrl_friction = faults
        .controller_friction
        .clone()
        .unwrap_or_else(|| friction.clone());
    let (trace, failure, saturated) = match &scenario.plant.model {
        ModelSpec::TwoLink(arm) => {
            let ctrl_body = faults
                .controller_model
                .as_ref()
                .map_or(*arm, |s| scaled(arm, s));
            let mut c = if spec.kind == ControllerKind::ComputedTorque {
                // The same construction as `runner::build_controller`, on the
                // (possibly mismatched) model.
                Box::new(
                    ComputedTorque::new(ctrl_body, ctrl_friction, spec.gains.clone())
                        .and_then(|c| c.with_robust(spec.options.robust))
                        .map_err(|e| {
                            crate::scenario::control_key(&format!("controllers[{i}]"), e)
                        })?,
                ) as Box<dyn Controller + Send>
            } else {
                crate::runner::build_controller(scenario, i, arm, &friction)?
            };
            let plant = Plant {
                body: *arm,
                friction,
                disturbance,
            };
            let after = faults.payload.map(|p| {
                (
                    p.at,
                    Plant {
                        body: TwoLinkArm {
                            m1: arm.m1 * p.m1,
                            m2: arm.m2 * p.m2,
                            ..*arm
                        },
                        friction: plant.friction.clone(),
                        disturbance: plant.disturbance.clone(),
                    },
                )
            });
            simulate_faulted(
                &plant,
                after.as_ref().map(|(t, p)| (*t, p)),
                c.as_mut(),
                reference,
                &cfg,
                &faults,
                progress,
            )
        }
        ModelSpec::Chain(chain) => {
            let mut c = if spec.kind == ControllerKind::ComputedTorque {
                Box::new(
                    ComputedTorque::new(chain.clone(), ctrl_friction, spec.gains.clone())
                        .and_then(|c| c.with_robust(spec.options.robust))
                        .map_err(|e| {
                            crate::scenario::control_key(&format!("controllers[{i}]"), e)
                        })?,
                ) as Box<dyn Controller + Send>
            } else {
                crate::runner::build_controller(scenario, i, chain, &friction)?
            };
            let plant = Plant {
                body: chain.clone(),
                friction,
                disturbance,
            };
            simulate_faulted(&plant, None, c.as_mut(), reference, &cfg, &faults, progress)
        }
    };
    let metrics = (trace.len() >= 2).then(|| Metrics::from_trace(&trace, &scenario.metrics));
    Ok(RobustRun {
        controller: spec.name.clone(),
        trace,
        metrics,
        failure,
        saturated_samples: saturated,
    })
}

fn run_error(t: f64, e: &SimError, kept: usize) -> Failure {
    Failure {
        kind: FailureKind::RunError {
            message: e.to_string(),
        },
        t,
        signal: "run".to_owned(),
        index: 0,
        value: f64::NAN,
        last_finite: Vec::new(),
        samples_kept: kept,
    }
}

/// The fault hooks of the shared sample loop ([`crate::closed_loop`]): the
/// plant switch, the measurement path noise → delay ring, the torque check
/// and clamp, and the error bound.
struct FaultHooks<'p, R, F, D> {
    after: Option<(f64, &'p Plant<R, F, D>)>,
    faults: &'p FaultSpec,
    n: usize,
    rng: SplitMix64,
    /// The last `d + 1` measurements, `2n` each.
    ring: Vec<f64>,
    meas: Vec<f64>,
    saturated: Vec<usize>,
}

fn std_of(v: &[f64], j: usize) -> f64 {
    v.get(j).copied().unwrap_or(0.0)
}

impl<'p, R: RigidBody, F, D> SampleHooks<'p, R, F, D> for FaultHooks<'p, R, F, D> {
    type Stop = Failure;

    fn plant(&self, t: f64, nominal: &'p Plant<R, F, D>) -> &'p Plant<R, F, D> {
        match self.after {
            Some((tc, p)) if t >= tc => p,
            _ => nominal,
        }
    }

    fn measure<'x>(&'x mut self, k: usize, x: &'x [f64]) -> &'x [f64] {
        let d = self.faults.delay_samples;
        if self.faults.noise.is_none() && d == 0 {
            return x;
        }
        let n = self.n;
        self.meas.copy_from_slice(x);
        if let Some(ns) = &self.faults.noise {
            for j in 0..n {
                let s = std_of(&ns.q_std, j);
                if s > 0.0 {
                    self.meas[j] += s * self.rng.normal();
                }
                let s = std_of(&ns.qd_std, j);
                if s > 0.0 {
                    self.meas[n + j] += s * self.rng.normal();
                }
            }
        }
        let slot = k % (d + 1);
        self.ring[slot * 2 * n..(slot + 1) * 2 * n].copy_from_slice(&self.meas);
        let src = if k >= d { (k - d) % (d + 1) } else { 0 };
        &self.ring[src * 2 * n..(src + 1) * 2 * n]
    }

    fn torque(&mut self, k: usize, t: f64, tau: &mut [f64], trace: &Trace) -> Result<(), Failure> {
        let n = self.n;
        if let Some(j) = tau.iter().position(|v| !v.is_finite()) {
            let last = if k > 0 {
                trace.tau[(k - 1) * n..k * n].to_vec()
            } else {
                Vec::new()
            };
            return Err(Failure {
                kind: FailureKind::NonFinite,
                t,
                signal: "tau".to_owned(),
                index: j,
                value: tau[j],
                last_finite: last,
                samples_kept: trace.len(),
            });
        }
        if let Some(lim) = &self.faults.torque_limit {
            for j in 0..n {
                if tau[j].abs() > lim[j] {
                    tau[j] = tau[j].clamp(-lim[j], lim[j]);
                    self.saturated[j] += 1;
                }
            }
        }
        Ok(())
    }

    fn recorded(&mut self, t: f64, e: &[f64], trace: &Trace) -> Result<(), Failure> {
        if let Some(bound) = self.faults.error_bound
            && let Some(j) = e.iter().position(|v| v.abs() > bound)
        {
            return Err(Failure {
                kind: FailureKind::ErrorBound { bound },
                t,
                signal: "e".to_owned(),
                index: j,
                value: e[j],
                last_finite: e.to_vec(),
                samples_kept: trace.len(),
            });
        }
        Ok(())
    }
}

/// The sampled-data loop of [`crate::simulate`] (the same loop, with fault
/// hooks) with faults and fail-safe termination. `after = Some((t_c, p))`
/// switches the plant to `p` from the first sample `t_k ≥ t_c`. Returns the
/// trace (up to a failure), the failure, and the per-joint count of
/// torque-limited samples.
pub fn simulate_faulted<R, F, D, C, T>(
    plant: &Plant<R, F, D>,
    after: Option<(f64, &Plant<R, F, D>)>,
    controller: &mut C,
    reference: &T,
    cfg: &LoopConfig,
    faults: &FaultSpec,
    progress: &mut dyn FnMut(usize, usize),
) -> (Trace, Option<Failure>, Vec<usize>)
where
    R: RigidBody,
    F: Friction,
    D: Disturbance,
    C: Controller + ?Sized,
    T: ReferenceTrajectory + ?Sized,
{
    let n = plant.dof();
    let mut hooks = FaultHooks {
        after,
        faults,
        n,
        rng: SplitMix64::new(faults.noise.as_ref().map_or(0, |s| s.seed)),
        ring: vec![0.0; (faults.delay_samples + 1) * 2 * n],
        meas: vec![0.0; 2 * n],
        saturated: vec![0usize; n],
    };
    let (trace, halt) = run_loop(plant, controller, reference, cfg, &mut hooks, progress);
    let kept = trace.len();
    let failure = halt.map(|h| match h {
        // A controller that refuses a non-finite value is a non-finite
        // signal; anything else is a run error.
        Halt::Control { t, k, err } => match err {
            adaptive_control::ControlError::NonFinite { what, index, value } => {
                let src = match what {
                    "tau" => Some(&trace.tau),
                    "q" => Some(&trace.q),
                    "qd" => Some(&trace.qd),
                    _ => None,
                };
                Failure {
                    kind: FailureKind::NonFinite,
                    t,
                    signal: what.to_owned(),
                    index,
                    value,
                    last_finite: match src {
                        Some(v) if k > 0 => v[(k - 1) * n..k * n].to_vec(),
                        _ => Vec::new(),
                    },
                    samples_kept: kept,
                }
            }
            other => run_error(t, &SimError::from(other), kept),
        },
        Halt::Plant { t, err } | Halt::Integrator { t, err } => run_error(t, &err, kept),
        Halt::Diverged { t, k, i, value } => {
            let (sig, src) = if i < n {
                ("q", &trace.q)
            } else {
                ("qd", &trace.qd)
            };
            Failure {
                kind: FailureKind::NonFinite,
                t,
                signal: sig.to_owned(),
                index: i % n,
                value,
                last_finite: src[k * n..(k + 1) * n].to_vec(),
                samples_kept: kept,
            }
        }
        Halt::Hook(f) => f,
    });
    (trace, failure, hooks.saturated)
}

/// [`run_robust_with_progress`] as a [`crate::RunOutput`]: a run that
/// stopped early is [`SimError::Stopped`] with the diagnosis, after its
/// partial trace has been written to `partial_dir/NAME.partial.csv` (when a
/// directory is given). With `faults.torque_limit` set, the per-joint count
/// of clipped samples goes to `partial_dir/NAME.saturation.json`. Used by
/// `sim run` and `sim compare`.
pub fn run_checked(
    scenario: &Scenario,
    controller: &str,
    partial_dir: Option<&std::path::Path>,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<crate::RunOutput, SimError> {
    let r = run_robust_with_progress(scenario, controller, progress)?;
    // Torque limits: how often each joint was clipped, beside the trace.
    if let (Some(dir), Some(limit)) = (
        partial_dir,
        scenario
            .faults
            .as_ref()
            .and_then(|f| f.torque_limit.as_ref()),
    ) {
        std::fs::create_dir_all(dir).map_err(|e| SimError::io(dir, e))?;
        crate::write_json(
            &dir.join(format!("{}.saturation.json", r.controller)),
            &serde_json::json!({
                "controller": r.controller,
                "torque_limit": limit,
                "samples": r.trace.len(),
                "saturated_samples": r.saturated_samples,
            }),
        )?;
    }
    match (r.failure, r.metrics) {
        (None, Some(metrics)) => Ok(crate::RunOutput {
            controller: r.controller,
            trace: r.trace,
            metrics,
        }),
        (failure, _) => {
            let failure = failure.unwrap_or_else(|| Failure {
                kind: FailureKind::RunError {
                    message: "fewer than two samples".to_owned(),
                },
                t: 0.0,
                signal: "run".to_owned(),
                index: 0,
                value: f64::NAN,
                last_finite: Vec::new(),
                samples_kept: r.trace.len(),
            });
            if let Some(dir) = partial_dir
                && !r.trace.t.is_empty()
            {
                std::fs::create_dir_all(dir).map_err(|e| SimError::io(dir, e))?;
                let path = dir.join(format!("{}.partial.csv", r.controller));
                r.trace.write_csv(&path)?;
            }
            Err(SimError::Stopped(Box::new(failure)))
        }
    }
}
