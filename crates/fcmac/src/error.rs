//! The crate's one error type.

/// Everything that can go wrong when building or evaluating an approximator.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FcmacError {
    /// A buffer or input has the wrong length.
    #[error("dimension mismatch in `{what}`: expected {expected}, got {got}")]
    DimensionMismatch {
        /// Which argument.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Length found.
        got: usize,
    },
    /// An input or parameter is NaN or infinite.
    #[error("non-finite value in `{what}` at index {index}: {value}")]
    NonFinite {
        /// Which argument or parameter group.
        what: &'static str,
        /// Index of the first offending entry.
        index: usize,
        /// The value found.
        value: f64,
    },
    /// A specification or parameter value is out of range.
    #[error("invalid `{field}` = {value}: {reason}")]
    InvalidSpec {
        /// The offending field, e.g. `widths[3]` or `ranges[1]`.
        field: String,
        /// Offending value.
        value: f64,
        /// Why it is rejected.
        reason: &'static str,
    },
}
