//! The `[sweep]` table: Monte Carlo distributions of scenario values, and
//! the drawn scenario of one sample.
//!
//!
//! # The `[sweep]` table
//!
//! ```toml
//! [sweep]
//! controllers = ["pd", "tfcmac"]     # optional; default: every controller
//! [[sweep.params]]
//! key = "plant.model.two_link.m2"    # dotted key path of a number in the scenario
//! dist = { uniform = [1.8, 2.8] }    # or { normal = [mean, std] }
//! [[sweep.params]]
//! key = "initial_state.q[0]"
//! dist = { normal = [0.09, 0.01] }
//! ```
//!
//! `params` must not be empty; `uniform = [lo, hi]` needs `lo < hi`,
//! `normal = [mean, std]` needs `std > 0`; every `key` must name an existing
//! floating-point value of the scenario (checked when the file is loaded).
//!
//! Sample `i` draws its values from a [`SplitMix64`] seeded with
//! [`sample_seed`]`(seed, i)`, in the order of `params` ([`draw_sample`]);
//! running the samples is the build layer's `sweep`.

use serde::{Deserialize, Serialize};

use super::{Scenario, ScenarioSpec};
use crate::SimError;
use crate::engine::SplitMix64;

/// The `[sweep]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// Controllers to run; empty means every controller of the scenario.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub controllers: Vec<String>,
    /// The drawn parameters.
    pub params: Vec<SweepParam>,
}

/// One drawn parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepParam {
    /// Dotted key path of a number in the scenario (`initial_state.q[0]`).
    pub key: String,
    /// Its distribution.
    pub dist: Distribution,
}

/// A distribution of one parameter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Distribution {
    /// Uniform on `[lo, hi)`.
    Uniform([f64; 2]),
    /// Normal with `[mean, std]`.
    Normal([f64; 2]),
}

impl Distribution {
    /// Draws one value.
    pub fn draw(&self, rng: &mut SplitMix64) -> f64 {
        match *self {
            Self::Uniform([lo, hi]) => lo + (hi - lo) * rng.uniform(),
            Self::Normal([m, s]) => m + s * rng.normal(),
        }
    }
}

/// The seed of sample `index` of a sweep with master seed `seed`.
pub fn sample_seed(seed: u64, index: usize) -> u64 {
    let mut a = SplitMix64::new(seed);
    let s = a.next_u64();
    SplitMix64::new(s ^ (index as u64).wrapping_mul(0xD1B5_4A32_D192_ED03)).next_u64()
}

/// Checks the `[sweep]` table against the scenario; errors name the key.
pub(crate) fn validate(sw: &SweepSpec, scn: &ScenarioSpec) -> Result<(), SimError> {
    if sw.params.is_empty() {
        return Err(SimError::invalid(
            "sweep.params",
            "is empty: give at least one parameter to draw",
        ));
    }
    for (i, c) in sw.controllers.iter().enumerate() {
        if scn.controller(c).is_err() {
            return Err(SimError::invalid(
                format!("sweep.controllers[{i}]"),
                format!(
                    "no controller named `{c}` (available: {})",
                    scn.controller_names().join(", ")
                ),
            ));
        }
    }
    let mut base = scn.clone();
    base.sweep = None;
    let mut value = toml::Value::try_from(&base)?;
    for (i, p) in sw.params.iter().enumerate() {
        let key = format!("sweep.params[{i}]");
        let finite = |which: &str, i: usize, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(SimError::invalid(
                    format!("{key}.dist.{which}[{i}]"),
                    format!("must be finite, got {v}"),
                ))
            }
        };
        match p.dist {
            Distribution::Uniform([lo, hi]) => {
                finite("uniform", 0, lo)?;
                finite("uniform", 1, hi)?;
                if lo >= hi {
                    return Err(SimError::invalid(
                        format!("{key}.dist.uniform"),
                        format!("needs lo < hi, got [{lo}, {hi}] (an empty range)"),
                    ));
                }
            }
            Distribution::Normal([m, s]) => {
                finite("normal", 0, m)?;
                if !(s.is_finite() && s > 0.0) {
                    return Err(SimError::invalid(
                        format!("{key}.dist.normal[1]"),
                        format!("needs a finite std > 0, got {s}"),
                    ));
                }
            }
        }
        set_path(&mut value, &p.key, 0.0)
            .map_err(|r| SimError::invalid(format!("{key}.key"), r))?;
    }
    Ok(())
}

/// Sets the float at dotted path `path` (`a.b[2].c`) of `v`.
fn set_path(v: &mut toml::Value, path: &str, x: f64) -> Result<(), String> {
    let mut cur = v;
    if path.is_empty() {
        return Err("is empty".to_owned());
    }
    for seg in path.split('.') {
        let (name, idx) = match seg.split_once('[') {
            Some((n, rest)) => {
                let i = rest
                    .strip_suffix(']')
                    .and_then(|s| s.parse::<usize>().ok())
                    .ok_or_else(|| format!("`{path}`: bad index in `{seg}`"))?;
                (n, Some(i))
            }
            None => (seg, None),
        };
        cur = cur
            .as_table_mut()
            .and_then(|t| t.get_mut(name))
            .ok_or_else(|| format!("`{path}`: the scenario has no key `{name}` here"))?;
        if let Some(i) = idx {
            cur = cur
                .as_array_mut()
                .and_then(|a| a.get_mut(i))
                .ok_or_else(|| format!("`{path}`: `{name}` has no entry [{i}]"))?;
        }
    }
    match cur {
        toml::Value::Float(f) => {
            *f = x;
            Ok(())
        }
        other => Err(format!(
            "`{path}` is a {}, not a floating-point number",
            other.type_str()
        )),
    }
}

/// The scenario of sample `index` and its drawn values.
pub fn draw_sample(
    scn: &Scenario,
    sw: &SweepSpec,
    seed: u64,
    index: usize,
) -> Result<(Result<Scenario, SimError>, Vec<f64>), SimError> {
    let s = sample_seed(seed, index);
    let mut rng = SplitMix64::new(s);
    let values: Vec<f64> = sw.params.iter().map(|p| p.dist.draw(&mut rng)).collect();
    let mut base = scn.spec().clone();
    base.sweep = None;
    let mut v = toml::Value::try_from(&base)?;
    for (p, x) in sw.params.iter().zip(&values) {
        set_path(&mut v, &p.key, *x).map_err(|r| SimError::invalid("sweep.params.key", r))?;
    }
    let drawn = v
        .try_into::<ScenarioSpec>()
        .map_err(|e| SimError::invalid("sweep", e.to_string()))
        .map(|mut d: ScenarioSpec| {
            // After the TOML round trip: a u64 seed does not fit a TOML integer.
            if let Some(f) = &mut d.faults
                && let Some(n) = &mut f.noise
            {
                n.seed = s;
            }
            d
        })
        .and_then(Scenario::new);
    Ok((drawn, values))
}
