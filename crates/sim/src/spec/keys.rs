//! Error mapping: a lower crate's construction error becomes
//! [`SimError::InvalidScenario`] at the scenario key it is about.

use adaptive_control::ControlError;
use fcmac::FcmacError;
use robot_dynamics::DynamicsError;

use crate::SimError;

/// Maps a plant-construction error onto a key under `prefix`.
pub(crate) fn dynamics_key(prefix: &str, e: DynamicsError) -> SimError {
    match &e {
        DynamicsError::InvalidParameter {
            name,
            reason,
            value,
        } => SimError::invalid(
            format!("{prefix}.{name}"),
            format!("{reason} (got {value})"),
        ),
        _ => SimError::invalid(prefix, e.to_string()),
    }
}

/// Maps a controller-construction error onto a key under `prefix`.
pub(crate) fn control_key(prefix: &str, e: ControlError) -> SimError {
    match &e {
        ControlError::InvalidParameter {
            name,
            reason,
            value,
        } => SimError::invalid(
            format!("{prefix}.{name}"),
            format!("{reason} (got {value})"),
        ),
        ControlError::DimensionMismatch {
            what,
            expected,
            got,
        } => SimError::invalid(
            format!("{prefix}.{what}"),
            format!("needs {expected} entries, got {got}"),
        ),
        ControlError::NonFinite { what, index, value } => SimError::invalid(
            format!("{prefix}.{what}[{index}]"),
            format!("must be finite, got {value}"),
        ),
        ControlError::Approximator(f) => approximator_key(prefix, f.clone()),
        _ => SimError::invalid(prefix, e.to_string()),
    }
}

/// Maps an approximator-construction error onto a key under `prefix`.
pub(crate) fn approximator_key(prefix: &str, e: FcmacError) -> SimError {
    match &e {
        FcmacError::InvalidSpec {
            field,
            value,
            reason,
        } => SimError::invalid(
            format!("{prefix}.{field}"),
            format!("{reason} (got {value})"),
        ),
        _ => SimError::invalid(prefix, e.to_string()),
    }
}
