//! Fault injection in the sample loop: disturbance events, measurement
//! noise and delay, torque limits, the error bound; fail-safe termination.
//!
//! [`simulate_faulted`] never loses a run to an error in its middle: when
//! the plant state or the torque becomes non-finite, the controller or the
//! integrator fails, or the error leaves `error_bound`, the run stops and
//! returns the trace up to the last good sample together with a
//! [`Failure`] that names the time, the signal, the value and the last
//! finite values of that signal. The trace records the true state (not the
//! noisy, delayed measurement) and the applied (limited) torque.

use adaptive_control::{Controller, ReferenceTrajectory};
use robot_dynamics::{Friction, RigidBody};
use serde::{Deserialize, Serialize};

use super::closed_loop::{LoopConfig, Nominal, SampleHooks, run_loop};
use super::plant::{Disturbance, DisturbanceModel, Plant};
use super::rng::SplitMix64;
use super::trace::Trace;
use crate::error::{Failure, FailureKind};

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

/// What the sample loop injects into a run (the loop-level part of a
/// scenario's `[faults]` table, see `sim::spec::FaultSpec`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LoopFaults {
    /// Measurement noise.
    pub noise: Option<NoiseSpec>,
    /// Measurement delay in samples.
    pub delay_samples: usize,
    /// Actuator torque limits per joint (N·m).
    pub torque_limit: Option<Vec<f64>>,
    /// Stop when `max_j |e_j| > error_bound` (rad).
    pub error_bound: Option<f64>,
}

/// The fault hooks of the shared sample loop ([`super::closed_loop`]): the
/// plant switch, the measurement path noise → delay ring, the torque check
/// and clamp, and the error bound.
struct FaultHooks<'p, R, F, D> {
    after: Option<(f64, &'p Plant<R, F, D>)>,
    faults: &'p LoopFaults,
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

/// The sampled-data loop of [`super::simulate`] (the same loop, with fault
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
    faults: &LoopFaults,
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
    if after.is_none() && *faults == LoopFaults::default() {
        // Nothing to inject: the plain loop (zero-cost hooks).
        let (trace, halt) = run_loop(plant, controller, reference, cfg, &mut Nominal, progress);
        let failure = halt.map(|h| h.map_hook(|never| match never {}).into_failure(&trace));
        return (trace, failure, vec![0; n]);
    }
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
    let failure = halt.map(|h| h.into_failure(&trace));
    (trace, failure, hooks.saturated)
}
