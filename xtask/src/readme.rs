//! The results block of the top-level `README.md`: Table 1 and the two
//! verdicts, generated from `xtask/expected-results.json` by
//! `cargo xtask reproduce-paper --bless` and checked against it by a test, so
//! that the front page cannot go stale.

use std::path::{Path, PathBuf};

use crate::check::{self, RmseTable};
use crate::doc::{self, Block};
use crate::error::Error;
use crate::files;
use crate::format::{TABLE1_HEADER, fmt_rmse, ranking_sentence, table1_rows};

/// The line that opens the generated block.
pub(crate) const BEGIN: &str = "<!-- results:begin — generated from xtask/expected-results.json by `cargo xtask reproduce-paper --bless`; a test checks it -->";
/// The line that closes the generated block.
pub(crate) const END: &str = "<!-- results:end -->";

/// Path of the top-level README.
pub(crate) fn path(root: &Path) -> PathBuf {
    root.join("README.md")
}

/// The generated block, markers included: Table 1 side by side with the
/// paper, the ranking verdict and the bound verdict.
pub(crate) fn block(table: &RmseTable) -> String {
    let failing: Vec<String> = check::paper_bound(table)
        .iter()
        .map(|f| match f {
            check::Failure::AbovePaper {
                joint,
                actual,
                paper,
            } => format!("joint {joint}: {} > {paper:.4}", fmt_rmse(*actual)),
            other => other.to_string(),
        })
        .collect();
    let bound = if failing.is_empty() {
        "TFCMAC is within the paper's RMSE bound (0.0047 / 0.0032 rad) on both joints.".to_owned()
    } else {
        format!(
            "TFCMAC does not meet the paper's RMSE bound: {}.",
            failing.join(", ")
        )
    };
    let blocks = [
        Block::Table {
            header: TABLE1_HEADER.iter().map(|h| (*h).to_owned()).collect(),
            rows: table1_rows(table),
        },
        Block::List(vec![
            format!(
                "**Ranking.** The {}.",
                ranking_sentence(&check::ranking(table))
            ),
            format!("**Paper bound.** {bound}"),
        ]),
    ];
    format!("{BEGIN}\n\n{}{END}", doc::markdown(&blocks))
}

/// Where the block sits in `readme`: the byte range from the start of
/// [`BEGIN`] to the end of [`END`].
fn span(readme: &str) -> Option<std::ops::Range<usize>> {
    let start = readme.find(BEGIN)?;
    let end = readme[start..].find(END)? + start + END.len();
    Some(start..end)
}

/// `readme` with its block replaced by the one for `table`; `None` when the
/// markers are missing.
pub(crate) fn with_block(readme: &str, table: &RmseTable) -> Option<String> {
    let r = span(readme)?;
    Some(format!(
        "{}{}{}",
        &readme[..r.start],
        block(table),
        &readme[r.end..]
    ))
}

/// Whether `readme` shows exactly the block for `table` (the test's check).
#[cfg(test)]
fn is_current(readme: &str, table: &RmseTable) -> bool {
    span(readme).is_some_and(|r| readme[r] == block(table))
}

/// Rewrites the README's block for `table` (used by `--bless`).
pub(crate) fn bless(root: &Path, table: &RmseTable) -> Result<(), Error> {
    let p = path(root);
    let readme = files::read(&p)?;
    let updated =
        with_block(&readme, table).ok_or_else(|| Error::ReadmeMarkers { path: p.clone() })?;
    if updated != readme {
        files::write(&p, &updated)?;
        println!("blessed {}", p.display());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::check::ExpectedResults;

    fn recorded() -> RmseTable {
        let path = files::expected_path(&crate::project_root());
        let e: ExpectedResults =
            serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        e.rmse_q
    }

    #[test]
    fn the_readme_shows_the_recorded_results() {
        let readme = std::fs::read_to_string(path(&crate::project_root())).unwrap();
        let table = recorded();
        assert!(
            is_current(&readme, &table),
            "README.md's results block differs from xtask/expected-results.json; \
             run `cargo xtask reproduce-paper --bless`. Expected:\n{}",
            block(&table)
        );
    }

    #[test]
    fn a_stale_or_missing_block_is_detected() {
        let table = recorded();
        let readme = format!("intro\n\n{}\n\nmore\n", block(&table));
        assert!(is_current(&readme, &table));
        // One RMSE changed in the last digit shown.
        let mut other = table.clone();
        other.get_mut("tfcmac").unwrap()[0] += 2e-5;
        assert!(!is_current(&readme, &other));
        // Rewriting fixes it and keeps the text around the block.
        let fixed = with_block(&readme, &other).unwrap();
        assert!(is_current(&fixed, &other));
        assert!(fixed.starts_with("intro\n\n") && fixed.ends_with("\n\nmore\n"));
        // No markers: never current, nothing to rewrite.
        assert!(!is_current("no block", &table));
        assert_eq!(with_block("no block", &table), None);
    }

    #[test]
    fn the_block_states_both_verdicts() {
        let b = block(&recorded());
        assert!(b.contains("TFCMAC < RCMAC < CMAC < RBF"));
        assert!(b.contains("**Paper bound.**"));
        assert!(b.contains("| TFCMAC |"));
    }
}
