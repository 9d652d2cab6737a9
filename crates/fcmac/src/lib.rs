#![doc = include_str!("../README.md")]

mod error;

pub use error::FcmacError;

use std::ops::Range;

/// What a block of the flat parameter vector means; adaptive laws give each
/// kind its own learning rate (η₁ … η₃ of Eqs. (22)–(24)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[non_exhaustive]
pub enum ParamKind {
    /// Output weights: TSK consequents `p`, singleton CMAC weights, RBF output
    /// weights. Laid out output-major, then rule, then term:
    /// index `(o · n_rules + l) · n_terms + t`.
    Consequents,
    /// Receptive-field means `m` (RBF centres).
    Means,
    /// Receptive-field widths `v` (must stay positive).
    Widths,
    /// Recurrent weights of the recurrent CMAC.
    RecurrentWeights,
}

/// A contiguous block of the flat parameter vector.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ParamGroup {
    /// What the block holds.
    pub kind: ParamKind,
    /// Where it lies in [`Approximator::params`].
    pub range: Range<usize>,
}

/// A parametric function approximator `y = f(x; θ)` with exact derivatives,
/// driven by adaptive laws through this trait alone.
///
/// Scratch memory lives inside the approximator (allocated at construction),
/// so that [`Approximator::evaluate_into`] and [`Approximator::vjp_into`] do
/// not allocate.
pub trait Approximator {
    /// Input dimension `n_i`.
    fn n_inputs(&self) -> usize;
    /// Output dimension (one per joint in a manipulator controller).
    fn n_outputs(&self) -> usize;
    /// Number of receptive fields / rules `n_l`.
    fn n_rules(&self) -> usize;
    /// The flat parameter vector θ.
    fn params(&self) -> &[f64];
    /// How θ splits into groups.
    fn param_groups(&self) -> &[ParamGroup];
    /// Evaluates `y = f(x; θ)`. Recurrent approximators use their stored
    /// previous firing and do not change it (see [`Approximator::advance`]).
    fn evaluate_into(&mut self, x: &[f64], y: &mut [f64]) -> Result<(), FcmacError>;
    /// Vector–Jacobian product: writes `(∂y/∂θ)ᵀ c` at input `x` into `grad`
    /// (length `params().len()`).
    fn vjp_into(&mut self, x: &[f64], c: &[f64], grad: &mut [f64]) -> Result<(), FcmacError>;
    /// Replaces θ after validation (finite; widths positive).
    fn set_params(&mut self, theta: &[f64]) -> Result<(), FcmacError>;
    /// `θ ← θ + step`, validated like [`Approximator::set_params`]; on error θ is unchanged.
    fn apply_step(&mut self, step: &[f64]) -> Result<(), FcmacError>;
    /// Shifts the firing computed by the last evaluation into the recurrent
    /// memory (no-op for static approximators).
    fn advance(&mut self) {}
    /// Clears recurrent memory (no-op for static approximators).
    fn reset_state(&mut self) {}
}
