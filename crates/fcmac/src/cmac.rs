//! The singleton-weight CMAC (Lin and Peng, 2004).

use serde::{Deserialize, Serialize};

use crate::core::{Core, CoreParts, Terms};
use crate::spec::{Init, default_width_scale, layered_placement};
use crate::{FcmacError, check_outputs};

/// Specification of a [`Cmac`]: the same CMAC-style placement as
/// [`crate::TfcmacSpec`]. Defaults: `width_scale` 1.0, `init` zeros.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CmacSpec {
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
    /// Initial weights.
    #[serde(default)]
    pub init: Init,
}

/// Explicit parameters of a [`Cmac`]; also its serialised form.
/// `weights[o · n_rules + l]`; means and widths rule-major.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CmacParts {
    /// Input dimension.
    pub n_inputs: usize,
    /// Output dimension.
    pub n_outputs: usize,
    /// Means `m_il`.
    pub means: Vec<f64>,
    /// Widths `v_il` (> 0).
    pub widths: Vec<f64>,
    /// Weights `w_ol`.
    pub weights: Vec<f64>,
}

/// Singleton-weight CMAC with Gaussian receptive fields (Lin and Peng, 2004):
/// `y_o = Σ_l w_ol r_l(X)`; weights, means and widths adaptive.
///
/// θ = `[weights | means | widths]`; `n_terms = 1`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "CmacParts", into = "CmacParts")]
pub struct Cmac {
    pub(crate) core: Core,
}

impl Cmac {
    /// Builds a CMAC from a specification.
    pub fn from_spec(spec: &CmacSpec) -> Result<Self, FcmacError> {
        let (means, widths) =
            layered_placement(&spec.ranges, spec.layers, spec.blocks, spec.width_scale)?;
        check_outputs(spec.n_outputs)?;
        let weights = spec
            .init
            .fill("init", spec.n_outputs * spec.layers * spec.blocks)?;
        Self::from_parts(CmacParts {
            n_inputs: spec.ranges.len(),
            n_outputs: spec.n_outputs,
            means,
            widths,
            weights,
        })
    }

    /// Builds a CMAC from explicit parameters (validated).
    pub fn from_parts(parts: CmacParts) -> Result<Self, FcmacError> {
        Ok(Cmac {
            core: Core::new(CoreParts {
                n_i: parts.n_inputs,
                n_o: parts.n_outputs,
                terms: Terms::Constant,
                means: parts.means,
                widths: parts.widths,
                consequents: parts.weights,
                adaptive_means: true,
                adaptive_widths: true,
                recurrent: None,
            })?,
        })
    }

    /// The current parameters as explicit parts (for saving).
    pub fn parts(&self) -> CmacParts {
        CmacParts {
            n_inputs: self.core.n_inputs(),
            n_outputs: self.core.n_outputs(),
            means: self.core.means().to_vec(),
            widths: self.core.widths().to_vec(),
            weights: self.core.consequents().to_vec(),
        }
    }
}

impl TryFrom<CmacParts> for Cmac {
    type Error = FcmacError;
    fn try_from(p: CmacParts) -> Result<Self, FcmacError> {
        Self::from_parts(p)
    }
}

impl From<Cmac> for CmacParts {
    fn from(t: Cmac) -> Self {
        t.parts()
    }
}

crate::common_impl!(Cmac);
