#![doc = include_str!("../README.md")]

mod cmac;
mod core;
mod error;
mod norm;
mod per_output;
mod rbf;
mod rcmac;
mod spec;
mod tfcmac;

pub use cmac::{Cmac, CmacParts, CmacSpec};
pub use core::{ApproxWorkspace, StepRule};
pub use error::FcmacError;
pub use norm::sum_of_squares;
pub use per_output::PerOutput;
pub use rbf::{MAX_GRID_CENTRES, Rbf, RbfCentres, RbfParts, RbfSpec};
pub use rcmac::{RecurrentCmac, RecurrentCmacParts, RecurrentCmacSpec};
pub use spec::{DEFAULT_WIDTH_SCALE, Init};
pub use tfcmac::{ConsequentForm, Tfcmac, TfcmacParts, TfcmacSpec};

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
/// The model/workspace split (as in `robot-dynamics` and Pinocchio's
/// `Model`/`Data`): the approximator is the model (structure, θ, values
/// derived from θ and, for the recurrent CMAC, the recurrent memory, which is
/// dynamic state); every buffer a computation writes lives in an
/// [`ApproxWorkspace`] from [`Approximator::workspace`], allocated once and
/// passed to each call. Evaluation takes `&self`, so that
/// [`Approximator::evaluate_into`], [`Approximator::vjp_into`] and
/// [`Approximator::apply_step`] do not allocate. The workspace caches the
/// forward pass of the last evaluation for a VJP at the same input; it never
/// changes the result (any fitting workspace gives the same bits).
///
/// # Example: one gradient step on `½‖y − y*‖²`, for any approximator
///
/// ```
/// use fcmac::{ApproxWorkspace, Approximator, Tfcmac, TfcmacSpec, ConsequentForm, Init};
///
/// fn descend(
///     net: &mut dyn Approximator,
///     ws: &mut ApproxWorkspace,
///     x: &[f64],
///     target: &[f64],
///     rate: f64,
/// ) {
///     let mut y = vec![0.0; net.n_outputs()];
///     net.evaluate_into(ws, x, &mut y).unwrap();
///     let c: Vec<f64> = y.iter().zip(target).map(|(a, b)| a - b).collect();
///     let mut g = vec![0.0; net.params().len()];
///     net.vjp_into(ws, x, &c, &mut g).unwrap();
///     let step: Vec<f64> = g.iter().map(|gi| -rate * gi).collect();
///     net.apply_step(ws, &step).unwrap();
/// }
///
/// let spec = TfcmacSpec {
///     ranges: vec![[-1.0, 1.0]; 2],
///     layers: 2,
///     blocks: 3,
///     n_outputs: 1,
///     width_scale: 1.0,
///     consequent: ConsequentForm::Affine,
///     init: Init::Zeros,
/// };
/// let mut net = Tfcmac::from_spec(&spec).unwrap();
/// let mut ws = net.workspace(); // allocate once, reuse for every call
/// let (x, target) = ([0.3, -0.2], [0.5]);
/// let before = (net.evaluate(&x).unwrap()[0] - target[0]).abs();
/// for _ in 0..50 {
///     descend(&mut net, &mut ws, &x, &target, 0.5);
/// }
/// let after = (net.evaluate(&x).unwrap()[0] - target[0]).abs();
/// assert!(after < 1e-3 * before);
/// ```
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
    /// Allocates a workspace for this approximator (it also fits every
    /// approximator of the same layout).
    fn workspace(&self) -> ApproxWorkspace;
    /// Evaluates `y = f(x; θ)`. Recurrent approximators use their stored
    /// memory and do not change it (see [`Approximator::advance`]).
    fn evaluate_into(
        &self,
        ws: &mut ApproxWorkspace,
        x: &[f64],
        y: &mut [f64],
    ) -> Result<(), FcmacError>;
    /// Vector–Jacobian product: writes `(∂y/∂θ)ᵀ c` at input `x` into `grad`
    /// (length `params().len()`).
    fn vjp_into(
        &self,
        ws: &mut ApproxWorkspace,
        x: &[f64],
        c: &[f64],
        grad: &mut [f64],
    ) -> Result<(), FcmacError>;
    /// Replaces θ after validation (finite; widths positive).
    fn set_params(&mut self, theta: &[f64]) -> Result<(), FcmacError>;
    /// `θ ← θ + step`, validated like [`Approximator::set_params`]; on error
    /// θ is unchanged. The candidate θ is built in `ws`.
    fn apply_step(&mut self, ws: &mut ApproxWorkspace, step: &[f64]) -> Result<(), FcmacError>;
    /// One adaptation step in a single pass: the VJP at `x` with cotangent
    /// `c`, the step of `rule` and `θ ← θ + step`, validated as
    /// [`Approximator::apply_step`], the same bits as those three done one
    /// after the other (with the operations `rule` documents).
    ///
    /// Returns `Ok(true)` when the step was applied, and `Ok(false)` with
    /// θ unchanged when the caller must take the unfused path: always for
    /// the provided implementation, and for the networks of this crate
    /// whenever that path could report an error (which it then does).
    /// Errors: those of the input checks of [`Approximator::vjp_into`].
    fn adapt_fused(
        &mut self,
        ws: &mut ApproxWorkspace,
        x: &[f64],
        c: &[f64],
        rule: &StepRule<'_>,
    ) -> Result<bool, FcmacError> {
        let _ = (ws, x, c, rule);
        Ok(false)
    }
    /// Shifts the firing computed by the last evaluation through `ws` into
    /// the recurrent memory (no-op for static approximators).
    fn advance(&mut self, ws: &ApproxWorkspace) {
        let _ = ws;
    }
    /// Clears recurrent memory (no-op for static approximators).
    fn reset_state(&mut self) {}

    /// `Σ θ_k²`, equal bit for bit to [`sum_of_squares`]`(self.params())`
    /// (so every ‖θ‖ in the workspace is the same number). The networks of
    /// this crate keep it cached, computed in the same pass that applies a
    /// step.
    fn param_norm_squared(&self) -> f64 {
        sum_of_squares(self.params())
    }

    /// Length of θ.
    fn n_params(&self) -> usize {
        self.params().len()
    }
    /// The index range of the group of `kind`, if the approximator has one.
    fn group(&self, kind: ParamKind) -> Option<Range<usize>> {
        self.param_groups()
            .iter()
            .find(|g| g.kind == kind)
            .map(|g| g.range.clone())
    }
    /// Allocating wrapper of [`Approximator::evaluate_into`] (with a fresh
    /// workspace).
    fn evaluate(&self, x: &[f64]) -> Result<Vec<f64>, FcmacError> {
        let mut ws = self.workspace();
        let mut y = vec![0.0; self.n_outputs()];
        self.evaluate_into(&mut ws, x, &mut y)?;
        Ok(y)
    }
    /// Allocating wrapper of [`Approximator::vjp_into`] (with a fresh
    /// workspace).
    fn vjp(&self, x: &[f64], c: &[f64]) -> Result<Vec<f64>, FcmacError> {
        let mut ws = self.workspace();
        let mut g = vec![0.0; self.params().len()];
        self.vjp_into(&mut ws, x, c, &mut g)?;
        Ok(g)
    }
}

pub(crate) fn check_outputs(n: usize) -> Result<(), FcmacError> {
    if n == 0 {
        Err(FcmacError::InvalidSpec {
            field: "n_outputs".into(),
            value: 0.0,
            reason: "at least one output is required",
        })
    } else {
        Ok(())
    }
}

/// The accessors and the [`Approximator`] implementation every network shares
/// (all delegate to `self.core`).
macro_rules! common_impl {
    ($t:ty) => {
        impl $t {
            /// Consequent terms per rule and output (`1` for singleton weights).
            pub fn n_terms(&self) -> usize {
                self.core.n_terms()
            }
            /// Means / centres `m_il`, rule-major (`l · n_inputs + i`).
            pub fn means(&self) -> &[f64] {
                self.core.means()
            }
            /// Widths `v_il`, rule-major (`l · n_inputs + i`).
            pub fn widths(&self) -> &[f64] {
                self.core.widths()
            }
            /// Consequents / output weights at `(o · n_rules + l) · n_terms + t`.
            pub fn consequents(&self) -> &[f64] {
                self.core.consequents()
            }
            /// Writes the receptive-field vector `r` of Eq. (14) (length `n_rules`).
            pub fn receptive_fields_into(
                &self,
                ws: &mut $crate::ApproxWorkspace,
                x: &[f64],
                r: &mut [f64],
            ) -> Result<(), $crate::FcmacError> {
                self.core.receptive_fields_into(ws, x, r)
            }
            /// Writes `r` and the receptive-field Jacobians of Eq. (21):
            /// `r_m[l · n_i + i] = ∂r_l/∂m_il = 2 r_l F_il / v_il` and
            /// `r_v[l · n_i + i] = ∂r_l/∂v_il = 2 r_l F_il² / v_il`.
            /// These are the only non-zeros of the paper's
            /// `(n_i·n_l) × n_l` matrices (row `l · n_i + i`, column `l`): `r_l`
            /// depends on its own means and widths only.
            pub fn receptive_field_jacobians_into(
                &self,
                ws: &mut $crate::ApproxWorkspace,
                x: &[f64],
                r: &mut [f64],
                r_m: &mut [f64],
                r_v: &mut [f64],
            ) -> Result<(), $crate::FcmacError> {
                self.core.receptive_field_jacobians_into(ws, x, r, r_m, r_v)
            }
        }

        impl $crate::Approximator for $t {
            fn n_inputs(&self) -> usize {
                self.core.n_inputs()
            }
            fn n_outputs(&self) -> usize {
                self.core.n_outputs()
            }
            fn n_rules(&self) -> usize {
                self.core.n_rules()
            }
            fn params(&self) -> &[f64] {
                self.core.params()
            }
            fn param_groups(&self) -> &[$crate::ParamGroup] {
                self.core.param_groups()
            }
            fn workspace(&self) -> $crate::ApproxWorkspace {
                self.core.workspace()
            }
            fn evaluate_into(
                &self,
                ws: &mut $crate::ApproxWorkspace,
                x: &[f64],
                y: &mut [f64],
            ) -> Result<(), $crate::FcmacError> {
                self.core.evaluate_into(ws, x, y)
            }
            fn vjp_into(
                &self,
                ws: &mut $crate::ApproxWorkspace,
                x: &[f64],
                c: &[f64],
                grad: &mut [f64],
            ) -> Result<(), $crate::FcmacError> {
                self.core.vjp_into(ws, x, c, grad)
            }
            fn set_params(&mut self, theta: &[f64]) -> Result<(), $crate::FcmacError> {
                self.core.set_params(theta)
            }
            fn apply_step(
                &mut self,
                ws: &mut $crate::ApproxWorkspace,
                step: &[f64],
            ) -> Result<(), $crate::FcmacError> {
                self.core.apply_step(ws, step)
            }
            fn param_norm_squared(&self) -> f64 {
                self.core.param_norm_squared()
            }
            fn adapt_fused(
                &mut self,
                ws: &mut $crate::ApproxWorkspace,
                x: &[f64],
                c: &[f64],
                rule: &$crate::StepRule<'_>,
            ) -> Result<bool, $crate::FcmacError> {
                self.core.adapt_fused(ws, x, c, rule)
            }
            fn advance(&mut self, ws: &$crate::ApproxWorkspace) {
                self.core.advance(ws)
            }
            fn reset_state(&mut self) {
                self.core.reset_state()
            }
        }
    };
}
pub(crate) use common_impl;

/// A computation [`widest`] builds once per instruction set: [`Kernel::run`]
/// and what it inlines. Implementations mark `run` `#[inline(always)]` and
/// call only `#[inline(always)]` code on their hot path; anything they call
/// out of line runs at the x86-64 baseline.
pub(crate) trait Kernel {
    type Output;
    fn run(self) -> Self::Output;
}

#[cfg(feature = "simd")]
struct Dispatched<K>(K);

#[cfg(feature = "simd")]
impl<K: Kernel> pulp::WithSimd for Dispatched<K> {
    type Output = K::Output;
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> K::Output {
        self.0.run()
    }
}

/// Runs `k` built for the widest vector instructions this CPU offers (with
/// the default `simd` feature, through `pulp`'s run-time dispatch: AVX2 +
/// FMA where present, the x86-64 baseline otherwise).
///
/// The same bits on every path: Rust never contracts `a * b + c` into a
/// fused multiply-add, and the vector forms do each lane's IEEE operation
/// (the shipped scenarios' outputs are identical, `docs/performance.md`).
#[inline(always)]
pub(crate) fn widest<K: Kernel>(k: K) -> K::Output {
    #[cfg(feature = "simd")]
    {
        pulp::Arch::new().dispatch(Dispatched(k))
    }
    #[cfg(not(feature = "simd"))]
    {
        k.run()
    }
}

/// `k` on the instruction set `arch` (`pulp::Arch::Scalar` for the x86-64
/// baseline), for the tests that compare the two.
#[cfg(all(test, feature = "simd"))]
pub(crate) fn widest_on<K: Kernel>(arch: pulp::Arch, k: K) -> K::Output {
    arch.dispatch(Dispatched(k))
}
