//! The sampled-data closed loop: controller every `T_s` with zero-order hold,
//! plant integrated between samples.

use std::convert::Infallible;

use adaptive_control::{
    ControlError, Controller, Measurement, ReferenceSample, ReferenceTrajectory,
};
use robot_dynamics::{Friction, RigidBody};
use serde::{Deserialize, Serialize};

use super::ode::{DormandPrince, OdeSystem, Rk4};
use super::plant::{Disturbance, Plant, PlantWorkspace};
use super::trace::Trace;
use crate::SimError;

/// How the plant is integrated between two controller samples.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "method", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Integrator {
    /// Classical RK4 with `substeps` equal steps per sample interval.
    Rk4 {
        /// Steps per sample interval (≥ 1).
        substeps: usize,
    },
    /// Dormand–Prince 5(4) with local error control.
    DormandPrince {
        /// Relative tolerance (> 0).
        rtol: f64,
        /// Absolute tolerance (> 0).
        atol: f64,
        /// Maximum steps in one sample interval (≥ 1).
        max_steps: usize,
    },
}

impl Default for Integrator {
    /// RK4 with 1 substep.
    fn default() -> Self {
        Self::Rk4 { substeps: 1 }
    }
}

/// Timing, initial state and error dynamics of a closed-loop run.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopConfig {
    /// Simulated time `t_end` (s); the run has `N = round(t_end / T_s)`
    /// intervals and `N + 1` controller samples at `t_k = k T_s`.
    pub duration: f64,
    /// Controller sample time `T_s` (s).
    pub sample_time: f64,
    /// Plant integrator.
    pub integrator: Integrator,
    /// Initial joint positions `q(0)`.
    pub q0: Vec<f64>,
    /// Initial joint velocities `q̇(0)`.
    pub dq0: Vec<f64>,
    /// Diagonal of `Λ` in `α = ė + Λ e` for the recorded `α`, `f*`, `L₁`.
    pub lambda: Vec<f64>,
}

impl LoopConfig {
    /// Number of sample intervals `N` ([`intervals`]).
    pub fn intervals(&self) -> usize {
        intervals(self.duration, self.sample_time)
    }
}

/// Number of sample intervals of a run, `N = round(duration / sample_time)`
/// (the one place it is computed); the run has `N + 1` samples.
pub fn intervals(duration: f64, sample_time: f64) -> usize {
    (duration / sample_time).round() as usize
}

/// The plant with the torque held constant over a sample interval, as an ODE
/// in `x = [q, q̇]`.
struct HeldPlant<'a, R: RigidBody, F, D> {
    plant: &'a Plant<R, F, D>,
    ws: &'a mut PlantWorkspace<R::Workspace>,
    tau: &'a [f64],
}

impl<R: RigidBody, F: Friction, D: Disturbance> OdeSystem for HeldPlant<'_, R, F, D> {
    fn dim(&self) -> usize {
        2 * self.plant.dof()
    }
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), SimError> {
        let n = self.plant.dof();
        let (q, qd) = x.split_at(n);
        let (dq, dqd) = dx.split_at_mut(n);
        dq.copy_from_slice(qd);
        self.plant
            .forward_dynamics_into(self.ws, t, q, qd, self.tau, dqd)
    }
}

enum Stepper {
    Rk4(Rk4, usize),
    Dp(DormandPrince),
}

/// Runs the closed loop and records a [`Trace`] with one row per controller
/// sample `t_k = k T_s`, `k = 0 … N`.
///
/// At every sample: the reference is sampled, the controller computes `τ_k`
/// from the exact state (`period = T_s`), the signals are recorded, and (for
/// `k < N`) the plant is integrated over `[t_k, t_{k+1}]` with `τ_k` held.
/// `progress(k, N)` is called every 100 samples and at the end.
///
/// The trace's `α`, `f*` and `L₁` are computed here from the true plant with
/// `Λ = diag(cfg.lambda)`, independently of the controller; `f̂` and the
/// parameter norm come from [`Controller::telemetry`].
///
/// This is the crate's one sample loop (`run_loop`) with the no-fault hooks
/// (`Nominal`); [`super::simulate_faulted`] runs the same loop with the
/// fault hooks. A run that ends early is [`SimError::Stopped`] with its
/// [`super::Failure`].
#[track_caller]
pub fn simulate<R, F, D, C, T>(
    plant: &Plant<R, F, D>,
    controller: &mut C,
    reference: &T,
    cfg: &LoopConfig,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Trace, SimError>
where
    R: RigidBody,
    F: Friction,
    D: Disturbance,
    C: Controller + ?Sized,
    T: ReferenceTrajectory + ?Sized,
{
    let n = plant.dof();
    assert_eq!(controller.dof(), n, "controller dof");
    assert_eq!(reference.dof(), n, "reference dof");
    assert_eq!(cfg.q0.len(), n, "q0 length");
    assert_eq!(cfg.dq0.len(), n, "dq0 length");
    assert_eq!(cfg.lambda.len(), n, "lambda length");
    let (trace, halt) = run_loop(plant, controller, reference, cfg, &mut Nominal, progress);
    match halt {
        None => Ok(trace),
        Some(h) => {
            let failure = h.map_hook(|never| match never {}).into_failure(&trace);
            Err(SimError::Stopped(Box::new(failure)))
        }
    }
}

/// What [`run_loop`] calls at the points where a faulted run differs from the
/// nominal one. Every method of [`Nominal`] is the identity (or `Ok`), so
/// the nominal run is the plain loop.
pub(crate) trait SampleHooks<'p, R: RigidBody, F, D> {
    /// Why a hook stops the run ([`Infallible`] when it never does).
    type Stop;
    /// The plant that is simulated over the interval starting at `t`
    /// (and gives `f*`, `L₁` at `t`).
    fn plant(&self, t: f64, nominal: &'p Plant<R, F, D>) -> &'p Plant<R, F, D>;
    /// The state `[q, q̇]` the controller sees at sample `k`, given the true
    /// state `x`.
    fn measure<'x>(&'x mut self, k: usize, x: &'x [f64]) -> &'x [f64];
    /// Checks and edits the controller's torque before it is recorded and
    /// applied (`trace` holds samples `0 … k−1`).
    fn torque(
        &mut self,
        k: usize,
        t: f64,
        tau: &mut [f64],
        trace: &Trace,
    ) -> Result<(), Self::Stop>;
    /// After sample `k` is recorded with tracking error `e`: stop or go on.
    fn recorded(&mut self, t: f64, e: &[f64], trace: &Trace) -> Result<(), Self::Stop>;
}

/// The no-fault hooks: the true plant, the exact state, the torque as
/// computed, never a stop.
pub(crate) struct Nominal;

impl<'p, R: RigidBody, F, D> SampleHooks<'p, R, F, D> for Nominal {
    type Stop = Infallible;
    #[inline(always)]
    fn plant(&self, _t: f64, nominal: &'p Plant<R, F, D>) -> &'p Plant<R, F, D> {
        nominal
    }
    #[inline(always)]
    fn measure<'x>(&'x mut self, _k: usize, x: &'x [f64]) -> &'x [f64] {
        x
    }
    #[inline(always)]
    fn torque(
        &mut self,
        _k: usize,
        _t: f64,
        _tau: &mut [f64],
        _trace: &Trace,
    ) -> Result<(), Infallible> {
        Ok(())
    }
    #[inline(always)]
    fn recorded(&mut self, _t: f64, _e: &[f64], _trace: &Trace) -> Result<(), Infallible> {
        Ok(())
    }
}

/// Why [`run_loop`] ended before the last sample.
pub(crate) enum Halt<S> {
    /// `Controller::update` failed at sample `k` (time `t`).
    Control {
        /// Sample time `t_k`.
        t: f64,
        /// Sample index.
        k: usize,
        /// The controller's error.
        err: ControlError,
    },
    /// `f*`/`L₁` of the true plant could not be evaluated at `t`.
    Plant {
        /// Sample time `t_k`.
        t: f64,
        /// The plant's error.
        err: SimError,
    },
    /// The integrator failed on the interval ending at `t`.
    Integrator {
        /// `t_{k+1}`.
        t: f64,
        /// The integrator's error.
        err: SimError,
    },
    /// Entry `i` of `x = [q, q̇]` is non-finite at `t = t_{k+1}`.
    Diverged {
        /// `t_{k+1}`.
        t: f64,
        /// The last recorded sample.
        k: usize,
        /// Index into `x`.
        i: usize,
        /// The non-finite value.
        value: f64,
    },
    /// A hook stopped the run.
    Hook(S),
}

impl<S> Halt<S> {
    /// The same halt with the hook's reason mapped by `f`.
    pub(crate) fn map_hook<T>(self, f: impl FnOnce(S) -> T) -> Halt<T> {
        match self {
            Self::Control { t, k, err } => Halt::Control { t, k, err },
            Self::Plant { t, err } => Halt::Plant { t, err },
            Self::Integrator { t, err } => Halt::Integrator { t, err },
            Self::Diverged { t, k, i, value } => Halt::Diverged { t, k, i, value },
            Self::Hook(s) => Halt::Hook(f(s)),
        }
    }
}

/// The sampled-data loop shared by [`simulate`] and
/// [`super::simulate_faulted`]: returns the trace up to the last
/// good sample and, when it ended early, why. Columns present at only some
/// kept samples (`f̂`, the parameter norm) are dropped.
pub(crate) fn run_loop<'p, R, F, D, C, T, H>(
    plant: &'p Plant<R, F, D>,
    controller: &mut C,
    reference: &T,
    cfg: &LoopConfig,
    hooks: &mut H,
    progress: &mut dyn FnMut(usize, usize),
) -> (Trace, Option<Halt<H::Stop>>)
where
    R: RigidBody,
    F: Friction,
    D: Disturbance,
    C: Controller + ?Sized,
    T: ReferenceTrajectory + ?Sized,
    H: SampleHooks<'p, R, F, D>,
{
    let n = plant.dof();
    let ts = cfg.sample_time;
    let intervals = cfg.intervals();
    let samples = intervals + 1;

    let mut ws = plant.workspace();
    let mut stepper = match cfg.integrator {
        Integrator::Rk4 { substeps } => Stepper::Rk4(Rk4::new(2 * n), substeps.max(1)),
        Integrator::DormandPrince {
            rtol,
            atol,
            max_steps,
        } => Stepper::Dp(DormandPrince::new(2 * n, rtol, atol, max_steps)),
    };

    let mut x = vec![0.0; 2 * n];
    x[..n].copy_from_slice(&cfg.q0);
    x[n..].copy_from_slice(&cfg.dq0);
    let mut q_des = vec![0.0; n];
    let mut qd_des = vec![0.0; n];
    let mut qdd_des = vec![0.0; n];
    let mut tau = vec![0.0; n];
    let mut e = vec![0.0; n];
    let mut alpha = vec![0.0; n];
    let mut qd_r = vec![0.0; n];
    let mut qdd_r = vec![0.0; n];
    let mut f_star = vec![0.0; n];

    let mut trace = Trace::with_capacity(n, samples);
    let mut halt = None;

    for k in 0..samples {
        let t = k as f64 * ts;
        let active = hooks.plant(t, plant);
        reference.sample_into(t, &mut q_des, &mut qd_des, &mut qdd_des);
        let (mq, mqd) = hooks.measure(k, &x).split_at(n);
        if let Err(err) = controller.update(
            t,
            ts,
            Measurement { q: mq, dq: mqd },
            ReferenceSample {
                q: &q_des,
                dq: &qd_des,
                ddq: &qdd_des,
            },
            &mut tau,
        ) {
            halt = Some(Halt::Control { t, k, err });
            break;
        }
        if let Err(s) = hooks.torque(k, t, &mut tau, &trace) {
            halt = Some(Halt::Hook(s));
            break;
        }
        let (q, qd) = x.split_at(n);
        for j in 0..n {
            e[j] = q_des[j] - q[j];
            let e_dot = qd_des[j] - qd[j];
            alpha[j] = e_dot + cfg.lambda[j] * e[j];
            qd_r[j] = qd_des[j] + cfg.lambda[j] * e[j];
            qdd_r[j] = qdd_des[j] + cfg.lambda[j] * e_dot;
        }
        let l1 = match active.f_star_and_l1_into(&mut ws, q, qd, &qd_r, &qdd_r, &alpha, &mut f_star)
        {
            Ok(v) => v,
            Err(err) => {
                halt = Some(Halt::Plant { t, err });
                break;
            }
        };
        let tel = controller.telemetry();
        trace.t.push(t);
        trace.q.extend_from_slice(q);
        trace.dq.extend_from_slice(qd);
        trace.q_des.extend_from_slice(&q_des);
        trace.dq_des.extend_from_slice(&qd_des);
        trace.e.extend_from_slice(&e);
        trace.alpha.extend_from_slice(&alpha);
        trace.tau.extend_from_slice(&tau);
        if tel.f_hat.len() == n {
            trace.f_hat.extend_from_slice(tel.f_hat);
        }
        trace.f_star.extend_from_slice(&f_star);
        trace.l1.push(l1);
        if let Some(p) = tel.param_norm {
            trace.param_norm.push(p);
        }
        if let Err(s) = hooks.recorded(t, &e, &trace) {
            halt = Some(Halt::Hook(s));
            break;
        }

        if k < intervals {
            let mut sys = HeldPlant {
                plant: active,
                ws: &mut ws,
                tau: &tau,
            };
            let res = match &mut stepper {
                Stepper::Rk4(rk, m) => {
                    let h = ts / *m as f64;
                    (0..*m).try_for_each(|s| rk.step(&mut sys, t + s as f64 * h, h, &mut x))
                }
                Stepper::Dp(dp) => dp.integrate(&mut sys, t, (k + 1) as f64 * ts, &mut x),
            };
            let t_next = (k + 1) as f64 * ts;
            if let Err(err) = res {
                halt = Some(Halt::Integrator { t: t_next, err });
                break;
            }
            if let Some(i) = x.iter().position(|v| !v.is_finite()) {
                halt = Some(Halt::Diverged {
                    t: t_next,
                    k,
                    i,
                    value: x[i],
                });
                break;
            }
        }
        if k % 100 == 0 || k + 1 == samples {
            progress(k + 1, samples);
        }
    }
    // A signal present at only some samples is not a usable column.
    let kept = trace.len();
    if trace.f_hat.len() != kept * n {
        trace.f_hat.clear();
    }
    if trace.param_norm.len() != kept {
        trace.param_norm.clear();
    }
    (trace, halt)
}
