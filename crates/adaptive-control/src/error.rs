//! The crate's one error type.

use fcmac::FcmacError;
use robot_dynamics::DynamicsError;

/// Everything that can go wrong when building or running a controller.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ControlError {
    /// A buffer or gain has the wrong size.
    #[error("dimension mismatch in `{what}`: expected {expected}, got {got}")]
    DimensionMismatch {
        /// Which argument.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Length found.
        got: usize,
    },
    /// A measurement, reference or computed signal is NaN or infinite.
    #[error("non-finite value in `{what}` at index {index}: {value}")]
    NonFinite {
        /// Which signal.
        what: &'static str,
        /// Index of the first offending entry.
        index: usize,
        /// The value found.
        value: f64,
    },
    /// A gain or rate is out of its admissible range.
    #[error("invalid parameter `{name}` = {value}: {reason}")]
    InvalidParameter {
        /// Parameter name, e.g. `kv[1]`.
        name: String,
        /// Offending value.
        value: f64,
        /// Why it is rejected.
        reason: &'static str,
    },
    /// The controller period `T_s` is negative or not finite.
    #[error("invalid controller period {period}: must be finite and non-negative")]
    InvalidPeriod {
        /// The period passed to `update`.
        period: f64,
    },
    /// The approximator's parameter layout does not fit the controller
    /// (e.g. a consequent block whose length is not a multiple of
    /// `n_outputs · n_rules`).
    #[error("approximator parameter layout: {reason} (group length {len})")]
    ParamLayout {
        /// What is wrong.
        reason: &'static str,
        /// Length of the offending parameter group.
        len: usize,
    },
    /// Error from the dynamics model.
    #[error(transparent)]
    Dynamics(#[from] DynamicsError),
    /// Error from the approximator.
    #[error(transparent)]
    Approximator(#[from] FcmacError),
}
