//! The report's "Effect of the errata" section: every controller on the
//! arm of Eq. (29) as printed, per variant, against the corrected runs of
//! Table 1.

use crate::check::{self, Ranking, RmseTable};
use crate::doc::Block;
use crate::format::{bound_cell, fmt_rmse, order_cell, ranking_cell, ratio};
use crate::paper;

use super::runs::ErrataRun;

const HEADING: &str = "Effect of the errata (diagnostic: non-physical plants, not part of Table 1)";

const NOT_RUN: &str = "Not run: the scenario's plant is not the paper's two-link arm.";

const WHAT: &str = "Eq. (29) prints three terms that are not the dynamics of the arm it describes \
     (`docs/paper-errata.md`): `M22 = l2 m2`, `V21 = m2 l1 l2 sin q2` (no `q̇1`) and \
     `G1 = (m1+m2) l1 g cos q1 + l2 m2 cos(q1+q2)` (no `g` in the second term). Table 1 \
     uses the corrected equations. To measure what the printed ones would change, every \
     controller is run again with the plant's rigid body replaced by Eq. (29) as printed, \
     one variant per row below. Computed torque then uses the plant's own printed model, \
     so it stays exact for that plant. The four schemes keep the shipped tuned parameters, \
     which were not re-tuned for these plants. Friction, disturbance, reference, initial \
     state, gains and timing are as shipped.";

const NOT_PHYSICAL: &str = "**These plants are not physical.** With the printed `V21`, `Ṁ − 2V` is not skew, so \
     the unforced arm does not conserve energy and the stability argument of the paper does \
     not apply. The printed `G` is not the gradient of any potential, because \
     `∂G1/∂q2 ≠ ∂G2/∂q1`. At the paper's `l2 = 1 m` the printed `M22` is the same number as \
     `m2 l2²`, so it changes nothing here. The printed arm lives in `xtask/src/errata.rs`, \
     not in `robot-dynamics`. None of these numbers is part of Table 1, of `--check`, or of \
     the ranking and bound verdicts.";

/// Column titles of the summary table.
const SUMMARY_HEADER: [&str; 6] = [
    "Plant",
    "Order, joint 1",
    "Order, joint 2",
    "Paper's ranking",
    "TFCMAC against 0.0047 / 0.0032",
    "Change against Table 1",
];

/// Column titles of a plant's table.
const PLANT_HEADER: [&str; 7] = [
    "Controller",
    "RMSE joint 1",
    "/ paper",
    "/ corrected",
    "RMSE joint 2",
    "/ paper",
    "/ corrected",
];

fn header(titles: &[&str]) -> Vec<String> {
    titles.iter().map(|s| (*s).to_owned()).collect()
}

/// Appends the section for `runs` (none: the plant is not the two-link
/// arm), against the corrected runs of Table 1 (`corrected`).
pub(crate) fn section(b: &mut Vec<Block>, corrected: &RmseTable, runs: &[ErrataRun]) {
    b.push(Block::Heading(2, HEADING.to_owned()));
    if runs.is_empty() {
        b.push(Block::Para(NOT_RUN.to_owned()));
        return;
    }
    b.push(Block::Para(WHAT.to_owned()));
    b.push(Block::Para(NOT_PHYSICAL.to_owned()));
    b.push(summary_table(corrected, runs));
    for run in runs {
        b.push(Block::Heading(3, format!("Plant: {}", run.label)));
        b.push(plant_table(corrected, run));
        if !run.failures.is_empty() {
            b.push(Block::Para(format!(
                "Failed runs: {}.",
                run.failures.join("; ")
            )));
        }
    }
}

/// One summary row: orders, ranking verdict, bound verdict, then `change`.
fn summary_row(label: &str, rk: &Ranking, table: &RmseTable, change: String) -> Vec<String> {
    vec![
        label.to_owned(),
        order_cell(rk, 0),
        order_cell(rk, 1),
        ranking_cell(rk),
        bound_cell(table),
        change,
    ]
}

/// The corrected row, then per variant what changed against it.
fn summary_table(corrected: &RmseTable, runs: &[ErrataRun]) -> Block {
    let corrected_rk = check::ranking(corrected);
    let corrected_bound = check::paper_bound(corrected).is_empty();
    let mut rows = vec![summary_row(
        "corrected (Table 1)",
        &corrected_rk,
        corrected,
        "—".to_owned(),
    )];
    for run in runs {
        let rk = check::ranking(&run.table);
        let changes: Vec<&str> = [
            (rk.order != corrected_rk.order, "order of the schemes"),
            (rk.holds != corrected_rk.holds, "paper's ranking verdict"),
            (
                check::paper_bound(&run.table).is_empty() != corrected_bound,
                "TFCMAC bound verdict",
            ),
        ]
        .into_iter()
        .filter_map(|(changed, what)| changed.then_some(what))
        .collect();
        let change = if changes.is_empty() {
            "none".to_owned()
        } else {
            changes.join(", ")
        };
        rows.push(summary_row(run.label, &rk, &run.table, change));
    }
    Block::Table {
        header: header(&SUMMARY_HEADER),
        rows,
    }
}

/// Every controller on one variant's plant, against the paper and against
/// the corrected run.
fn plant_table(corrected: &RmseTable, run: &ErrataRun) -> Block {
    let rows = paper::SCHEMES
        .iter()
        .chain(paper::REFERENCES.iter())
        .map(|(name, label)| {
            let mut row = vec![(*label).to_owned()];
            for j in 0..2 {
                match run.table.get(*name) {
                    Some(x) => {
                        row.push(fmt_rmse(x[j]));
                        row.push(match paper::published(name) {
                            Some(p) => ratio(x[j], p[j]),
                            None => "—".to_owned(),
                        });
                        row.push(match corrected.get(*name) {
                            Some(c) => ratio(x[j], c[j]),
                            None => "—".to_owned(),
                        });
                    }
                    None => row.extend(["failed".to_owned(), "—".to_owned(), "—".to_owned()]),
                }
            }
            row
        })
        .collect();
    Block::Table {
        header: header(&PLANT_HEADER),
        rows,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::doc;

    fn table(values: &[(&str, [f64; 2])]) -> RmseTable {
        values.iter().map(|(n, v)| ((*n).to_owned(), *v)).collect()
    }

    fn corrected() -> RmseTable {
        table(&[
            ("rbf", [0.011, 0.006]),
            ("cmac", [0.0048, 0.0035]),
            ("rcmac", [0.0050, 0.0039]),
            ("tfcmac", [0.0055, 0.0037]),
            ("pd", [0.068, 0.029]),
            ("computed-torque", [0.0078, 0.0044]),
        ])
    }

    /// The summary table's rows of `section`.
    fn summary_rows(runs: &[ErrataRun]) -> Vec<Vec<String>> {
        let mut b = Vec::new();
        section(&mut b, &corrected(), runs);
        let Some(Block::Table { rows, .. }) = b.iter().find(|x| matches!(x, Block::Table { .. }))
        else {
            panic!("no summary table: {b:?}");
        };
        rows.clone()
    }

    #[test]
    fn the_errata_summary_names_exactly_what_changed() {
        let run = |label: &'static str, t: RmseTable| ErrataRun {
            label,
            table: t,
            failures: Vec::new(),
        };
        let mut swapped = corrected();
        swapped.insert("rcmac".to_owned(), [0.0047, 0.0039]);
        let mut within = corrected();
        within.insert("tfcmac".to_owned(), [0.0046, 0.0031]);
        let mut paper = corrected();
        for (n, v) in [
            ("tfcmac", [0.0040, 0.0030]),
            ("rcmac", [0.0041, 0.0031]),
            ("cmac", [0.0042, 0.0032]),
        ] {
            paper.insert(n.to_owned(), v);
        }
        let rows = summary_rows(&[
            run("same", corrected()),
            run("swapped", swapped),
            run("within", within),
            run("paper", paper),
        ]);
        let change = |i: usize| rows[i].last().unwrap().clone();
        assert_eq!(rows[0][0], "corrected (Table 1)");
        assert_eq!(change(1), "none");
        assert_eq!(rows[2][1], "RCMAC < CMAC < TFCMAC < RBF");
        assert_eq!(change(2), "order of the schemes");
        assert_eq!(rows[3][4], "0.00460 / 0.00310: j1 within, j2 within");
        assert_eq!(change(3), "order of the schemes, TFCMAC bound verdict");
        assert_eq!(rows[4][3], "j1 holds, j2 holds");
        assert_eq!(
            change(4),
            "order of the schemes, paper's ranking verdict, TFCMAC bound verdict"
        );
    }

    #[test]
    fn failed_errata_runs_are_reported_and_a_non_two_link_plant_skips_the_section() {
        let mut t = corrected();
        t.remove("pd");
        let runs = [ErrataRun {
            label: "printed G1 only",
            table: t,
            failures: vec!["PD: diverged".to_owned()],
        }];
        let mut b = Vec::new();
        section(&mut b, &corrected(), &runs);
        let md = doc::markdown(&b);
        assert!(
            md.contains("| PD | failed | — | — | failed | — | — |"),
            "{md}"
        );
        assert!(md.contains("Failed runs: PD: diverged."), "{md}");
        assert!(md.contains("not physical"), "{md}");
        let mut none = Vec::new();
        section(&mut none, &corrected(), &[]);
        assert!(doc::markdown(&none).contains("Not run"));
    }
}
