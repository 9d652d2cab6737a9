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
//! [[sweep.params]]
//! key = "plant.model.two_link.m1"
//! dist = { normal = [0.8, 0.3] }
//! truncate = [0.2, 1.4]              # optional: draws outside are redrawn
//! ```
//!
//! `params` must not be empty; `uniform = [lo, hi]` needs `lo < hi`,
//! `normal = [mean, std]` needs `std > 0`; every `key` must name an existing
//! floating-point value of the scenario (checked when the file is loaded).
//!
//! # Every value a distribution can draw is a valid scenario
//!
//! A sweep that draws a value the scenario refuses (a negative mass from a
//! normal) would count a bad input as a controller failure, so such a sweep
//! is refused when the file is loaded (`sim check` reports it), naming
//! `sweep.params[i].dist` and the value. The *support* of a parameter, the
//! values [`Distribution::draw`] can return, is
//!
//! - `uniform = [lo, hi]`: `[lo, hi]`;
//! - `normal = [mean, std]`: `[mean − z·std, mean + z·std]` with
//!   `z` = [`NORMAL_MAX_Z`] ≈ 8.57, the largest magnitude the Box–Muller
//!   generator can return (its uniform has 53 bits, so `−2 ln u ≤ 106 ln 2`);
//!
//! intersected with `truncate = [lo, hi]` when given. The scenario is
//! checked with the parameter at both ends of its support and at
//! [`SUPPORT_PROBES`] points between them (every check of a single value in
//! the scenario is an interval: a positivity, a bound, an ordering, so this
//! finds every refused value). A normal on a quantity that must stay
//! positive therefore needs a `truncate`; a draw outside `truncate` is
//! redrawn from the same generator (rejection sampling, still a pure
//! function of the seed), and a `truncate` that keeps less than 1 % of the
//! distribution is refused (it would be a different distribution, better
//! written as a uniform).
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
    /// Optional `[lo, hi]`: draws outside it are redrawn (a truncated
    /// distribution; see the module docs).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub truncate: Option<[f64; 2]>,
}

impl SweepParam {
    /// An untruncated parameter.
    pub fn new(key: impl Into<String>, dist: Distribution) -> Self {
        Self {
            key: key.into(),
            dist,
            truncate: None,
        }
    }

    /// Draws one value of this parameter: [`Distribution::draw`], redrawn
    /// while outside `truncate` (at most [`MAX_REDRAWS`] times; validation
    /// keeps at least 1 % of the distribution, so the limit is reached with
    /// probability below `0.99^10000 ≈ 1e-44`).
    pub fn draw(&self, rng: &mut SplitMix64) -> Result<f64, SimError> {
        let Some([lo, hi]) = self.truncate else {
            return Ok(self.dist.draw(rng));
        };
        for _ in 0..MAX_REDRAWS {
            let x = self.dist.draw(rng);
            if (lo..=hi).contains(&x) {
                return Ok(x);
            }
        }
        Err(SimError::invalid(
            "sweep.params.truncate",
            format!(
                "`{}`: no draw fell in [{lo}, {hi}] in {MAX_REDRAWS} tries",
                self.key
            ),
        ))
    }

    /// The values [`SweepParam::draw`] can return, `[lo, hi]` (module docs).
    pub fn support(&self) -> [f64; 2] {
        let [a, b] = self.dist.support();
        match self.truncate {
            Some([lo, hi]) => [a.max(lo), b.min(hi)],
            None => [a, b],
        }
    }
}

/// The largest `|z|` the standard normal generator can return:
/// `sqrt(2 · 53 · ln 2)`, at the smallest uniform `2⁻⁵³` of `1 − u` and
/// `|cos| = 1`.
pub const NORMAL_MAX_Z: f64 = 8.571_674_348_652_905;

/// Interior points, besides both ends, at which validation checks the
/// scenario for each parameter.
pub const SUPPORT_PROBES: usize = 7;

/// Redraws of a truncated parameter before giving up ([`SweepParam::draw`]).
pub const MAX_REDRAWS: usize = 10_000;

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

    /// The values [`Distribution::draw`] can return, as a closed interval
    /// (module docs).
    pub fn support(&self) -> [f64; 2] {
        match *self {
            Self::Uniform([lo, hi]) => [lo, hi],
            Self::Normal([m, s]) => [m - NORMAL_MAX_Z * s, m + NORMAL_MAX_Z * s],
        }
    }

    /// The probability of `[lo, hi]` under the distribution.
    fn mass_in(&self, [lo, hi]: [f64; 2]) -> f64 {
        match *self {
            Self::Uniform([a, b]) => ((hi.min(b) - lo.max(a)) / (b - a)).max(0.0),
            Self::Normal([m, s]) => (normal_cdf((hi - m) / s) - normal_cdf((lo - m) / s)).max(0.0),
        }
    }
}

/// The standard normal distribution function, from the complementary error
/// function of Abramowitz and Stegun 7.1.26 (absolute error below 1.5e-7,
/// ample for the 1 % acceptance check it serves).
fn normal_cdf(z: f64) -> f64 {
    let x = z.abs() / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.327_591_1 * x);
    let poly = t
        * (0.254_829_592
            + t * (-0.284_496_736
                + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    let erfc = poly * (-x * x).exp();
    if z >= 0.0 {
        1.0 - 0.5 * erfc
    } else {
        0.5 * erfc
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
    let value = toml::Value::try_from(&base)?;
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
        set_path(&mut value.clone(), &p.key, 0.0)
            .map_err(|r| SimError::invalid(format!("{key}.key"), r))?;
        if let Some([lo, hi]) = p.truncate {
            finite("truncate", 0, lo)?;
            finite("truncate", 1, hi)?;
            let kept = p.dist.mass_in([lo, hi]);
            if !(lo < hi && kept >= 0.01) {
                return Err(SimError::invalid(
                    format!("{key}.truncate"),
                    format!(
                        "[{lo}, {hi}] keeps {:.3} % of the distribution; it must be an interval \
                         keeping at least 1 % (write a uniform instead)",
                        100.0 * kept
                    ),
                ));
            }
        }
        check_support(&value, p, &key)?;
    }
    Ok(())
}

/// Checks the scenario with parameter `p` at both ends of its support and
/// at [`SUPPORT_PROBES`] points between them (module docs).
fn check_support(base: &toml::Value, p: &SweepParam, key: &str) -> Result<(), SimError> {
    let [lo, hi] = p.support();
    let probes = SUPPORT_PROBES + 1;
    for k in 0..=probes {
        let x = lo + (hi - lo) * (k as f64 / probes as f64);
        let mut v = base.clone();
        set_path(&mut v, &p.key, x).map_err(|r| SimError::invalid(format!("{key}.key"), r))?;
        let refused = match v.try_into::<ScenarioSpec>() {
            Ok(spec) => spec.check().err().map(|e| e.to_string()),
            Err(e) => Some(e.to_string()),
        };
        if let Some(why) = refused {
            let reach = match p.dist {
                Distribution::Normal(_) => {
                    format!(" (a normal reaches mean ± {NORMAL_MAX_Z:.2} std)")
                }
                Distribution::Uniform(_) => String::new(),
            };
            return Err(SimError::invalid(
                format!("{key}.dist"),
                format!(
                    "can draw `{}` = {x}{reach}, which the scenario refuses ({why}); narrow the \
                     distribution or add `truncate = [lo, hi]` inside the valid values",
                    p.key
                ),
            ));
        }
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
///
/// Validation makes every drawable value valid (module docs), so a refused
/// drawn scenario is an error of the sweep, naming the sample and its
/// values, and never a failed run of a controller.
pub fn draw_sample(
    scn: &Scenario,
    sw: &SweepSpec,
    seed: u64,
    index: usize,
) -> Result<(Scenario, Vec<f64>), SimError> {
    let s = sample_seed(seed, index);
    let mut rng = SplitMix64::new(s);
    let values = sw
        .params
        .iter()
        .map(|p| p.draw(&mut rng))
        .collect::<Result<Vec<f64>, SimError>>()?;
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
        .and_then(Scenario::new)
        .map_err(|e| {
            SimError::invalid(
                "sweep",
                format!("sample {index} drew {values:?}, which the scenario refuses: {e}"),
            )
        })?;
    Ok((drawn, values))
}

#[cfg(test)]
#[allow(clippy::float_cmp)] // exact values are the point of these tests
mod tests {
    use super::*;

    #[test]
    fn the_normal_generator_cannot_exceed_normal_max_z() {
        assert!((NORMAL_MAX_Z - (106.0 * std::f64::consts::LN_2).sqrt()).abs() < 1e-14);
        // The extreme: the smallest `1 − u` (u's largest value) and cos = 1.
        let u1 = 1.0 - (((1u64 << 53) - 1) as f64 / (1u64 << 53) as f64);
        assert_eq!(u1, 2f64.powi(-53));
        assert!(((-2.0 * u1.ln()).sqrt() - NORMAL_MAX_Z).abs() < 1e-12);
        let mut rng = SplitMix64::new(7);
        assert!((0..100_000).all(|_| rng.normal().abs() <= NORMAL_MAX_Z));
    }

    #[test]
    fn the_normal_cdf_matches_known_values() {
        for (z, p) in [
            (0.0, 0.5),
            (1.0, 0.841_344_746),
            (-1.96, 0.024_997_895),
            (3.0, 0.998_650_102),
        ] {
            assert!((normal_cdf(z) - p).abs() < 2e-7, "{z}");
        }
    }

    #[test]
    fn a_truncated_draw_stays_inside_and_is_a_function_of_the_seed() {
        let mut p = SweepParam::new("x", Distribution::Normal([0.0, 1.0]));
        p.truncate = Some([0.5, 2.0]);
        assert_eq!(p.support(), [0.5, 2.0]);
        let draw = |seed| {
            let mut rng = SplitMix64::new(seed);
            (0..1000)
                .map(|_| p.draw(&mut rng).unwrap())
                .collect::<Vec<_>>()
        };
        let a = draw(3);
        assert!(a.iter().all(|x| (0.5..=2.0).contains(x)));
        assert_eq!(a, draw(3));
        // An impossible truncation gives up with an error, never loops.
        p.truncate = Some([50.0, 60.0]);
        assert!(p.draw(&mut SplitMix64::new(1)).is_err());
    }
}
