//! The crate's one error type.

/// Everything that can go wrong when building or evaluating a manipulator model.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DynamicsError {
    /// A vector or matrix argument has the wrong size.
    #[error("dimension mismatch in `{what}`: expected {expected}, got {got}")]
    DimensionMismatch {
        /// Which argument.
        what: &'static str,
        /// Expected length (or rows).
        expected: usize,
        /// Length found.
        got: usize,
    },
    /// An input value is NaN or infinite.
    #[error("non-finite value in `{what}` at index {index}: {value}")]
    NonFinite {
        /// Which argument.
        what: &'static str,
        /// Index of the first offending entry.
        index: usize,
        /// The value found.
        value: f64,
    },
    /// A physical parameter is out of its admissible range.
    #[error("invalid parameter `{name}` = {value}: {reason}")]
    InvalidParameter {
        /// Parameter name, e.g. `link[2].mass`.
        name: String,
        /// Offending value (the first offending entry for vectors and tensors).
        value: f64,
        /// Why it is rejected.
        reason: &'static str,
    },
    /// The inertia matrix is not positive definite (Cholesky failed, or a
    /// pivot is below `1e-12 ×` the largest diagonal entry).
    #[error("inertia matrix is singular or not positive definite")]
    SingularInertia,
    /// Finite inputs produced a NaN or infinite output (overflow).
    #[error("non-finite result in `{what}`")]
    NonFiniteResult {
        /// Which output.
        what: &'static str,
    },
    /// A matrix that must be symmetric is not (within `tolerance`).
    #[error("`{what}` is not symmetric: max |A − Aᵀ| = {residual} > {tolerance}")]
    NotSymmetric {
        /// Which matrix.
        what: String,
        /// `max |A − Aᵀ|`.
        residual: f64,
        /// The tolerance used.
        tolerance: f64,
    },
    /// A matrix that must be positive (semi-)definite is not.
    #[error("`{what}` is not positive definite: smallest eigenvalue {min_eigenvalue}")]
    NotPositiveDefinite {
        /// Which matrix.
        what: String,
        /// Its smallest eigenvalue.
        min_eigenvalue: f64,
    },
}
