//! A Gaussian RBF network as used in Lewis-style neural robot control.

use serde::{Deserialize, Serialize};

use crate::core::{Core, CoreParts, Terms};
use crate::spec::{Init, check_ranges, check_width_scale, default_width_scale};
use crate::{FcmacError, check_outputs};

/// Largest number of centres a generated layout ([`RbfCentres::Grid`] or
/// [`RbfCentres::Diagonal`]) may produce.
pub const MAX_GRID_CENTRES: usize = 1 << 20;

/// Where the centres of an [`Rbf`] go.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
#[non_exhaustive]
pub enum RbfCentres {
    /// Full tensor grid, `points` per input at the cell centres
    /// `a + (k + ½)(b − a)/points`; `points^n_i` centres (at most
    /// [`MAX_GRID_CENTRES`]); width `width_scale · (b − a)/points` per input.
    Grid {
        /// Points per input.
        points: usize,
    },
    /// `count` centres (at most [`MAX_GRID_CENTRES`]) along the box diagonal: centre `l` has coordinate
    /// `a + (l + ½)(b − a)/count` in every input; width
    /// `width_scale · (b − a)/count` per input.
    Diagonal {
        /// Number of centres.
        count: usize,
    },
    /// Explicit centres (each of length `n_i`) with one common width.
    Explicit {
        /// The centres.
        centres: Vec<Vec<f64>>,
        /// Common width σ (> 0); `width_scale` multiplies it.
        width: f64,
    },
}

/// Specification of an [`Rbf`]. Defaults: `width_scale` 1.0,
/// `adaptive_centres` false, `init` zeros.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RbfSpec {
    /// `[min, max]` of every input; its length is `n_i`.
    pub ranges: Vec<[f64; 2]>,
    /// Centre placement.
    pub centres: RbfCentres,
    /// Number of outputs.
    pub n_outputs: usize,
    /// Width multiplier.
    #[serde(default = "default_width_scale")]
    pub width_scale: f64,
    /// Whether the centres are adaptive (part of θ).
    #[serde(default)]
    pub adaptive_centres: bool,
    /// Initial output weights.
    #[serde(default)]
    pub init: Init,
}

/// Explicit parameters of an [`Rbf`]; also its serialised form.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RbfParts {
    /// Input dimension.
    pub n_inputs: usize,
    /// Output dimension.
    pub n_outputs: usize,
    /// Centres `c_il`, rule-major `l · n_inputs + i`.
    pub centres: Vec<f64>,
    /// Widths `σ_il` (> 0), rule-major; fixed.
    pub widths: Vec<f64>,
    /// Output weights `w_ol` at `o · n_rules + l`.
    pub weights: Vec<f64>,
    /// Whether the centres are adaptive.
    pub adaptive_centres: bool,
}

/// Gaussian RBF network `y_o = Σ_l w_ol exp(−Σ_i ((X_i − c_il)/σ_il)²)`
/// (with equal σ this is `exp(−‖X − c_l‖²/σ²)`).
///
/// θ = `[weights]` or `[weights | centres]` (`adaptive_centres`); widths are fixed
/// and are not in θ.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "RbfParts", into = "RbfParts")]
pub struct Rbf {
    pub(crate) core: Core,
    adaptive_centres: bool,
}

impl Rbf {
    /// Builds an RBF network from a specification.
    pub fn from_spec(spec: &RbfSpec) -> Result<Self, FcmacError> {
        check_ranges(&spec.ranges)?;
        check_width_scale(spec.width_scale)?;
        check_outputs(spec.n_outputs)?;
        let n_i = spec.ranges.len();
        let (centres, widths) = match &spec.centres {
            RbfCentres::Grid { points } => {
                let p = *points;
                if p == 0 {
                    return Err(FcmacError::InvalidSpec {
                        field: "centres.points".into(),
                        value: 0.0,
                        reason: "must be at least 1",
                    });
                }
                let n_l = u32::try_from(n_i)
                    .ok()
                    .and_then(|e| p.checked_pow(e))
                    .filter(|&n| n <= MAX_GRID_CENTRES)
                    .ok_or(FcmacError::InvalidSpec {
                        field: "centres.points".into(),
                        value: p as f64,
                        reason: "points^n_inputs exceeds MAX_GRID_CENTRES",
                    })?;
                let mut c = Vec::with_capacity(n_l * n_i);
                let mut w = Vec::with_capacity(n_l * n_i);
                for l in 0..n_l {
                    let mut rest = l;
                    for &[a, b] in &spec.ranges {
                        let k = rest % p;
                        rest /= p;
                        let s = (b - a) / p as f64;
                        c.push(a + (k as f64 + 0.5) * s);
                        w.push(spec.width_scale * s);
                    }
                }
                (c, w)
            }
            RbfCentres::Diagonal { count } => {
                let n = *count;
                if n == 0 {
                    return Err(FcmacError::InvalidSpec {
                        field: "centres.count".into(),
                        value: 0.0,
                        reason: "must be at least 1",
                    });
                }
                if n > MAX_GRID_CENTRES {
                    return Err(FcmacError::InvalidSpec {
                        field: "centres.count".into(),
                        value: n as f64,
                        reason: "must be at most MAX_GRID_CENTRES (2^20 = 1048576)",
                    });
                }
                let mut c = Vec::with_capacity(n * n_i);
                let mut w = Vec::with_capacity(n * n_i);
                for l in 0..n {
                    for &[a, b] in &spec.ranges {
                        let s = (b - a) / n as f64;
                        c.push(a + (l as f64 + 0.5) * s);
                        w.push(spec.width_scale * s);
                    }
                }
                (c, w)
            }
            RbfCentres::Explicit { centres, width } => {
                if centres.is_empty() {
                    return Err(FcmacError::InvalidSpec {
                        field: "centres.centres".into(),
                        value: 0.0,
                        reason: "at least one centre is required",
                    });
                }
                let sigma = width * spec.width_scale;
                if !(sigma.is_finite() && sigma > 0.0) {
                    return Err(FcmacError::InvalidSpec {
                        field: "centres.width".into(),
                        value: *width,
                        reason: "width must be finite and positive",
                    });
                }
                let mut c = Vec::with_capacity(centres.len() * n_i);
                for (l, cl) in centres.iter().enumerate() {
                    if cl.len() != n_i {
                        return Err(FcmacError::InvalidSpec {
                            field: format!("centres.centres[{l}]"),
                            value: cl.len() as f64,
                            reason: "each centre needs n_inputs coordinates",
                        });
                    }
                    c.extend_from_slice(cl);
                }
                let w = vec![sigma; c.len()];
                (c, w)
            }
        };
        let weights = spec
            .init
            .fill("init", spec.n_outputs * (centres.len() / n_i))?;
        Self::from_parts(RbfParts {
            n_inputs: n_i,
            n_outputs: spec.n_outputs,
            centres,
            widths,
            weights,
            adaptive_centres: spec.adaptive_centres,
        })
    }

    /// Builds an RBF network from explicit parameters (validated).
    pub fn from_parts(parts: RbfParts) -> Result<Self, FcmacError> {
        Ok(Rbf {
            core: Core::new(CoreParts {
                n_i: parts.n_inputs,
                n_o: parts.n_outputs,
                terms: Terms::Constant,
                means: parts.centres,
                widths: parts.widths,
                consequents: parts.weights,
                adaptive_means: parts.adaptive_centres,
                adaptive_widths: false,
                recurrent: None,
            })?,
            adaptive_centres: parts.adaptive_centres,
        })
    }

    /// The current parameters as explicit parts (for saving).
    pub fn parts(&self) -> RbfParts {
        RbfParts {
            n_inputs: self.core.n_inputs(),
            n_outputs: self.core.n_outputs(),
            centres: self.core.means().to_vec(),
            widths: self.core.widths().to_vec(),
            weights: self.core.consequents().to_vec(),
            adaptive_centres: self.adaptive_centres,
        }
    }

    /// Whether the centres are adaptive.
    pub fn adaptive_centres(&self) -> bool {
        self.adaptive_centres
    }
}

impl TryFrom<RbfParts> for Rbf {
    type Error = FcmacError;
    fn try_from(p: RbfParts) -> Result<Self, FcmacError> {
        Self::from_parts(p)
    }
}

impl From<Rbf> for RbfParts {
    fn from(t: Rbf) -> Self {
        t.parts()
    }
}

crate::common_impl!(Rbf);
