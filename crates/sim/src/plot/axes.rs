//! Axis ranges and scales: data bounds, tick labels, the logarithmic range
//! of a magnitude, and the symmetric-logarithmic axis.

use std::ops::Range;

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};

/// A symmetric-logarithmic axis: `y ↦ sign(y) · log₁₀(1 + |y| / c)`, linear
/// for `|y| ≪ c` and logarithmic for `|y| ≫ c`, continuous and odd, so a
/// signal that changes sign is drawn through zero without a break. Labelled
/// ticks sit at `0` and `±c · 10ᵏ` for `k ≥ 1` (`±c` is too close to `0` to
/// label); the light grid adds `±c` and `±2 c · 10ᵏ`, `±5 c · 10ᵏ`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct SymLog {
    lo: f64,
    hi: f64,
    c: f64,
}

impl SymLog {
    /// The axis over `lo..hi` with linear scale `c > 0`.
    pub(super) fn new(lo: f64, hi: f64, c: f64) -> Self {
        Self { lo, hi, c }
    }

    /// The axis for values `y` (any order): `c` a decade below the median
    /// magnitude (so the typical value sits in the logarithmic part, where
    /// relative differences show), the range padded by 5 % of its transformed
    /// extent.
    pub(super) fn fit(y: &[f64]) -> Self {
        let mut mags: Vec<f64> = y
            .iter()
            .map(|v| v.abs())
            .filter(|v| v.is_finite())
            .collect();
        let c = if mags.is_empty() {
            1.0
        } else {
            let mid = mags.len() / 2;
            let (_, median, _) = mags.select_nth_unstable_by(mid, f64::total_cmp);
            let mut m = *median;
            if m <= 0.0 {
                m = mags.iter().copied().fold(0.0, f64::max);
            }
            if m > 0.0 {
                10f64.powf(m.log10().floor() - 1.0)
            } else {
                1.0
            }
        };
        let (lo, hi) = bounds(y.iter().copied());
        let axis = Self::new(lo, hi, c);
        let (a, b) = (axis.forward(lo), axis.forward(hi));
        let pad = 0.05 * (b - a).max(1e-9);
        Self::new(axis.inverse(a - pad), axis.inverse(b + pad), c)
    }

    /// The linear scale `c`.
    pub(super) fn scale(&self) -> f64 {
        self.c
    }

    fn forward(&self, y: f64) -> f64 {
        y.signum() * (y.abs() / self.c).ln_1p() / std::f64::consts::LN_10
    }

    fn inverse(&self, z: f64) -> f64 {
        z.signum() * self.c * (z.abs() * std::f64::consts::LN_10).exp_m1()
    }

    /// The tick values in range: `(bold, light)`.
    fn ticks(&self) -> (Vec<f64>, Vec<f64>) {
        let inside = |v: f64| v >= self.lo && v <= self.hi;
        let (mut bold, mut light) = (Vec::new(), Vec::new());
        if inside(0.0) {
            bold.push(0.0);
        }
        let top = self.lo.abs().max(self.hi.abs()).max(self.c);
        let decades = ((top / self.c).log10().ceil() as i32).clamp(0, 40);
        for k in 0..=decades {
            let base = self.c * 10f64.powi(k);
            for sign in [-1.0, 1.0] {
                if inside(sign * base) {
                    if k == 0 {
                        light.push(sign * base);
                    } else {
                        bold.push(sign * base);
                    }
                }
                for m in [2.0, 5.0] {
                    if inside(sign * m * base) {
                        light.push(sign * m * base);
                    }
                }
            }
        }
        if bold.len() < 3 {
            bold.append(&mut light);
        }
        if bold.len() < 2 {
            bold = linear_ticks(self.lo, self.hi, 5);
        }
        bold.sort_by(f64::total_cmp);
        light.sort_by(f64::total_cmp);
        (bold, light)
    }
}

impl Ranged for SymLog {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let (a, b) = (self.forward(self.lo), self.forward(self.hi));
        let r = if b > a {
            (self.forward(*value) - a) / (b - a)
        } else {
            0.5
        };
        limit.0 + (r * f64::from(limit.1 - limit.0)).round() as i32
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        let (mut bold, light) = self.ticks();
        if hint.weight().allow_light_points() {
            bold.extend(light);
        }
        bold
    }

    fn range(&self) -> Range<f64> {
        self.lo..self.hi
    }
}

/// About `n` evenly spaced round values (1, 2 or 5 times a power of ten)
/// covering `lo..hi`.
fn linear_ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let span = hi - lo;
    if span.is_nan() || span <= 0.0 || !span.is_finite() {
        return vec![lo];
    }
    let raw = span / n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let mut v = (lo / step).ceil() * step;
    let mut out = Vec::new();
    while v <= hi && out.len() < 4 * n + 2 {
        out.push(if v.abs() < 1e-12 * step { 0.0 } else { v });
        v += step;
    }
    out
}

/// Whole decades `(lo, hi)` around the positive values of `y` for a
/// logarithmic axis: the top decade holds the largest value; the bottom is
/// the decade of the `floor_quantile` quantile (so that the brief dips of a
/// magnitude through zero do not stretch the axis), never below `min`.
pub(super) fn log_range(y: &[f64], floor_quantile: f64, min: f64) -> (f64, f64) {
    let mut pos: Vec<f64> = y
        .iter()
        .copied()
        .filter(|v| *v > 0.0 && v.is_finite())
        .collect();
    if pos.is_empty() {
        return (min, min * 10.0);
    }
    let k = ((pos.len() - 1) as f64 * floor_quantile.clamp(0.0, 1.0)).round() as usize;
    let (_, q, _) = pos.select_nth_unstable_by(k, f64::total_cmp);
    let lo = q.max(min);
    let hi = pos.iter().copied().fold(lo, f64::max);
    decades(lo, hi)
}

/// The whole decades around `lo..hi` (`0 < lo ≤ hi`), at least one, widened
/// by a hair so that the end decades get their tick despite rounding in
/// `10^k`.
pub(super) fn decades(lo: f64, hi: f64) -> (f64, f64) {
    let a = lo.log10().floor();
    let b = hi.log10().ceil().max(a + 1.0);
    (10f64.powf(a) * (1.0 - 1e-9), 10f64.powf(b) * (1.0 + 1e-9))
}

/// Tick labels: plain decimals in a sensible range, scientific otherwise.
pub(super) fn format_tick(v: f64) -> String {
    let a = v.abs();
    // Ticks near zero carry rounding noise (1.4e-17): they are zero.
    if a < 1e-12 {
        "0".to_owned()
    } else if !(1e-3..1e4).contains(&a) {
        format!("{v:.1e}")
    } else {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_owned()
    }
}

/// Smallest and largest value, widened when they coincide so that a range is
/// never empty; `(0, 1)` when there is no finite value.
pub(super) fn bounds(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() || !hi.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo <= 1e-12 * lo.abs().max(hi.abs()).max(1e-300) {
        let w = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        return (lo - w, hi + w);
    }
    (lo, hi)
}
