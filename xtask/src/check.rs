//! `reproduce-paper --check`: the regression guard against the committed
//! expected results, the paper's TFCMAC bound, and the ranking verdict.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::paper;

/// Per-controller RMSE of joint positions (rad), joint 1 and joint 2.
pub(crate) type RmseTable = BTreeMap<String, [f64; 2]>;

/// The errata diagnostic's RMSE tables, per printed-Eq. (29) variant label.
pub(crate) type ErrataTables = BTreeMap<String, RmseTable>;

/// The committed expected-results file (`xtask/expected-results.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ExpectedResults {
    /// What the file is, for a human reader.
    pub(crate) description: String,
    /// Relative tolerance of the regression guard.
    pub(crate) rel_tol: f64,
    /// Absolute tolerance of the regression guard (rad).
    pub(crate) abs_tol: f64,
    /// RMSE of the joint positions, per controller.
    pub(crate) rmse_q: RmseTable,
    /// The verdicts of the blessed run. `--check-regression` fails when a
    /// run's verdict differs, so that a flip must be re-blessed deliberately.
    /// `None` in a file written before verdicts were recorded (which
    /// `--check-regression` refuses: bless it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) verdicts: Option<Verdicts>,
    /// RMSE of the report's errata diagnostic (non-physical plants of Eq. (29)
    /// as printed, not part of Table 1), per variant, guarded with the same
    /// tolerances. `None` in a file blessed before the diagnostic existed
    /// (which the guard refuses while the diagnostic runs: bless it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) errata: Option<ErrataTables>,
    /// RMSE of the robust-tuned controllers (`paper-robust.toml`) on the
    /// paper run, guarded with the same tolerances. `None` in a file blessed
    /// before robust tuning was recorded (refused while it runs: bless it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) robust: Option<RmseTable>,
    /// RMSE of the multi-output diagnostic (each scheme with a complete
    /// network per joint), per tuning, guarded with the same tolerances.
    /// `None` in a file blessed before the diagnostic existed (refused while
    /// it runs: bless it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) per_joint: Option<ErrataTables>,
}

/// The two scientific verdicts of a run, as recorded by `--bless`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct Verdicts {
    /// Whether TFCMAC's RMSE is within the paper's `0.0047 / 0.0032` on both
    /// joints.
    pub(crate) paper_bound_holds: bool,
    /// Whether the paper's ranking `TFCMAC < RCMAC < CMAC < RBF` holds, per
    /// joint.
    pub(crate) ranking_holds: [bool; 2],
}

impl Verdicts {
    /// The verdicts of the results `actual`.
    pub(crate) fn of(actual: &RmseTable) -> Self {
        Self {
            paper_bound_holds: paper_bound(actual).is_empty(),
            ranking_holds: ranking(actual).holds,
        }
    }
}

/// Tolerance written into a freshly generated expected-results file: the run
/// is deterministic, so anything beyond floating-point noise across
/// platforms (libm `sin`/`cos` differ in the last bits) is a change.
pub(crate) const DEFAULT_REL_TOL: f64 = 1e-6;
/// Absolute tolerance written into a fresh file (rad).
pub(crate) const DEFAULT_ABS_TOL: f64 = 1e-10;

/// Whether a rerun value `now` agrees with the `recorded` one within the
/// default tolerances, `|now − recorded| ≤ DEFAULT_ABS_TOL + DEFAULT_REL_TOL
/// · |recorded|` (NaN on either side does not): the check of the records
/// that carry no tolerances of their own (the arms').
pub(crate) fn agrees(now: f64, recorded: f64) -> bool {
    (now - recorded).abs() <= DEFAULT_ABS_TOL + DEFAULT_REL_TOL * recorded.abs()
}

impl ExpectedResults {
    /// Expected results recording `rmse_q` and its verdicts with the default
    /// tolerances.
    pub(crate) fn from_results(rmse_q: &RmseTable) -> Self {
        Self {
            description: "RMSE of joint positions (rad) of `cargo xtask reproduce-paper` with the \
                          shipped scenario crates/sim/scenarios/paper.toml; regenerate with \
                          `cargo xtask reproduce-paper --bless` after an intended change."
                .to_owned(),
            rel_tol: DEFAULT_REL_TOL,
            abs_tol: DEFAULT_ABS_TOL,
            rmse_q: rmse_q.clone(),
            verdicts: Some(Verdicts::of(rmse_q)),
            errata: None,
            robust: None,
            per_joint: None,
        }
    }

    /// The same file, also recording the robust-tuned table `robust` (none
    /// when empty).
    pub(crate) fn with_robust(mut self, robust: &RmseTable) -> Self {
        self.robust = (!robust.is_empty()).then(|| robust.clone());
        self
    }

    /// The same file, also recording the multi-output diagnostic (none when
    /// empty).
    pub(crate) fn with_per_joint(mut self, per_joint: &ErrataTables) -> Self {
        self.per_joint = (!per_joint.is_empty()).then(|| per_joint.clone());
        self
    }

    /// The same file, also recording the errata diagnostic `errata`.
    pub(crate) fn with_errata(mut self, errata: &ErrataTables) -> Self {
        self.errata = Some(errata.clone());
        self
    }
}

/// One reason `--check` fails.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Failure {
    /// A value differs from the expected one beyond the tolerance.
    Regression {
        /// Controller.
        controller: String,
        /// Joint (1-based).
        joint: usize,
        /// Expected RMSE.
        expected: f64,
        /// Obtained RMSE.
        actual: f64,
        /// Allowed difference.
        allowed: f64,
    },
    /// The expected-results file lists a controller the run did not produce.
    MissingController {
        /// Controller.
        controller: String,
    },
    /// The run produced a controller the expected-results file lacks.
    UnexpectedController {
        /// Controller.
        controller: String,
    },
    /// The expected-results file is unusable (tolerance not finite or negative).
    BadTolerance {
        /// Which tolerance.
        which: &'static str,
        /// Its value.
        value: f64,
    },
    /// A value is NaN or infinite.
    NotFinite {
        /// Controller.
        controller: String,
        /// Joint (1-based).
        joint: usize,
    },
    /// TFCMAC's RMSE exceeds the paper's Table 1 value.
    AbovePaper {
        /// Joint (1-based).
        joint: usize,
        /// Obtained RMSE.
        actual: f64,
        /// The paper's value.
        paper: f64,
    },
    /// A verdict of this run differs from the one the expected-results file
    /// records (or the file records none).
    VerdictChanged {
        /// Which verdict.
        verdict: &'static str,
        /// What the file records (`None`: nothing recorded).
        recorded: Option<String>,
        /// What this run gives.
        now: String,
    },
    /// The errata diagnostic ran, but the expected-results file records no
    /// values for it.
    ErrataNotRecorded,
    /// The robust-tuned controllers ran, but the expected-results file
    /// records no values for them.
    RobustNotRecorded,
    /// The multi-output diagnostic ran, but the expected-results file
    /// records no values for it.
    PerJointNotRecorded,
    /// A rerun prefix of an arm run does not match `xtask/arms-record.json`.
    ArmsStale {
        /// The arm's scenario stem.
        arm: String,
        /// The controller.
        controller: String,
        /// What differs.
        detail: String,
    },
    /// The arms' robustness record was run on other controllers than the
    /// tuned scenarios now hold.
    ArmsRobustnessStale {
        /// The arm's scenario stem.
        arm: String,
        /// What differs.
        detail: String,
    },
    /// A stated parameter in the scenario differs from the paper's.
    NotPaperSetting {
        /// Which parameter.
        parameter: &'static str,
        /// What the scenario has.
        found: String,
        /// What the paper states.
        stated: String,
    },
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Failure::Regression {
                controller,
                joint,
                expected,
                actual,
                allowed,
            } => write!(
                f,
                "regression: {controller} joint {joint}: RMSE {actual:.6e}, expected {expected:.6e} \
                 (|Δ| = {:.3e} > {allowed:.3e})",
                (actual - expected).abs()
            ),
            Failure::MissingController { controller } => {
                write!(
                    f,
                    "regression: expected results list `{controller}`, which did not run"
                )
            }
            Failure::UnexpectedController { controller } => write!(
                f,
                "regression: `{controller}` ran but has no expected results (bless the file)"
            ),
            Failure::BadTolerance { which, value } => {
                write!(
                    f,
                    "expected results: tolerance `{which}` = {value} is not a finite value ≥ 0"
                )
            }
            Failure::NotFinite { controller, joint } => {
                write!(f, "{controller} joint {joint}: RMSE is not finite")
            }
            Failure::AbovePaper {
                joint,
                actual,
                paper,
            } => write!(
                f,
                "paper bound: TFCMAC joint {joint}: RMSE {actual:.5} > the paper's {paper:.4}"
            ),
            Failure::VerdictChanged {
                verdict,
                recorded: Some(recorded),
                now,
            } => write!(
                f,
                "verdict changed: {verdict} is now `{now}`, the expected results record \
                 `{recorded}` (re-bless deliberately with --bless if intended)"
            ),
            Failure::VerdictChanged {
                verdict,
                recorded: None,
                now,
            } => write!(
                f,
                "verdict not recorded: {verdict} is `{now}`, the expected results record no \
                 verdicts (bless the file)"
            ),
            Failure::ErrataNotRecorded => write!(
                f,
                "regression: the expected results record no errata diagnostic (bless the file)"
            ),
            Failure::RobustNotRecorded => write!(
                f,
                "regression: the expected results record no robust-tuned table (bless the file)"
            ),
            Failure::ArmsRobustnessStale { arm, detail } => write!(
                f,
                "regression: {arm}: {detail}; {} is stale (rerun `cargo xtask arms-robustness`)",
                crate::arms_robust::RECORD
            ),
            Failure::ArmsStale {
                arm,
                controller,
                detail,
            } => write!(
                f,
                "regression: {arm} / {controller}: {detail}; the arms record is stale (rerun \
                 `cargo xtask arms`)"
            ),
            Failure::PerJointNotRecorded => write!(
                f,
                "regression: the expected results record no multi-output diagnostic (bless the \
                 file)"
            ),
            Failure::NotPaperSetting {
                parameter,
                found,
                stated,
            } => write!(
                f,
                "paper bound: the scenario's {parameter} is {found}, the paper states {stated}"
            ),
        }
    }
}

/// Compares `actual` with `expected`: every controller in either must be in
/// both, and every RMSE must satisfy `|a − e| ≤ abs_tol + rel_tol·|e|`.
pub(crate) fn regression(expected: &ExpectedResults, actual: &RmseTable) -> Vec<Failure> {
    let mut failures = Vec::new();
    for (which, value) in [("rel_tol", expected.rel_tol), ("abs_tol", expected.abs_tol)] {
        if !(value.is_finite() && value >= 0.0) {
            failures.push(Failure::BadTolerance { which, value });
        }
    }
    if !failures.is_empty() {
        return failures;
    }
    table_regression(expected, &expected.rmse_q, actual, "", &mut failures);
    failures
}

/// The regression guard of the errata diagnostic: every variant in either
/// `expected.errata` or `actual` must be in both, with every controller's RMSE
/// within the file's tolerances (failures name `variant / controller`). An
/// empty `actual` (the diagnostic did not run) passes only when the file
/// records none.
pub(crate) fn errata_regression(expected: &ExpectedResults, actual: &ErrataTables) -> Vec<Failure> {
    tables_regression(
        expected,
        expected.errata.as_ref(),
        actual,
        Failure::ErrataNotRecorded,
    )
}

/// The regression guard of the multi-output diagnostic, as
/// [`errata_regression`] with the tuning (`nominal`, `robust`) in place of
/// the variant.
pub(crate) fn per_joint_regression(
    expected: &ExpectedResults,
    actual: &ErrataTables,
) -> Vec<Failure> {
    tables_regression(
        expected,
        expected.per_joint.as_ref(),
        actual,
        Failure::PerJointNotRecorded,
    )
}

/// Tables keyed by a label against the `recorded` ones (`missing` when
/// nothing is recorded but `actual` holds some).
fn tables_regression(
    expected: &ExpectedResults,
    recorded: Option<&ErrataTables>,
    actual: &ErrataTables,
    missing: Failure,
) -> Vec<Failure> {
    let Some(recorded) = recorded else {
        return if actual.is_empty() {
            Vec::new()
        } else {
            vec![missing]
        };
    };
    let mut failures = Vec::new();
    for (which, value) in [("rel_tol", expected.rel_tol), ("abs_tol", expected.abs_tol)] {
        if !(value.is_finite() && value >= 0.0) {
            failures.push(Failure::BadTolerance { which, value });
        }
    }
    if !failures.is_empty() {
        return failures;
    }
    let empty = RmseTable::new();
    for (variant, exp) in recorded {
        let prefix = format!("{variant} / ");
        match actual.get(variant) {
            Some(act) => table_regression(expected, exp, act, &prefix, &mut failures),
            None => table_regression(expected, exp, &empty, &prefix, &mut failures),
        }
    }
    for (variant, act) in actual {
        if !recorded.contains_key(variant) {
            let prefix = format!("{variant} / ");
            table_regression(expected, &empty, act, &prefix, &mut failures);
        }
    }
    failures
}

/// The regression guard of the robust-tuned table: `actual` against the
/// recorded one, with the same tolerances and controller names prefixed
/// `robust tuning / `.
pub(crate) fn robust_regression(expected: &ExpectedResults, actual: &RmseTable) -> Vec<Failure> {
    let recorded = match &expected.robust {
        Some(r) => r,
        None if actual.is_empty() => return Vec::new(),
        None => return vec![Failure::RobustNotRecorded],
    };
    let mut failures = Vec::new();
    table_regression(
        expected,
        recorded,
        actual,
        "robust tuning / ",
        &mut failures,
    );
    failures
}

/// Appends the failures of `actual` against `expected_table` with the
/// tolerances of `expected`, naming each controller `prefix` + name.
fn table_regression(
    expected: &ExpectedResults,
    expected_table: &RmseTable,
    actual: &RmseTable,
    prefix: &str,
    failures: &mut Vec<Failure>,
) {
    let named = |c: &str| format!("{prefix}{c}");
    for (controller, exp) in expected_table {
        let Some(act) = actual.get(controller) else {
            failures.push(Failure::MissingController {
                controller: named(controller),
            });
            continue;
        };
        for j in 0..2 {
            if !act[j].is_finite() || !exp[j].is_finite() {
                failures.push(Failure::NotFinite {
                    controller: named(controller),
                    joint: j + 1,
                });
                continue;
            }
            let allowed = expected.abs_tol + expected.rel_tol * exp[j].abs();
            if (act[j] - exp[j]).abs() > allowed {
                failures.push(Failure::Regression {
                    controller: named(controller),
                    joint: j + 1,
                    expected: exp[j],
                    actual: act[j],
                    allowed,
                });
            }
        }
    }
    for controller in actual.keys() {
        if !expected_table.contains_key(controller) {
            failures.push(Failure::UnexpectedController {
                controller: named(controller),
            });
        }
    }
}

/// Compares the verdicts of `actual` with those `expected` records: one
/// failure per verdict that differs, or per verdict when none are recorded.
pub(crate) fn verdict_changes(expected: &ExpectedResults, actual: &RmseTable) -> Vec<Failure> {
    let now = Verdicts::of(actual);
    let bound = |b: bool| if b { "holds" } else { "fails" }.to_owned();
    let joints = |r: [bool; 2]| {
        format!(
            "joint 1 {}, joint 2 {}",
            if r[0] { "holds" } else { "fails" },
            if r[1] { "holds" } else { "fails" }
        )
    };
    let rec = expected.verdicts;
    let mut out = Vec::new();
    if rec.map(|r| r.paper_bound_holds) != Some(now.paper_bound_holds) {
        out.push(Failure::VerdictChanged {
            verdict: "paper bound (TFCMAC ≤ 0.0047 / 0.0032)",
            recorded: rec.map(|r| bound(r.paper_bound_holds)),
            now: bound(now.paper_bound_holds),
        });
    }
    if rec.map(|r| r.ranking_holds) != Some(now.ranking_holds) {
        out.push(Failure::VerdictChanged {
            verdict: "ranking TFCMAC < RCMAC < CMAC < RBF",
            recorded: rec.map(|r| joints(r.ranking_holds)),
            now: joints(now.ranking_holds),
        });
    }
    out
}

/// What `--check-regression` fails on: the regression guard, the
/// stated-settings guard (`stated`, from `Setup::stated_mismatches`) and a
/// verdict that differs from the recorded one. Unlike `--check`, a TFCMAC
/// RMSE above the paper's bound is not a failure by itself, as long as the
/// expected results record that verdict.
pub(crate) fn check_regression(
    expected: &ExpectedResults,
    actual: &RmseTable,
    stated: &[Failure],
) -> Vec<Failure> {
    let mut out = stated.to_vec();
    out.extend(regression(expected, actual));
    out.extend(verdict_changes(expected, actual));
    out
}

/// The paper's bound: TFCMAC's RMSE must not exceed Table 1's
/// `0.0047 / 0.0032` on either joint.
pub(crate) fn paper_bound(actual: &RmseTable) -> Vec<Failure> {
    let paper = paper::published("tfcmac").expect("Table 1 lists TFCMAC");
    let Some(act) = actual.get("tfcmac") else {
        return vec![Failure::MissingController {
            controller: "tfcmac".to_owned(),
        }];
    };
    (0..2)
        .filter(|&j| act[j].is_nan() || act[j] > paper[j])
        .map(|j| Failure::AbovePaper {
            joint: j + 1,
            actual: act[j],
            paper: paper[j],
        })
        .collect()
}

/// Whether the paper's ranking `TFCMAC < RCMAC < CMAC < RBF` holds on one
/// joint, and the order we obtained (best first).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Ranking {
    /// Whether the ranking holds, per joint.
    pub(crate) holds: [bool; 2],
    /// Scheme names from lowest to highest RMSE, per joint.
    pub(crate) order: [Vec<String>; 2],
}

impl Ranking {
    /// Whether it holds on both joints.
    pub(crate) fn holds_on_both(&self) -> bool {
        self.holds[0] && self.holds[1]
    }
}

/// Ranks the four schemes of Table 1 by RMSE, per joint. A scheme missing
/// from `actual` makes the ranking fail on both joints.
pub(crate) fn ranking(actual: &RmseTable) -> Ranking {
    let paper_order: Vec<&str> = ["tfcmac", "rcmac", "cmac", "rbf"].to_vec();
    let mut holds = [true, true];
    let mut order: [Vec<String>; 2] = [Vec::new(), Vec::new()];
    for j in 0..2 {
        let mut present: Vec<(&str, f64)> = paper_order
            .iter()
            .filter_map(|n| actual.get(*n).map(|v| (*n, v[j])))
            .collect();
        present.sort_by(|a, b| a.1.total_cmp(&b.1));
        order[j] = present.iter().map(|(n, _)| (*n).to_owned()).collect();
        holds[j] = present.len() == paper_order.len()
            && present.windows(2).all(|w| w[0].1 < w[1].1)
            && order[j]
                .iter()
                .map(String::as_str)
                .eq(paper_order.iter().copied());
    }
    Ranking { holds, order }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(values: &[(&str, [f64; 2])]) -> RmseTable {
        values.iter().map(|(n, v)| ((*n).to_owned(), *v)).collect()
    }

    fn paper_like() -> RmseTable {
        table(&[
            ("rbf", [0.0178, 0.0079]),
            ("cmac", [0.0094, 0.0065]),
            ("rcmac", [0.0063, 0.0060]),
            ("tfcmac", [0.0040, 0.0030]),
            ("pd", [0.05, 0.04]),
        ])
    }

    #[test]
    fn identical_results_pass_the_regression_guard() {
        let actual = paper_like();
        let expected = ExpectedResults::from_results(&actual);
        assert_eq!(regression(&expected, &actual), vec![]);
    }

    #[test]
    fn a_perturbed_expected_file_fails() {
        let actual = paper_like();
        let mut expected = ExpectedResults::from_results(&actual);
        expected.rmse_q.get_mut("cmac").unwrap()[1] *= 1.0 + 1e-4;
        let failures = regression(&expected, &actual);
        assert_eq!(failures.len(), 1, "{failures:?}");
        assert!(matches!(
            &failures[0],
            Failure::Regression { controller, joint: 2, .. } if controller == "cmac"
        ));
        // Within tolerance passes.
        let mut expected = ExpectedResults::from_results(&actual);
        expected.rmse_q.get_mut("cmac").unwrap()[1] *= 1.0 + 1e-8;
        assert_eq!(regression(&expected, &actual), vec![]);
    }

    #[test]
    fn missing_extra_and_nan_entries_fail() {
        let actual = paper_like();
        let mut expected = ExpectedResults::from_results(&actual);
        expected.rmse_q.remove("pd");
        expected.rmse_q.insert("lqr".to_owned(), [1.0, 1.0]);
        let failures = regression(&expected, &actual);
        assert!(failures.contains(&Failure::MissingController {
            controller: "lqr".into()
        }));
        assert!(failures.contains(&Failure::UnexpectedController {
            controller: "pd".into()
        }));
        let mut nan = actual.clone();
        nan.get_mut("rbf").unwrap()[0] = f64::NAN;
        let failures = regression(&ExpectedResults::from_results(&actual), &nan);
        assert_eq!(
            failures,
            vec![Failure::NotFinite {
                controller: "rbf".into(),
                joint: 1
            }]
        );
        let mut bad = ExpectedResults::from_results(&actual);
        bad.rel_tol = -1.0;
        assert!(matches!(
            regression(&bad, &actual)[0],
            Failure::BadTolerance { .. }
        ));
    }

    #[test]
    fn the_paper_bound_fails_above_table_1() {
        assert_eq!(paper_bound(&paper_like()), vec![]);
        let mut worse = paper_like();
        worse.get_mut("tfcmac").unwrap()[1] = 0.00321;
        assert_eq!(
            paper_bound(&worse),
            vec![Failure::AbovePaper {
                joint: 2,
                actual: 0.00321,
                paper: 0.0032
            }]
        );
        worse.get_mut("tfcmac").unwrap()[0] = f64::NAN;
        assert_eq!(paper_bound(&worse).len(), 2, "NaN never passes the bound");
        worse.remove("tfcmac");
        assert!(matches!(
            paper_bound(&worse)[0],
            Failure::MissingController { .. }
        ));
    }

    #[test]
    fn ranking_is_judged_per_joint() {
        let r = ranking(&paper_like());
        assert!(r.holds_on_both());
        assert_eq!(r.order[0], ["tfcmac", "rcmac", "cmac", "rbf"]);
        let mut swapped = paper_like();
        swapped.get_mut("cmac").unwrap()[0] = 0.02;
        let r = ranking(&swapped);
        assert_eq!(r.holds, [false, true]);
        assert_eq!(r.order[0], ["tfcmac", "rcmac", "rbf", "cmac"]);
        let mut tie = paper_like();
        tie.get_mut("rcmac").unwrap()[1] = 0.0065;
        assert_eq!(
            ranking(&tie).holds,
            [true, false],
            "a tie is not a strict ranking"
        );
        let mut missing = paper_like();
        missing.remove("rbf");
        assert_eq!(ranking(&missing).holds, [false, false]);
    }

    /// Our results as shipped before the input was tuned: above the bound,
    /// ranking fails on both joints.
    fn ours() -> RmseTable {
        table(&[
            ("rbf", [0.02712, 0.01217]),
            ("cmac", [0.00482, 0.00354]),
            ("rcmac", [0.00657, 0.00405]),
            ("tfcmac", [0.00554, 0.00375]),
            ("pd", [0.068, 0.029]),
        ])
    }

    #[test]
    fn check_regression_passes_on_the_blessed_file_even_above_the_bound() {
        let actual = ours();
        assert!(!paper_bound(&actual).is_empty(), "above the bound");
        let expected = ExpectedResults::from_results(&actual);
        assert_eq!(
            expected.verdicts,
            Some(Verdicts {
                paper_bound_holds: false,
                ranking_holds: [false, false]
            })
        );
        assert_eq!(check_regression(&expected, &actual, &[]), vec![]);
        // The same holds for results that meet the paper.
        let good = paper_like();
        assert_eq!(
            check_regression(&ExpectedResults::from_results(&good), &good, &[]),
            vec![]
        );
    }

    #[test]
    fn check_regression_fails_on_a_perturbed_expected_file() {
        let actual = ours();
        let mut expected = ExpectedResults::from_results(&actual);
        expected.rmse_q.get_mut("tfcmac").unwrap()[0] *= 1.0 + 1e-4;
        let f = check_regression(&expected, &actual, &[]);
        assert_eq!(f.len(), 1, "{f:?}");
        assert!(
            matches!(&f[0], Failure::Regression { controller, joint: 1, .. } if controller == "tfcmac")
        );
    }

    #[test]
    fn check_regression_fails_on_a_flipped_recorded_verdict() {
        let actual = ours();
        let blessed = ExpectedResults::from_results(&actual);
        let mut bound = blessed.clone();
        bound.verdicts.as_mut().unwrap().paper_bound_holds = true;
        let f = check_regression(&bound, &actual, &[]);
        assert_eq!(f.len(), 1, "{f:?}");
        assert!(matches!(
            &f[0],
            Failure::VerdictChanged { recorded: Some(r), now, .. } if r == "holds" && now == "fails"
        ));
        let mut rank = blessed.clone();
        rank.verdicts.as_mut().unwrap().ranking_holds[1] = true;
        let f = check_regression(&rank, &actual, &[]);
        assert_eq!(f.len(), 1, "{f:?}");
        assert!(f[0].to_string().contains("ranking"), "{}", f[0]);
        // No recorded verdicts: both reported.
        let mut none = blessed.clone();
        none.verdicts = None;
        let f = check_regression(&none, &actual, &[]);
        assert_eq!(f.len(), 2, "{f:?}");
        assert!(
            f.iter()
                .all(|x| matches!(x, Failure::VerdictChanged { recorded: None, .. }))
        );
        // Results that flip a verdict against the blessed file fail, even
        // within the regression tolerance of every other value.
        let mut better = actual.clone();
        better.get_mut("tfcmac").unwrap()[..].copy_from_slice(&[0.0040, 0.0030]);
        let f = check_regression(&blessed, &better, &[]);
        assert!(
            f.iter()
                .any(|x| matches!(x, Failure::VerdictChanged { .. })),
            "{f:?}"
        );
    }

    #[test]
    fn check_regression_fails_on_the_stated_settings_guard() {
        let actual = ours();
        let expected = ExpectedResults::from_results(&actual);
        let stated = [Failure::NotPaperSetting {
            parameter: "K_v",
            found: "25".into(),
            stated: "20".into(),
        }];
        assert_eq!(
            check_regression(&expected, &actual, &stated),
            stated.to_vec()
        );
    }

    fn errata_like() -> ErrataTables {
        let mut shifted = paper_like();
        shifted.get_mut("tfcmac").unwrap()[0] = 0.0051;
        [
            ("printed G1 only".to_owned(), shifted),
            ("printed V21 only".to_owned(), paper_like()),
        ]
        .into_iter()
        .collect()
    }

    #[test]
    fn the_errata_guard_passes_on_the_blessed_values_and_fails_on_each_kind_of_change() {
        let errata = errata_like();
        let e = ExpectedResults::from_results(&paper_like()).with_errata(&errata);
        assert_eq!(errata_regression(&e, &errata), vec![]);
        // A value moved beyond the tolerance, named by variant and controller.
        let mut moved = errata.clone();
        moved
            .get_mut("printed V21 only")
            .unwrap()
            .get_mut("cmac")
            .unwrap()[1] *= 1.0 + 1e-5;
        let f = errata_regression(&e, &moved);
        assert!(
            matches!(&f[..], [Failure::Regression { controller, joint: 2, .. }]
                if controller == "printed V21 only / cmac"),
            "{f:?}"
        );
        // Within the tolerance passes.
        let mut noise = errata.clone();
        noise
            .get_mut("printed G1 only")
            .unwrap()
            .get_mut("rbf")
            .unwrap()[0] *= 1.0 + 1e-8;
        assert_eq!(errata_regression(&e, &noise), vec![]);
        // A failed run (missing controller), a missing and an extra variant.
        let mut missing = errata.clone();
        missing.get_mut("printed G1 only").unwrap().remove("pd");
        assert!(matches!(
            &errata_regression(&e, &missing)[..],
            [Failure::MissingController { controller }] if controller == "printed G1 only / pd"
        ));
        let mut fewer = errata.clone();
        fewer.remove("printed V21 only");
        let f = errata_regression(&e, &fewer);
        assert_eq!(f.len(), paper_like().len(), "{f:?}");
        let mut more = errata.clone();
        more.insert("all three printed".to_owned(), paper_like());
        let f = errata_regression(&e, &more);
        assert!(
            f.iter()
                .all(|x| matches!(x, Failure::UnexpectedController { controller }
                if controller.starts_with("all three printed / "))),
            "{f:?}"
        );
        assert_eq!(f.len(), paper_like().len());
        // NaN and a bad tolerance.
        let mut nan = errata.clone();
        nan.get_mut("printed G1 only")
            .unwrap()
            .get_mut("tfcmac")
            .unwrap()[1] = f64::NAN;
        assert!(matches!(
            &errata_regression(&e, &nan)[..],
            [Failure::NotFinite { joint: 2, .. }]
        ));
        let mut bad = e.clone();
        bad.rel_tol = -1.0;
        assert!(matches!(
            &errata_regression(&bad, &errata)[..],
            [Failure::BadTolerance {
                which: "rel_tol",
                ..
            }]
        ));
        // A file blessed before the diagnostic: refused while it runs, passes
        // when it does not run.
        let old = ExpectedResults::from_results(&paper_like());
        assert_eq!(
            errata_regression(&old, &errata),
            vec![Failure::ErrataNotRecorded]
        );
        assert_eq!(errata_regression(&old, &ErrataTables::new()), vec![]);
        // The Table 1 guard ignores the diagnostic, and the JSON round-trips.
        assert_eq!(regression(&e, &paper_like()), vec![]);
        let back: ExpectedResults =
            serde_json::from_str(&serde_json::to_string_pretty(&e).unwrap()).unwrap();
        assert_eq!(back, e);
    }

    #[test]
    fn the_per_joint_diagnostic_is_guarded_and_must_be_recorded() {
        let mut tables = ErrataTables::new();
        tables.insert(
            "nominal tuning, per joint".to_owned(),
            table(&[("cmac", [0.2, 0.06]), ("tfcmac", [0.0056, 0.0044])]),
        );
        let e = ExpectedResults::from_results(&paper_like()).with_per_joint(&tables);
        assert_eq!(per_joint_regression(&e, &tables), vec![]);
        let mut moved = tables.clone();
        moved
            .get_mut("nominal tuning, per joint")
            .unwrap()
            .get_mut("cmac")
            .unwrap()[0] = 0.25;
        let f = per_joint_regression(&e, &moved);
        assert!(
            matches!(&f[..], [Failure::Regression { controller, joint: 1, .. }] if controller == "nominal tuning, per joint / cmac"),
            "{f:?}"
        );
        // A run that failed is missing from the table: a regression too.
        let mut failed = tables.clone();
        failed
            .get_mut("nominal tuning, per joint")
            .unwrap()
            .remove("tfcmac");
        assert!(!per_joint_regression(&e, &failed).is_empty());
        let old = ExpectedResults::from_results(&paper_like());
        assert_eq!(
            per_joint_regression(&old, &tables),
            vec![Failure::PerJointNotRecorded]
        );
        assert_eq!(per_joint_regression(&old, &ErrataTables::new()), vec![]);
    }

    #[test]
    fn the_robust_table_is_guarded_and_must_be_recorded() {
        let robust = table(&[("cmac", [0.02, 0.01]), ("tfcmac", [0.01, 0.008])]);
        let e = ExpectedResults::from_results(&paper_like()).with_robust(&robust);
        assert_eq!(robust_regression(&e, &robust), vec![]);
        // A changed value is a regression, named with its table.
        let mut moved = robust.clone();
        moved.get_mut("tfcmac").unwrap()[1] = 0.009;
        let f = robust_regression(&e, &moved);
        assert!(
            matches!(&f[..], [Failure::Regression { controller, joint: 2, .. }] if controller == "robust tuning / tfcmac"),
            "{f:?}"
        );
        // A file blessed before robust tuning: refused while it runs.
        let old = ExpectedResults::from_results(&paper_like());
        assert_eq!(
            robust_regression(&old, &robust),
            vec![Failure::RobustNotRecorded]
        );
        assert_eq!(robust_regression(&old, &RmseTable::new()), vec![]);
        // An empty table is not recorded at all.
        assert_eq!(
            ExpectedResults::from_results(&paper_like())
                .with_robust(&RmseTable::new())
                .robust,
            None
        );
    }

    #[test]
    fn the_committed_expected_file_parses_and_records_verdicts() {
        let path = crate::project_root().join("xtask/expected-results.json");
        let e: ExpectedResults =
            serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        let v = e.verdicts.expect("bless records the verdicts");
        assert_eq!(
            v,
            Verdicts::of(&e.rmse_q),
            "recorded verdicts match its own RMSE"
        );
        assert_eq!(check_regression(&e, &e.rmse_q, &[]), vec![]);
        let errata = e
            .errata
            .as_ref()
            .expect("bless records the errata diagnostic");
        let labels: Vec<&str> = crate::errata::VARIANTS.iter().map(|(_, l)| *l).collect();
        assert_eq!(
            errata.keys().map(String::as_str).collect::<Vec<_>>().len(),
            labels.len()
        );
        for l in labels {
            assert_eq!(errata[l].len(), e.rmse_q.len(), "{l}: every controller");
        }
        assert_eq!(errata_regression(&e, errata), vec![]);
    }

    #[test]
    fn expected_results_round_trip_through_json() {
        let e = ExpectedResults::from_results(&paper_like());
        let s = serde_json::to_string_pretty(&e).unwrap();
        let back: ExpectedResults = serde_json::from_str(&s).unwrap();
        assert_eq!(back, e);
        assert!(serde_json::from_str::<ExpectedResults>("{\"rel_tol\": 1}").is_err());
    }
}
