//! The checks phase of `reproduce-paper`: the table and its verdicts, the
//! regression guard against the committed expected results (`--bless`
//! rewrites them), what is printed on the console and whether the run
//! passes the check mode.

use std::path::{Path, PathBuf};

use crate::check::{self, ErrataTables, ExpectedResults, Failure, Ranking, RmseTable};
use crate::error::Error;
use crate::files;
use crate::format::{ranking_sentence, table1_rows};
use crate::setup::Setup;

use super::runs::Runs;

/// What `reproduce-paper` checks, and so when it exits non-zero.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum CheckMode {
    /// No check: always exits 0 (after a successful run).
    None,
    /// `--check`: the regression guard, the stated-settings guard and the
    /// paper's TFCMAC bound.
    Full,
    /// `--check-regression`: the regression guard, the stated-settings guard
    /// and a verdict (paper bound, ranking) that differs from the one
    /// recorded in the expected results. Not the bound itself.
    Regression,
}

/// The committed expected results and what this run's results do against
/// them.
#[derive(Debug, Clone)]
pub(crate) struct Regression {
    /// The expected results.
    pub(crate) expected: ExpectedResults,
    /// The regression failures (Table 1 and the errata diagnostic).
    pub(crate) failures: Vec<Failure>,
    /// The verdicts that differ from the recorded ones.
    pub(crate) changes: Vec<Failure>,
}

/// The verdicts of a run.
#[derive(Debug, Clone)]
pub(crate) struct Checks {
    /// The RMSE of the main runs.
    pub(crate) table: RmseTable,
    /// The paper's ranking on `table`.
    pub(crate) ranking: Ranking,
    /// Where the scenario departs from the paper's stated settings.
    stated: Vec<Failure>,
    /// The stated-settings failures, then those of the paper's bound.
    pub(crate) bound: Vec<Failure>,
    /// The regression guard (`None`: no expected-results file).
    pub(crate) regression: Option<Regression>,
    /// Path of the expected-results file.
    expected_file: PathBuf,
}

impl Checks {
    /// Judges `runs`; with `bless`, first overwrites the expected results
    /// with this run's.
    pub(crate) fn judge(
        root: &Path,
        setup: &Setup,
        runs: &Runs,
        arms: Option<&crate::arms::ArmsRecord>,
        arms_robust: Option<&crate::arms_robust::Record>,
        bless: bool,
    ) -> Result<Self, Error> {
        let robust_stale = match arms_robust {
            Some(r) => crate::arms_robust::regression(root, r)?,
            None => Vec::new(),
        };
        let table = runs.table();
        let ranking = check::ranking(&table);
        let stated = setup.stated_mismatches();
        let mut bound = stated.clone();
        bound.extend(check::paper_bound(&table));
        let errata_tables: ErrataTables = runs
            .errata
            .iter()
            .map(|r| (r.label.to_owned(), r.table.clone()))
            .collect();
        let expected_file = files::expected_path(root);
        if bless {
            let e = ExpectedResults::from_results(&table)
                .with_errata(&errata_tables)
                .with_robust(&runs.robust_table())
                .with_per_joint(&runs.per_joint_tables());
            let json = serde_json::to_string_pretty(&e).expect("expected results serialise");
            files::write(&expected_file, &(json + "\n"))?;
            println!("blessed {}", expected_file.display());
            crate::readme::bless(root, &table)?;
        }
        let regression =
            files::read_json_if_present::<ExpectedResults>(&expected_file)?.map(|expected| {
                let changes = check::verdict_changes(&expected, &table);
                let mut failures = check::regression(&expected, &table);
                failures.extend(check::errata_regression(&expected, &errata_tables));
                failures.extend(check::robust_regression(&expected, &runs.robust_table()));
                failures.extend(check::per_joint_regression(
                    &expected,
                    &runs.per_joint_tables(),
                ));
                if let Some(record) = arms {
                    let reruns: Vec<_> = runs
                        .arm_prefix
                        .iter()
                        .map(|p| (p.arm.clone(), p.controller.to_owned(), p.rmse_q.clone()))
                        .collect();
                    failures.extend(crate::arms::regression(record, &reruns));
                }
                failures.extend(robust_stale.iter().cloned());
                Regression {
                    expected,
                    failures,
                    changes,
                }
            });
        Ok(Self {
            table,
            ranking,
            stated,
            bound,
            regression,
            expected_file,
        })
    }

    /// Prints the table, the ranking, the bound, the regression guard and the
    /// recorded verdicts.
    pub(crate) fn print(&self) {
        println!("{}", console_table(&self.table));
        println!("{}", ranking_sentence(&self.ranking));
        if self.bound.is_empty() {
            println!(
                "paper bound: TFCMAC RMSE ≤ 0.0047 / 0.0032 under the paper's gains, plant and initial state: PASS"
            );
        } else {
            for f in &self.bound {
                println!("{f}");
            }
        }
        match &self.regression {
            Some(r) if r.failures.is_empty() => println!(
                "regression guard ({}): PASS (rel {:.0e}, abs {:.0e})",
                self.expected_file.display(),
                r.expected.rel_tol,
                r.expected.abs_tol
            ),
            Some(r) => {
                for f in &r.failures {
                    println!("{f}");
                }
            }
            None => println!(
                "regression guard: no expected results at {} (create with --bless)",
                self.expected_file.display()
            ),
        }
        if let Some(r) = &self.regression {
            if r.changes.is_empty() {
                println!(
                    "verdicts: the same as recorded in {}",
                    self.expected_file.display()
                );
            } else {
                for f in &r.changes {
                    println!("{f}");
                }
            }
        }
    }

    /// Whether the run passes `mode`.
    pub(crate) fn passes(&self, mode: CheckMode) -> bool {
        let regression_ok = self
            .regression
            .as_ref()
            .is_some_and(|r| r.failures.is_empty());
        let verdicts_ok = self
            .regression
            .as_ref()
            .is_some_and(|r| r.changes.is_empty());
        match mode {
            CheckMode::None => true,
            CheckMode::Full => self.bound.is_empty() && regression_ok,
            // The tested combination of the three guards (`check::check_regression`).
            CheckMode::Regression => {
                verdicts_ok
                    && regression_ok
                    && self.regression.as_ref().is_some_and(|r| {
                        check::check_regression(&r.expected, &self.table, &self.stated).is_empty()
                    })
            }
        }
    }

    /// Prints the verdict of `mode` (`ok`), and for `--check-regression` the
    /// paper-bound and ranking verdicts it does not judge. Nothing for
    /// [`CheckMode::None`].
    pub(crate) fn print_mode(&self, mode: CheckMode, ok: bool) {
        let flag = match mode {
            CheckMode::None => return,
            CheckMode::Full => "--check",
            CheckMode::Regression => "--check-regression",
        };
        if mode == CheckMode::Regression {
            println!(
                "--check-regression: judges the regression guard, the stated-settings guard and \
                 whether the verdicts above match the recorded ones; the paper bound verdict is \
                 `{}`, the ranking verdict `{}`",
                if check::paper_bound(&self.table).is_empty() {
                    "PASS"
                } else {
                    "FAIL"
                },
                if self.ranking.holds_on_both() {
                    "holds"
                } else {
                    "does NOT hold"
                }
            );
        }
        println!("{flag}: {}", if ok { "PASS" } else { "FAILED" });
    }
}

/// Table 1 side by side, as fixed-width console text.
fn console_table(table: &RmseTable) -> String {
    let mut s = String::from("Table 1 — RMSE of joint positions (rad), ours against the paper's\n");
    s.push_str(&format!(
        "{:<32} {:>10} {:>9} {:>6}   {:>10} {:>9} {:>6}\n",
        "controller", "ours j1", "paper j1", "ratio", "ours j2", "paper j2", "ratio"
    ));
    for row in table1_rows(table) {
        s.push_str(&format!(
            "{:<32} {:>10} {:>9} {:>6}   {:>10} {:>9} {:>6}\n",
            row[0], row[1], row[2], row[3], row[4], row[5], row[6]
        ));
    }
    s
}
