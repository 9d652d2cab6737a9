//! The sampled-data closed loop: controller every `T_s` with zero-order hold,
//! plant integrated between samples.

use adaptive_control::{Controller, Measurement, ReferenceSample, ReferenceTrajectory};
use robot_dynamics::{Friction, RigidBody};
use serde::{Deserialize, Serialize};

use crate::SimError;
use crate::Trace;
use crate::ode::{DormandPrince, OdeSystem, Rk4};
use crate::plant::{Disturbance, Plant, PlantWorkspace};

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
    pub qd0: Vec<f64>,
    /// Diagonal of `Λ` in `α = ė + Λ e` for the recorded `α`, `f*`, `L₁`.
    pub lambda: Vec<f64>,
}

impl LoopConfig {
    /// Number of sample intervals `N`.
    pub fn intervals(&self) -> usize {
        (self.duration / self.sample_time).round() as usize
    }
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
    assert_eq!(cfg.qd0.len(), n, "qd0 length");
    assert_eq!(cfg.lambda.len(), n, "lambda length");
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
    x[n..].copy_from_slice(&cfg.qd0);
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

    for k in 0..samples {
        let t = k as f64 * ts;
        reference.sample_into(t, &mut q_des, &mut qd_des, &mut qdd_des);
        let (q, qd) = x.split_at(n);
        controller.update(
            t,
            ts,
            Measurement { q, qd },
            ReferenceSample {
                q: &q_des,
                qd: &qd_des,
                qdd: &qdd_des,
            },
            &mut tau,
        )?;
        for j in 0..n {
            e[j] = q_des[j] - q[j];
            let e_dot = qd_des[j] - qd[j];
            alpha[j] = e_dot + cfg.lambda[j] * e[j];
            qd_r[j] = qd_des[j] + cfg.lambda[j] * e[j];
            qdd_r[j] = qdd_des[j] + cfg.lambda[j] * e_dot;
        }
        let l1 = plant.f_star_and_l1_into(&mut ws, q, qd, &qd_r, &qdd_r, &alpha, &mut f_star)?;
        let tel = controller.telemetry();
        trace.t.push(t);
        trace.q.extend_from_slice(q);
        trace.qd.extend_from_slice(qd);
        trace.q_des.extend_from_slice(&q_des);
        trace.qd_des.extend_from_slice(&qd_des);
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

        if k < intervals {
            let mut sys = HeldPlant {
                plant,
                ws: &mut ws,
                tau: &tau,
            };
            match &mut stepper {
                Stepper::Rk4(rk, m) => {
                    let h = ts / *m as f64;
                    for s in 0..*m {
                        rk.step(&mut sys, t + s as f64 * h, h, &mut x)?;
                    }
                }
                Stepper::Dp(dp) => dp.integrate(&mut sys, t, (k + 1) as f64 * ts, &mut x)?,
            }
            if let Some(i) = x.iter().position(|v| !v.is_finite()) {
                return Err(SimError::Diverged {
                    t: (k + 1) as f64 * ts,
                    what: if i < n { "q" } else { "qd" },
                    index: i % n,
                    value: x[i],
                });
            }
        }
        if k % 100 == 0 || k + 1 == samples {
            progress(k + 1, samples);
        }
    }
    // A signal present at only some samples is not a usable column.
    if trace.f_hat.len() != samples * n {
        trace.f_hat.clear();
    }
    if trace.param_norm.len() != samples {
        trace.param_norm.clear();
    }
    Ok(trace)
}
