//! Computed-torque control with the exact model, `f̂ = f*` (Eq. (5)).

use robot_dynamics::{
    CholeskyBackend, DynamicsWorkspace, Friction, NoFriction, RigidBody, passivity_into,
};

use crate::check::check_update;
use crate::{
    ControlError, Controller, Gains, Measurement, ReferenceSample, RobustTerm, Sliding, Telemetry,
};

/// The upper bracket of the comparison: Eq. (19) with the exact model in
/// place of the approximator,
///
/// ```text
/// τ = f*(x) + K_v α − u_R,   f*(x) = M(q) q̈_r + V(q, q̇) q̇_r + G(q) + F(q̇)
/// ```
///
/// so that the closed loop is `M α̇ = −(K_v + V) α + u_R + τ_d` and
/// `L̇₁ = −αᵀK_vα + αᵀ(τ_d + u_R) ≤ 0` when `μ ≥ |τ_d|` componentwise.
/// With `F = NoFriction` the friction is left to `u_R` (then `μ` must also
/// bound the friction). `f*` is `robot_dynamics::passivity_into`.
#[derive(Debug)]
pub struct ComputedTorque<R: RigidBody, F: Friction = NoFriction> {
    model: R,
    friction: F,
    gains: Gains,
    robust: RobustTerm,
    ws: DynamicsWorkspace<R::Workspace>,
    sliding: Sliding,
    f_star: Vec<f64>,
    u_r: Vec<f64>,
}

impl<R: RigidBody, F: Friction> ComputedTorque<R, F> {
    /// Builds the controller; `gains` must have the model's number of joints.
    /// The robust term is the paper's `Sign` (see [`ComputedTorque::with_robust`]).
    pub fn new(model: R, friction: F, gains: Gains) -> Result<Self, ControlError> {
        gains.validate()?;
        let n = model.dof();
        crate::check::check_len("kv", gains.dof(), n)?;
        // `passivity_into` solves nothing: no faer scratch, whatever the size.
        let ws = DynamicsWorkspace::with_backend(&model, CholeskyBackend::Nalgebra);
        Ok(Self {
            model,
            friction,
            gains,
            robust: RobustTerm::Sign,
            ws,
            sliding: Sliding::new(n),
            f_star: vec![0.0; n],
            u_r: vec![0.0; n],
        })
    }

    /// Replaces the robust term (validated).
    pub fn with_robust(mut self, robust: RobustTerm) -> Result<Self, ControlError> {
        robust.validate()?;
        self.robust = robust;
        Ok(self)
    }

    /// The model compensation `f*(x)` computed at the last update.
    pub fn f_star(&self) -> &[f64] {
        &self.f_star
    }

    /// The model.
    pub fn model(&self) -> &R {
        &self.model
    }

    /// The gains.
    pub fn gains(&self) -> &Gains {
        &self.gains
    }
}

impl<R: RigidBody, F: Friction> Controller for ComputedTorque<R, F> {
    fn dof(&self) -> usize {
        self.gains.dof()
    }

    fn update(
        &mut self,
        t: f64,
        period: f64,
        measured: Measurement<'_>,
        reference: ReferenceSample<'_>,
        tau: &mut [f64],
    ) -> Result<(), ControlError> {
        let _ = t;
        let n = self.dof();
        check_update(n, period, &measured, &reference, tau)?;
        self.sliding
            .compute(&self.gains.lambda, &measured, &reference)?;
        passivity_into(
            &self.model,
            &self.friction,
            &mut self.ws,
            measured.q,
            measured.dq,
            &self.sliding.qd_r,
            &self.sliding.qdd_r,
            &mut self.f_star,
        )?;
        self.robust
            .u_r_into(self.gains.mu, &self.sliding.alpha, &mut self.u_r);
        for i in 0..n {
            let v = self.f_star[i] + self.gains.kv[i] * self.sliding.alpha[i] - self.u_r[i];
            if !v.is_finite() {
                return Err(ControlError::NonFinite {
                    what: "tau",
                    index: i,
                    value: v,
                });
            }
        }
        for i in 0..n {
            tau[i] = self.f_star[i] + self.gains.kv[i] * self.sliding.alpha[i] - self.u_r[i];
        }
        Ok(())
    }

    fn reset(&mut self) {
        self.sliding.clear();
        self.f_star.fill(0.0);
        self.u_r.fill(0.0);
    }

    fn telemetry(&self) -> Telemetry<'_> {
        Telemetry {
            alpha: &self.sliding.alpha,
            f_hat: &self.f_star,
            u_r: &self.u_r,
            saturated: false,
            param_norm: None,
        }
    }
}
