//! The TSK fuzzy CMAC of Eqs. (11)–(17).

use serde::{Deserialize, Serialize};

use crate::core::{Core, CoreParts, Terms};
use crate::spec::{Init, default_width_scale, layered_placement};
use crate::{FcmacError, check_outputs};

/// The form of a TSK rule's consequent `w_l`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum ConsequentForm {
    /// Paper-literal, Eqs. (11), (15)–(16): `w_l = Σ_i p_il X_i`, no constant
    /// term; `n_terms = n_i`, term `t` multiplies `X_t`. The default.
    #[default]
    PaperLinear,
    /// First-order TSK with a constant: `w_l = p_0l + Σ_i p_il X_i`;
    /// `n_terms = n_i + 1`, **term 0 is the constant** and term `t ≥ 1`
    /// multiplies `X_{t−1}`.
    Affine,
}

impl ConsequentForm {
    fn terms(self) -> Terms {
        match self {
            ConsequentForm::PaperLinear => Terms::Linear,
            ConsequentForm::Affine => Terms::Affine,
        }
    }
}

/// Specification of a [`Tfcmac`] with CMAC-style placement (see the crate
/// docs for the exact placement rule).
///
/// Defaults: `width_scale` = [`crate::DEFAULT_WIDTH_SCALE`] (1.0, width = one
/// block), `consequent` = [`ConsequentForm::PaperLinear`], `init` = [`Init::Zeros`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TfcmacSpec {
    /// `[min, max]` of every input; its length is `n_i`.
    pub ranges: Vec<[f64; 2]>,
    /// Number of layers `n_j`.
    pub layers: usize,
    /// Number of blocks per layer `n_k`.
    pub blocks: usize,
    /// Number of outputs (one consequent matrix each).
    pub n_outputs: usize,
    /// Width of every Gaussian as a multiple of the block size.
    #[serde(default = "default_width_scale")]
    pub width_scale: f64,
    /// Consequent form.
    #[serde(default)]
    pub consequent: ConsequentForm,
    /// Initial consequents.
    #[serde(default)]
    pub init: Init,
}

/// Explicit parameters of a [`Tfcmac`]; also its serialised form.
///
/// Layouts: `means`, `widths` rule-major `l · n_inputs + i`; `consequents`
/// `(o · n_rules + l) · n_terms + t`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TfcmacParts {
    /// Input dimension `n_i`.
    pub n_inputs: usize,
    /// Output dimension.
    pub n_outputs: usize,
    /// Consequent form (fixes `n_terms`).
    pub consequent: ConsequentForm,
    /// Means `m_il`.
    pub means: Vec<f64>,
    /// Widths `v_il` (> 0).
    pub widths: Vec<f64>,
    /// Consequent parameters `p_olt`.
    pub consequents: Vec<f64>,
}

/// The TSK fuzzy CMAC (TFCMAC), Eqs. (11)–(17), with one consequent matrix
/// per output and shared receptive fields:
/// `y_o = Σ_l r_l(X) · Σ_t p_olt φ_t(X)`.
///
/// θ = `[consequents | means | widths]`, all adaptive.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "TfcmacParts", into = "TfcmacParts")]
pub struct Tfcmac {
    pub(crate) core: Core,
    form: ConsequentForm,
}

impl Tfcmac {
    /// Builds a TFCMAC from a specification.
    pub fn from_spec(spec: &TfcmacSpec) -> Result<Self, FcmacError> {
        let (means, widths) =
            layered_placement(&spec.ranges, spec.layers, spec.blocks, spec.width_scale)?;
        check_outputs(spec.n_outputs)?;
        let n_i = spec.ranges.len();
        let n_l = spec.layers * spec.blocks;
        let consequents = spec.init.fill(
            "init",
            spec.n_outputs * n_l * spec.consequent.terms().count(n_i),
        )?;
        Self::from_parts(TfcmacParts {
            n_inputs: n_i,
            n_outputs: spec.n_outputs,
            consequent: spec.consequent,
            means,
            widths,
            consequents,
        })
    }

    /// Builds a TFCMAC from explicit parameters (validated).
    pub fn from_parts(parts: TfcmacParts) -> Result<Self, FcmacError> {
        let core = Core::new(CoreParts {
            n_i: parts.n_inputs,
            n_o: parts.n_outputs,
            terms: parts.consequent.terms(),
            means: parts.means,
            widths: parts.widths,
            consequents: parts.consequents,
            adaptive_means: true,
            adaptive_widths: true,
            recurrent: None,
        })?;
        Ok(Tfcmac {
            core,
            form: parts.consequent,
        })
    }

    /// The current parameters as explicit parts (for saving).
    pub fn parts(&self) -> TfcmacParts {
        TfcmacParts {
            n_inputs: self.core.n_inputs(),
            n_outputs: self.core.n_outputs(),
            consequent: self.form,
            means: self.core.means().to_vec(),
            widths: self.core.widths().to_vec(),
            consequents: self.core.consequents().to_vec(),
        }
    }

    /// The consequent form.
    pub fn consequent_form(&self) -> ConsequentForm {
        self.form
    }
}

impl TryFrom<TfcmacParts> for Tfcmac {
    type Error = FcmacError;
    fn try_from(p: TfcmacParts) -> Result<Self, FcmacError> {
        Self::from_parts(p)
    }
}

impl From<Tfcmac> for TfcmacParts {
    fn from(t: Tfcmac) -> Self {
        t.parts()
    }
}

crate::common_impl!(Tfcmac);
