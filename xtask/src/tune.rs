//! Equal-effort tuning of the free parameters: the same deterministic
//! search, budget and objective for every controller.
//!
//! Each free parameter is an [`Axis`], a positive range searched on a log
//! scale, an integer range, or a categorical choice (the NN input). The
//! candidates are the scenario's current point, the current point under each
//! other categorical choice, and then the first points of a Halton sequence
//! (bases 2, 3, 5, 7, …) mapped into the box of axes: a space-filling, seed-free and therefore
//! reproducible design whose size does not depend on how many parameters a
//! controller has, so every controller gets exactly `budget` closed-loop runs.

use serde::{Deserialize, Serialize};

use crate::format::significant;

/// Significant digits of a continuous parameter value in the tuning tables.
const VALUE_DIGITS: usize = 5;

/// One free parameter and the range searched.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct Axis {
    /// Dotted name in the scenario (for example `rates.eta1`).
    pub(crate) name: String,
    /// Lower end of the range (> 0).
    pub(crate) lo: f64,
    /// Upper end of the range (≥ `lo`).
    pub(crate) hi: f64,
    /// Whether the parameter is an integer (layers, blocks): candidates are
    /// rounded.
    pub(crate) integer: bool,
    /// For a categorical parameter (the NN input), the name of each value
    /// `0, 1, …`; the axis is then an integer axis on `[0, len − 1]`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub(crate) choices: Vec<String>,
}

impl Axis {
    /// A continuous axis on `[lo, hi]`, searched on a log scale.
    pub(crate) fn log(name: &str, lo: f64, hi: f64) -> Self {
        Self {
            name: name.to_owned(),
            lo,
            hi,
            integer: false,
            choices: Vec::new(),
        }
    }

    /// A categorical axis: an equal share of the design for each of `choices`.
    pub(crate) fn categorical(name: &str, choices: &[&str]) -> Self {
        Self {
            name: name.to_owned(),
            lo: 0.0,
            hi: (choices.len().max(1) - 1) as f64,
            integer: true,
            choices: choices.iter().map(|c| (*c).to_owned()).collect(),
        }
    }

    /// The name of the value `v` of a categorical axis.
    pub(crate) fn choice(&self, v: f64) -> Option<&str> {
        self.choices
            .get(v.round().max(0.0) as usize)
            .map(String::as_str)
    }

    /// The value `v` as the tables show it: a categorical axis's choice
    /// name, an integer axis's integer, otherwise [`VALUE_DIGITS`]
    /// significant digits. A value that is not what the axis holds (an
    /// index beyond the choices, a fraction on an integer axis) is shown as
    /// the number it is.
    pub(crate) fn display(&self, v: f64) -> String {
        if !self.choices.is_empty()
            && let Some(c) = self.choice(v).filter(|_| v.fract() == 0.0 && v >= 0.0)
        {
            return c.to_owned();
        }
        if self.integer && v.fract() == 0.0 && v.abs() < 1e15 {
            return format!("{}", v as i64);
        }
        significant(v, VALUE_DIGITS)
    }

    /// An integer axis on `[lo, hi]`.
    pub(crate) fn int(name: &str, lo: usize, hi: usize) -> Self {
        Self {
            name: name.to_owned(),
            lo: lo as f64,
            hi: hi as f64,
            integer: true,
            choices: Vec::new(),
        }
    }

    /// The value at `u ∈ [0, 1)` of the axis.
    fn at(&self, u: f64) -> f64 {
        if self.integer {
            // Equal share of [0, 1) for every integer in the range.
            let n = (self.hi - self.lo).round() + 1.0;
            (self.lo + (u * n).floor()).min(self.hi)
        } else {
            (self.lo.ln() + u * (self.hi.ln() - self.lo.ln())).exp()
        }
    }
}

/// One evaluated candidate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct Candidate {
    /// Parameter values, in the order of the axes.
    pub(crate) values: Vec<f64>,
    /// RMSE of joints 1 and 2 (rad); `None` when the run failed (diverged,
    /// invalid scenario), with the reason.
    pub(crate) rmse_q: Option<[f64; 2]>,
    /// Why the run failed, if it did.
    pub(crate) failure: Option<String>,
    /// The robust objective's score (`--objective robust` only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) robust: Option<RobustScore>,
    /// Peak `|τ_j|` of the run (N·m), for the nominal search's Pareto
    /// figure (`cargo xtask tune --record-torques` adds it to a record).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) peak_tau: Option<Vec<f64>>,
}

/// How a candidate did on the robust set (`crate::tune_robust`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct RobustScore {
    /// The worst ratio over the runs of the set of `RMSE(q₁) + RMSE(q₂)`
    /// to the exact-model computed torque's on the same run.
    pub(crate) worst: f64,
    /// The run that gave it.
    pub(crate) worst_run: String,
    /// The median of that ratio over the runs, for the report.
    pub(crate) median: f64,
    /// Peak `|τ_j|` of the nominal run (N·m).
    pub(crate) peak_tau: Vec<f64>,
    /// Samples at which any run's commanded torque was clipped.
    pub(crate) saturated: usize,
}

impl Candidate {
    /// The objective: the sum of the two joints' position RMSE (rad), or
    /// under the robust objective its worst value over the robust set;
    /// infinite for an infeasible candidate (a failed run).
    pub(crate) fn objective(&self) -> f64 {
        if self.failure.is_some() {
            return f64::INFINITY;
        }
        match &self.robust {
            Some(r) => r.worst,
            None => self.rmse_q.map_or(f64::INFINITY, |r| r[0] + r[1]),
        }
    }
}

/// The search of one controller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct Search {
    /// Controller name in the scenario.
    pub(crate) controller: String,
    /// The free parameters searched.
    pub(crate) axes: Vec<Axis>,
    /// Every candidate, in evaluation order; the first is the scenario's
    /// point before tuning.
    pub(crate) candidates: Vec<Candidate>,
    /// Index of the chosen candidate (lowest objective; the earliest wins a tie).
    pub(crate) best: usize,
}

impl Search {
    /// The chosen candidate.
    pub(crate) fn chosen(&self) -> &Candidate {
        &self.candidates[self.best]
    }

    /// Index of the candidate the search would have chosen with only its
    /// first `n` candidates (the same rule: lowest objective, earliest on a
    /// tie). The design of a larger budget extends the design of a smaller
    /// one from the same start ([`design`]), so this is the choice of the
    /// smaller budget. `n` beyond the number of candidates means all of
    /// them.
    pub(crate) fn best_of_first(&self, n: usize) -> usize {
        best_index(&self.candidates[..n.min(self.candidates.len())])
    }
}

/// The lowest objective's index; the earliest wins a tie (0 when empty).
fn best_index(candidates: &[Candidate]) -> usize {
    candidates.iter().enumerate().fold(0, |best, (i, c)| {
        if c.objective() < candidates[best].objective() {
            i
        } else {
            best
        }
    })
}

/// The record of a whole `cargo xtask tune`, committed as
/// `xtask/tuning-record.json` and shown in the report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct TuningRecord {
    /// Closed-loop runs per controller.
    pub(crate) budget: usize,
    /// What is minimised.
    pub(crate) objective: String,
    /// How the candidates were chosen.
    pub(crate) design: String,
    /// One search per controller.
    pub(crate) searches: Vec<Search>,
}

/// The `k`-th prime, for the Halton bases.
fn prime(k: usize) -> u64 {
    const PRIMES: [u64; 16] = [2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37, 41, 43, 47, 53];
    PRIMES[k % PRIMES.len()]
}

/// The radical inverse of `i` in `base` (van der Corput), in `[0, 1)`.
fn radical_inverse(mut i: u64, base: u64) -> f64 {
    let mut f = 1.0;
    let mut r = 0.0;
    let b = base as f64;
    while i > 0 {
        f /= b;
        r += f * (i % base) as f64;
        i /= base;
    }
    r
}

/// The candidate points: `start` first, then `start` with each categorical
/// axis set to each of its other choices, then Halton points `1, 2, …`
/// (index 0 of the sequence is the box's corner and is skipped).
pub(crate) fn design(axes: &[Axis], start: &[f64], budget: usize) -> Vec<Vec<f64>> {
    assert_eq!(axes.len(), start.len(), "one start value per axis");
    let mut points = Vec::with_capacity(budget);
    if budget == 0 {
        return points;
    }
    points.push(start.to_vec());
    // The current point under every other choice of each categorical axis,
    // so that a choice is not judged only at Halton points while the other
    // keeps its tuned values.
    for (k, axis) in axes.iter().enumerate() {
        for c in 0..axis.choices.len() {
            let v = c as f64;
            if points.len() < budget && v.to_bits() != start[k].to_bits() {
                let mut p = start.to_vec();
                p[k] = v;
                points.push(p);
            }
        }
    }
    let mut i = 1u64;
    while points.len() < budget {
        let p = axes
            .iter()
            .enumerate()
            .map(|(k, axis)| axis.at(radical_inverse(i, prime(k))))
            .collect();
        points.push(p);
        i += 1;
    }
    points
}

/// Runs the search: evaluates every design point with `evaluate` (which
/// returns the two joints' RMSE or why the run failed) and picks the lowest
/// objective.
pub(crate) fn search(
    controller: &str,
    axes: Vec<Axis>,
    start: &[f64],
    budget: usize,
    mut evaluate: impl FnMut(&[f64]) -> Result<[f64; 2], String>,
) -> Search {
    let candidates: Vec<Candidate> = design(&axes, start, budget)
        .into_iter()
        .map(|values| match evaluate(&values) {
            Ok(r) if r.iter().all(|v| v.is_finite()) => Candidate {
                values,
                rmse_q: Some(r),
                failure: None,
                robust: None,
                peak_tau: None,
            },
            Ok(_) => Candidate {
                values,
                rmse_q: None,
                failure: Some("non-finite RMSE".to_owned()),
                robust: None,
                peak_tau: None,
            },
            Err(why) => Candidate {
                values,
                rmse_q: None,
                failure: Some(why),
                robust: None,
                peak_tau: None,
            },
        })
        .collect();
    from_candidates(controller, axes, candidates)
}

/// The search of `controller` over already evaluated `candidates` (in the
/// design's order): the lowest objective wins, the earliest on a tie.
pub(crate) fn from_candidates(
    controller: &str,
    axes: Vec<Axis>,
    candidates: Vec<Candidate>,
) -> Search {
    let best = best_index(&candidates);
    Search {
        controller: controller.to_owned(),
        axes,
        candidates,
        best,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_show_as_choices_integers_and_significant_digits() {
        let input = Axis::categorical("input", &["lewis", "state"]);
        let layers = Axis::int("approximator.layers", 2, 8);
        let rate = Axis::log("rates.means", 1e-4, 1.0);
        assert_eq!(input.display(0.0), "lewis");
        assert_eq!(input.display(1.0), "state");
        assert_eq!(
            input.display(2.0),
            "2",
            "an index past the choices is a number"
        );
        assert_eq!(input.display(0.5), "0.5");
        assert_eq!(layers.display(4.0), "4");
        assert_eq!(layers.display(4.5), "4.5");
        assert_eq!(rate.display(0.10288348789230456), "0.10288");
        assert_eq!(rate.display(11658.830694272143), "11659");
        assert_eq!(rate.display(0.00014454), "0.00014454");
        for v in [layers.display(4.0), rate.display(4.0)] {
            assert!(!v.contains('e'), "{v}");
        }
    }

    #[test]
    fn radical_inverse_matches_hand_values() {
        assert!((radical_inverse(1, 2) - 0.5).abs() < 1e-15);
        assert!((radical_inverse(3, 2) - 0.75).abs() < 1e-15);
        assert!((radical_inverse(5, 3) - (2.0 / 3.0 + 1.0 / 9.0)).abs() < 1e-15);
    }

    #[test]
    fn design_has_the_budget_starts_at_the_current_point_and_stays_in_range() {
        let axes = vec![Axis::log("a", 1e-3, 1e1), Axis::int("n", 2, 5)];
        let pts = design(&axes, &[0.5, 3.0], 20);
        assert_eq!(pts.len(), 20);
        assert_eq!(pts[0], vec![0.5, 3.0]);
        for p in &pts[1..] {
            assert!((1e-3..=1e1).contains(&p[0]), "{p:?}");
            assert!([2.0, 3.0, 4.0, 5.0].contains(&p[1]), "{p:?}");
        }
        // Every integer is visited.
        for n in 2..=5 {
            assert!(
                pts.iter().any(|p| (p[1] - n as f64).abs() < 1e-12),
                "{n} missing"
            );
        }
        // Deterministic.
        assert_eq!(design(&axes, &[0.5, 3.0], 20), pts);
        assert!(design(&axes, &[0.5, 3.0], 0).is_empty());
    }

    #[test]
    fn a_categorical_first_axis_alternates_its_choices() {
        let axes = vec![
            Axis::categorical("x", &["lewis", "state"]),
            Axis::log("a", 1e-3, 1e1),
        ];
        let pts = design(&axes, &[0.0, 0.5], 48);
        assert_eq!(
            pts[1],
            vec![1.0, 0.5],
            "the current point under the other choice"
        );
        let state = pts
            .iter()
            .filter(|p| p[0].to_bits() == 1f64.to_bits())
            .count();
        let lewis = pts
            .iter()
            .filter(|p| p[0].to_bits() == 0f64.to_bits())
            .count();
        assert_eq!(
            (lewis, state),
            (24, 24),
            "an equal share of the budget per choice"
        );
        assert_eq!(axes[0].choice(1.0), Some("state"));
        assert_eq!(axes[0].choice(2.0), None);
    }

    #[test]
    fn search_finds_the_minimum_of_a_known_objective_and_skips_failures() {
        // Minimum near a = 0.1; failures for a > 3.
        let axes = vec![Axis::log("a", 1e-3, 1e1)];
        let s = search("x", axes, &[5.0], 32, |v| {
            if v[0] > 3.0 {
                Err("diverged".to_owned())
            } else {
                let d = (v[0] / 0.1).ln();
                Ok([d * d, 0.0])
            }
        });
        assert_eq!(s.candidates.len(), 32);
        assert_eq!(s.candidates[0].failure.as_deref(), Some("diverged"));
        let a = s.chosen().values[0];
        assert!((a / 0.1).ln().abs() < 0.3, "chose {a}");
        assert!(
            s.candidates
                .iter()
                .all(|c| c.objective() >= s.chosen().objective())
        );
    }

    #[test]
    fn a_larger_budget_extends_the_smaller_design_and_its_prefix_choice_is_the_smaller_search() {
        let axes = vec![
            Axis::categorical("x", &["lewis", "state"]),
            Axis::log("a", 1e-3, 1e1),
            Axis::int("n", 2, 8),
        ];
        let start = [0.0, 0.5, 4.0];
        let small = design(&axes, &start, 48);
        let large = design(&axes, &start, 192);
        assert_eq!(large[..48], small[..]);
        // An objective whose minimum over the large design lies beyond the
        // first 48 candidates.
        let f = |v: &[f64]| -> Result<[f64; 2], String> {
            let d = (v[1] / 0.0123).ln();
            Ok([d * d + v[0], (v[2] - 7.0).abs()])
        };
        let s48 = search("x", axes.clone(), &start, 48, f);
        let s192 = search("x", axes, &start, 192, f);
        assert_eq!(s192.best_of_first(48), s48.best);
        assert_eq!(s192.best_of_first(10_000), s192.best);
        assert!(
            s192.best >= 48,
            "the example needs a later minimum: {}",
            s192.best
        );
        assert!(s192.chosen().objective() < s48.chosen().objective());
        assert_eq!(s192.best_of_first(1), 0);
    }

    #[test]
    fn a_start_that_is_already_best_is_kept() {
        let axes = vec![Axis::log("a", 1.0, 2.0)];
        let s = search("x", axes, &[1.5], 8, |v| Ok([(v[0] - 1.5).abs(), 0.0]));
        assert_eq!(s.best, 0);
        let none = search("x", vec![Axis::log("a", 1.0, 2.0)], &[1.5], 4, |_| {
            Ok([f64::NAN, 0.0])
        });
        assert!(none.candidates.iter().all(|c| c.rmse_q.is_none()));
    }
}
