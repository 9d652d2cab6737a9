//! Shared pieces of the specifications: input ranges, CMAC-style placement of
//! the receptive fields, and deterministic parameter initialisation.

use serde::{Deserialize, Serialize};

use crate::FcmacError;

/// Default `width_scale`: each Gaussian's width `v` equals one block size.
pub const DEFAULT_WIDTH_SCALE: f64 = 1.0;

pub(crate) fn default_width_scale() -> f64 {
    DEFAULT_WIDTH_SCALE
}

/// How output weights (consequents) are initialised.
///
/// Serialised with a `kind` tag, e.g. `{"kind": "uniform", "amplitude": 0.1, "seed": 7}`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
#[non_exhaustive]
pub enum Init {
    /// All zero (the default; the usual start of an adaptive controller).
    #[default]
    Zeros,
    /// All equal to `value`.
    Constant {
        /// The value.
        value: f64,
    },
    /// Independent draws, uniform on `[−amplitude, amplitude]`, from a
    /// SplitMix64 stream started at `seed` (deterministic, platform independent).
    Uniform {
        /// Half-width of the interval.
        amplitude: f64,
        /// Seed of the generator.
        seed: u64,
    },
}

impl Init {
    pub(crate) fn fill(&self, field: &str, n: usize) -> Result<Vec<f64>, FcmacError> {
        match *self {
            Init::Zeros => Ok(vec![0.0; n]),
            Init::Constant { value } => {
                if !value.is_finite() {
                    return Err(FcmacError::InvalidSpec {
                        field: format!("{field}.value"),
                        value,
                        reason: "must be finite",
                    });
                }
                Ok(vec![value; n])
            }
            Init::Uniform { amplitude, seed } => {
                if !(amplitude.is_finite() && amplitude >= 0.0) {
                    return Err(FcmacError::InvalidSpec {
                        field: format!("{field}.amplitude"),
                        value: amplitude,
                        reason: "must be finite and non-negative",
                    });
                }
                let mut state = seed;
                Ok((0..n)
                    .map(|_| {
                        // SplitMix64 (Steele, Lea and Flood, 2014).
                        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
                        let mut z = state;
                        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
                        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
                        z ^= z >> 31;
                        let u = (z >> 11) as f64 / (1u64 << 53) as f64; // [0, 1)
                        amplitude * (2.0 * u - 1.0)
                    })
                    .collect())
            }
        }
    }
}

/// Validates the per-input ranges: at least one, each finite with `min < max`.
pub(crate) fn check_ranges(ranges: &[[f64; 2]]) -> Result<(), FcmacError> {
    if ranges.is_empty() {
        return Err(FcmacError::InvalidSpec {
            field: "ranges".into(),
            value: 0.0,
            reason: "at least one input range is required",
        });
    }
    for (i, &[lo, hi]) in ranges.iter().enumerate() {
        if !lo.is_finite() {
            return Err(FcmacError::InvalidSpec {
                field: format!("ranges[{i}][0]"),
                value: lo,
                reason: "range bounds must be finite",
            });
        }
        if !hi.is_finite() {
            return Err(FcmacError::InvalidSpec {
                field: format!("ranges[{i}][1]"),
                value: hi,
                reason: "range bounds must be finite",
            });
        }
        if lo >= hi {
            return Err(FcmacError::InvalidSpec {
                field: format!("ranges[{i}]"),
                value: lo,
                reason: "range needs min < max",
            });
        }
    }
    Ok(())
}

pub(crate) fn check_count(field: &'static str, n: usize) -> Result<(), FcmacError> {
    if n == 0 {
        Err(FcmacError::InvalidSpec {
            field: field.into(),
            value: 0.0,
            reason: "must be at least 1",
        })
    } else {
        Ok(())
    }
}

pub(crate) fn check_width_scale(s: f64) -> Result<(), FcmacError> {
    if s.is_finite() && s > 0.0 {
        Ok(())
    } else {
        Err(FcmacError::InvalidSpec {
            field: "width_scale".into(),
            value: s,
            reason: "must be finite and positive",
        })
    }
}

/// CMAC-style placement of `n_l = layers · blocks` receptive fields.
///
/// For input `i` with range `[a, b]`, the block size is `s = (b − a)/blocks`,
/// and block `k` of layer `j` (both 0-based) has mean
/// `m_ijk = a + (k + (j + ½)/layers) · s` and width `v_ijk = width_scale · s`:
/// layer `j` is layer 0 shifted by `j/layers` of a block, and all means lie in
/// `[a + s/(2·layers), b − s/(2·layers)]`, symmetric about the range centre.
/// Rule `l = j · blocks + k` (the ordering of Eq. (14)). Returns rule-major
/// means and widths (`l · n_i + i`).
pub(crate) fn layered_placement(
    ranges: &[[f64; 2]],
    layers: usize,
    blocks: usize,
    width_scale: f64,
) -> Result<(Vec<f64>, Vec<f64>), FcmacError> {
    check_ranges(ranges)?;
    check_count("layers", layers)?;
    check_count("blocks", blocks)?;
    check_width_scale(width_scale)?;
    let n_i = ranges.len();
    let n_l = layers.checked_mul(blocks).ok_or(FcmacError::InvalidSpec {
        field: "blocks".into(),
        value: blocks as f64,
        reason: "layers · blocks overflows",
    })?;
    let mut means = Vec::with_capacity(n_l * n_i);
    let mut widths = Vec::with_capacity(n_l * n_i);
    for j in 0..layers {
        for k in 0..blocks {
            for &[a, b] in ranges {
                let s = (b - a) / blocks as f64;
                means.push(a + (k as f64 + (j as f64 + 0.5) / layers as f64) * s);
                widths.push(width_scale * s);
            }
        }
    }
    Ok((means, widths))
}
