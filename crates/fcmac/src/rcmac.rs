//! The recurrent CMAC (Lin, Chen and Chen, 2007).

use serde::{Deserialize, Serialize};

use crate::core::{Core, CoreParts, Terms};
use crate::spec::{Init, default_width_scale, layered_placement};
use crate::{FcmacError, check_outputs};

/// Specification of a [`RecurrentCmac`]: CMAC-style placement as in
/// [`crate::CmacSpec`], plus the initial recurrent weights.
/// Defaults: `width_scale` 1.0, `init` zeros, `recurrent_init` zeros.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecurrentCmacSpec {
    /// `[min, max]` of every input.
    pub ranges: Vec<[f64; 2]>,
    /// Number of layers `n_j`.
    pub layers: usize,
    /// Number of blocks per layer `n_k`.
    pub blocks: usize,
    /// Number of outputs.
    pub n_outputs: usize,
    /// Width as a multiple of the block size.
    #[serde(default = "default_width_scale")]
    pub width_scale: f64,
    /// Initial output weights.
    #[serde(default)]
    pub init: Init,
    /// Initial recurrent weights `wʳ`.
    #[serde(default)]
    pub recurrent_init: Init,
}

/// Explicit parameters of a [`RecurrentCmac`]; also its serialised form.
/// The recurrent memory is not part of it: a loaded network starts with
/// zero memory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecurrentCmacParts {
    /// Input dimension.
    pub n_inputs: usize,
    /// Output dimension.
    pub n_outputs: usize,
    /// Means `m_il`, rule-major.
    pub means: Vec<f64>,
    /// Widths `v_il` (> 0), rule-major.
    pub widths: Vec<f64>,
    /// Weights `w_ol` at `o · n_rules + l`.
    pub weights: Vec<f64>,
    /// Recurrent weights `wʳ_il`, rule-major.
    pub recurrent_weights: Vec<f64>,
}

/// Recurrent CMAC (Lin, Chen and Chen, 2007): each Gaussian sees
/// `X_i + μ_il(t−T) · wʳ_il`, where `μ_il(t−T)` is that Gaussian's own value at
/// the previous step; output `y_o = Σ_l w_ol r_l`.
///
/// θ = `[weights | means | widths | recurrent weights]`. The memory `μ(t−T)`
/// is the network's dynamic state (part of the model, not of the
/// [`crate::ApproxWorkspace`]): it starts at zero, is read (not written) by
/// [`crate::Approximator::evaluate_into`] and [`crate::Approximator::vjp_into`],
/// and is replaced on [`crate::Approximator::advance`]`(ws)` by the memberships
/// of this network's last evaluation through `ws` (the most recent of
/// `evaluate_into`, `vjp_into` and the receptive-field queries; zeros if `ws`
/// holds none since construction or the last reset). The derivatives hold
/// `μ(t−T)` fixed (see the crate docs).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "RecurrentCmacParts", into = "RecurrentCmacParts")]
pub struct RecurrentCmac {
    pub(crate) core: Core,
}

impl RecurrentCmac {
    /// Builds a recurrent CMAC from a specification.
    pub fn from_spec(spec: &RecurrentCmacSpec) -> Result<Self, FcmacError> {
        let (means, widths) =
            layered_placement(&spec.ranges, spec.layers, spec.blocks, spec.width_scale)?;
        check_outputs(spec.n_outputs)?;
        let n_l = spec.layers * spec.blocks;
        let weights = spec.init.fill("init", spec.n_outputs * n_l)?;
        let recurrent_weights = spec
            .recurrent_init
            .fill("recurrent_init", n_l * spec.ranges.len())?;
        Self::from_parts(RecurrentCmacParts {
            n_inputs: spec.ranges.len(),
            n_outputs: spec.n_outputs,
            means,
            widths,
            weights,
            recurrent_weights,
        })
    }

    /// Builds a recurrent CMAC from explicit parameters (validated).
    pub fn from_parts(parts: RecurrentCmacParts) -> Result<Self, FcmacError> {
        Ok(RecurrentCmac {
            core: Core::new(CoreParts {
                n_i: parts.n_inputs,
                n_o: parts.n_outputs,
                terms: Terms::Constant,
                means: parts.means,
                widths: parts.widths,
                consequents: parts.weights,
                adaptive_means: true,
                adaptive_widths: true,
                recurrent: Some(parts.recurrent_weights),
            })?,
        })
    }

    /// The current parameters as explicit parts (for saving).
    pub fn parts(&self) -> RecurrentCmacParts {
        RecurrentCmacParts {
            n_inputs: self.core.n_inputs(),
            n_outputs: self.core.n_outputs(),
            means: self.core.means().to_vec(),
            widths: self.core.widths().to_vec(),
            weights: self.core.consequents().to_vec(),
            recurrent_weights: self.core.recurrent_weights().to_vec(),
        }
    }

    /// Recurrent weights `wʳ_il`, rule-major.
    pub fn recurrent_weights(&self) -> &[f64] {
        self.core.recurrent_weights()
    }

    /// The recurrent memory `μ_il(t−T)`, rule-major.
    pub fn memory(&self) -> &[f64] {
        self.core.memory()
    }

    /// Replaces the recurrent memory (length `n_rules · n_inputs`, finite).
    pub fn set_memory(&mut self, memory: &[f64]) -> Result<(), FcmacError> {
        self.core.set_memory(memory)
    }
}

impl TryFrom<RecurrentCmacParts> for RecurrentCmac {
    type Error = FcmacError;
    fn try_from(p: RecurrentCmacParts) -> Result<Self, FcmacError> {
        Self::from_parts(p)
    }
}

impl From<RecurrentCmac> for RecurrentCmacParts {
    fn from(t: RecurrentCmac) -> Self {
        t.parts()
    }
}

crate::common_impl!(RecurrentCmac);
