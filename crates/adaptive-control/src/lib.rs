#![doc = include_str!("../README.md")]

mod check;
mod computed_torque;
mod error;
mod gains;
pub mod lyapunov;
mod neural;
mod pd;
mod reference;

pub use computed_torque::ComputedTorque;
pub use error::ControlError;
pub use gains::{Gains, RobustTerm, sgn};
pub use neural::{
    AdaptOptions, AdaptationLaw, InputVector, Leakage, LearningRates, NeuralController,
};
pub use pd::Pd;

/// The RATFC of the paper, Eq. (19): a [`NeuralController`] with the TSK
/// fuzzy CMAC; use [`LearningRates::ratfc`] for the laws (22)–(24).
pub type Ratfc = NeuralController<fcmac::Tfcmac>;
/// The CMAC baseline (Lin and Peng 2004): singleton weights, adaptive
/// weights, means and widths ([`LearningRates::cmac`]).
pub type CmacController = NeuralController<fcmac::Cmac>;
/// The recurrent CMAC baseline (Lin, Chen and Chen 2007): as
/// [`CmacController`] plus adaptive recurrent weights ([`LearningRates::rcmac`]).
pub type RcmacController = NeuralController<fcmac::RecurrentCmac>;
/// The RBF baseline (Lewis et al. 1995): build with
/// [`NeuralController::rbf_lewis`] (`Ŵ̇ = F φ αᵀ − κ‖α‖ F Ŵ`, fixed centres).
pub type RbfController = NeuralController<fcmac::Rbf>;
pub use reference::{MinJerkReference, SineReference, Sliding};
/// Re-exported from `robot-dynamics`: `F(q̇) = 0`, the default friction of [`ComputedTorque`].
pub use robot_dynamics::NoFriction;

/// A measured joint state.
#[derive(Debug, Clone, Copy)]
pub struct Measurement<'a> {
    /// Joint positions `q`.
    pub q: &'a [f64],
    /// Joint velocities `q̇`.
    pub dq: &'a [f64],
}

/// One sample of the desired trajectory (the paper's `q_d`, `q̇_d`, `q̈_d`).
#[derive(Debug, Clone, Copy)]
pub struct ReferenceSample<'a> {
    /// Desired positions `q_d`.
    pub q: &'a [f64],
    /// Desired velocities `q̇_d`.
    pub dq: &'a [f64],
    /// Desired accelerations `q̈_d`.
    pub ddq: &'a [f64],
}

/// A desired trajectory `q_d(t)` with its first two derivatives.
///
/// ```
/// use adaptive_control::{ReferenceTrajectory, SineReference};
///
/// let r = SineReference::paper(); // 0.1 sin t on both joints
/// let (mut q, mut dq, mut ddq) = ([0.0; 2], [0.0; 2], [0.0; 2]);
/// r.sample_into(0.5, &mut q, &mut dq, &mut ddq);
/// assert!((q[0] - 0.1 * 0.5f64.sin()).abs() < 1e-15);
/// assert!((ddq[1] + q[1]).abs() < 1e-15); // q̈_d = −q_d for sin t
/// ```
pub trait ReferenceTrajectory {
    /// Number of joints.
    fn dof(&self) -> usize;
    /// Writes `q_d(t)`, `q̇_d(t)`, `q̈_d(t)` into the buffers (length `dof`).
    fn sample_into(&self, t: f64, q: &mut [f64], dq: &mut [f64], ddq: &mut [f64]);
}

/// What a controller computed at its last update, for traces and analysis.
/// Slices are empty where a controller has no such signal.
#[derive(Debug, Clone, Copy, Default)]
pub struct Telemetry<'a> {
    /// Sliding variable `α = ė + Λe`.
    pub alpha: &'a [f64],
    /// Approximator output `f̂(X)` (empty for controllers without one).
    pub f_hat: &'a [f64],
    /// Robust term `u_R` as it enters `τ = … − u_R`.
    pub u_r: &'a [f64],
    /// Whether the torque was clipped by a saturation limit.
    pub saturated: bool,
    /// Euclidean norm of the adaptive parameters (`None` when not adaptive).
    pub param_norm: Option<f64>,
}

/// A sampled-data joint-torque controller, in the style of ros2_control's
/// `update(time, period)`.
///
/// ```
/// use adaptive_control::{Controller, Gains, Measurement, Pd, ReferenceSample};
///
/// let mut pd = Pd::new(Gains::paper()).unwrap();
/// let mut tau = [0.0; 2];
/// pd.update(
///     0.0,
///     1e-3,
///     Measurement { q: &[0.09, -0.09], dq: &[0.0, 0.0] },
///     ReferenceSample { q: &[0.0, 0.0], dq: &[0.1, 0.1], ddq: &[0.0, 0.0] },
///     &mut tau,
/// )
/// .unwrap();
/// // τ = K_v α = K_v (ė + Λ e)
/// assert!((tau[0] - 20.0 * (0.1 + 40.0 * -0.09)).abs() < 1e-12);
/// ```
pub trait Controller {
    /// Number of joints.
    fn dof(&self) -> usize;
    /// Computes the torque `τ` for time `t` and writes it into `tau`. `period`
    /// is the time since the previous update (the sample time `T_s`), used to
    /// discretise adaptation laws. Must not allocate and never writes a
    /// non-finite torque: it returns an error instead.
    fn update(
        &mut self,
        t: f64,
        period: f64,
        measured: Measurement<'_>,
        reference: ReferenceSample<'_>,
        tau: &mut [f64],
    ) -> Result<(), ControlError>;
    /// Restores the initial state (parameters, memories).
    fn reset(&mut self);
    /// Signals computed at the last update.
    fn telemetry(&self) -> Telemetry<'_> {
        Telemetry::default()
    }
}
