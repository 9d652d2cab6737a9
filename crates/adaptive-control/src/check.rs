//! Validation helpers shared by the controllers.

use crate::ControlError;

/// Checks that `x` has length `expected` and only finite entries.
pub(crate) fn check_signal(
    what: &'static str,
    x: &[f64],
    expected: usize,
) -> Result<(), ControlError> {
    check_len(what, x.len(), expected)?;
    match x.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(ControlError::NonFinite {
            what,
            index,
            value: x[index],
        }),
        None => Ok(()),
    }
}

/// Checks a length.
pub(crate) fn check_len(
    what: &'static str,
    got: usize,
    expected: usize,
) -> Result<(), ControlError> {
    if got == expected {
        Ok(())
    } else {
        Err(ControlError::DimensionMismatch {
            what,
            expected,
            got,
        })
    }
}

/// Rejects a parameter that is not finite and strictly positive.
pub(crate) fn positive(name: impl Into<String>, value: f64) -> Result<(), ControlError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ControlError::InvalidParameter {
            name: name.into(),
            value,
            reason: "must be finite and positive",
        })
    }
}

/// Rejects a parameter that is not finite and non-negative.
pub(crate) fn non_negative(name: impl Into<String>, value: f64) -> Result<(), ControlError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ControlError::InvalidParameter {
            name: name.into(),
            value,
            reason: "must be finite and non-negative",
        })
    }
}

/// Validates the measurement, the reference sample and the output buffer of
/// one controller update, and the period.
pub(crate) fn check_update(
    n: usize,
    period: f64,
    measured: &crate::Measurement<'_>,
    reference: &crate::ReferenceSample<'_>,
    tau: &[f64],
) -> Result<(), ControlError> {
    if !(period.is_finite() && period >= 0.0) {
        return Err(ControlError::InvalidPeriod { period });
    }
    check_signal("q", measured.q, n)?;
    check_signal("dq", measured.dq, n)?;
    check_signal("reference.q", reference.q, n)?;
    check_signal("reference.dq", reference.dq, n)?;
    check_signal("reference.ddq", reference.ddq, n)?;
    check_len("tau", tau.len(), n)
}
