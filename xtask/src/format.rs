//! How numbers and verdicts are written, the same in the report, on the
//! console and in the tuner's summary.

use crate::check::{self, Failure, Ranking, RmseTable};
use crate::paper;

/// An RMSE value (rad), five decimals.
pub(crate) fn fmt_rmse(v: f64) -> String {
    format!("{v:.5}")
}

/// `ours / theirs`, two decimals.
pub(crate) fn ratio(ours: f64, theirs: f64) -> String {
    format!("{:.2}", ours / theirs)
}

/// The column titles of [`table1_rows`].
pub(crate) const TABLE1_HEADER: [&str; 7] = [
    "Controller",
    "RMSE joint 1 (ours)",
    "joint 1 (paper)",
    "ratio",
    "RMSE joint 2 (ours)",
    "joint 2 (paper)",
    "ratio",
];

/// Table 1 side by side, as rows: scheme, ours j1, paper j1, ratio, ours j2,
/// paper j2, ratio.
pub(crate) fn table1_rows(table: &RmseTable) -> Vec<Vec<String>> {
    paper::SCHEMES
        .iter()
        .chain(paper::REFERENCES.iter())
        .filter_map(|(name, label)| {
            let ours = table.get(*name)?;
            let mut row = vec![(*label).to_owned()];
            for j in 0..2 {
                row.push(fmt_rmse(ours[j]));
                match paper::published(name) {
                    Some(p) => {
                        row.push(format!("{:.4}", p[j]));
                        row.push(ratio(ours[j], p[j]));
                    }
                    None => {
                        row.push("—".to_owned());
                        row.push("—".to_owned());
                    }
                }
            }
            Some(row)
        })
        .collect()
}

/// The scheme order on joint `j`, best first.
pub(crate) fn order_cell(r: &Ranking, j: usize) -> String {
    r.order[j]
        .iter()
        .map(|n| paper::label(n))
        .collect::<Vec<_>>()
        .join(" < ")
}

/// `holds` / `no` per joint, as in the sensitivity table.
pub(crate) fn ranking_cell(r: &Ranking) -> String {
    let v = |b: bool| if b { "holds" } else { "no" };
    format!("j1 {}, j2 {}", v(r.holds[0]), v(r.holds[1]))
}

/// The ranking verdict with the order found, per joint.
pub(crate) fn ranking_sentence(r: &Ranking) -> String {
    let verdict = |b: bool| if b { "holds" } else { "does NOT hold" };
    format!(
        "paper's ranking TFCMAC < RCMAC < CMAC < RBF: joint 1 {} (ours: {}), joint 2 {} (ours: {})",
        verdict(r.holds[0]),
        order_cell(r, 0),
        verdict(r.holds[1]),
        order_cell(r, 1)
    )
}

/// TFCMAC against the paper's bound, per joint.
pub(crate) fn bound_cell(table: &RmseTable) -> String {
    let Some(t) = table.get("tfcmac") else {
        return "no TFCMAC run".to_owned();
    };
    let failing: Vec<usize> = check::paper_bound(table)
        .iter()
        .filter_map(|f| match f {
            Failure::AbovePaper { joint, .. } => Some(*joint),
            _ => None,
        })
        .collect();
    let v = |j: usize| {
        if failing.contains(&j) {
            "above"
        } else {
            "within"
        }
    };
    format!(
        "{} / {}: j1 {}, j2 {}",
        fmt_rmse(t[0]),
        fmt_rmse(t[1]),
        v(1),
        v(2)
    )
}
