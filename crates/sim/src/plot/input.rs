//! Trace files as figures read them: a failed run's `NAME.partial.csv` is
//! drawn up to its last finite sample; any other non-finite value is bad
//! input that names the file, the column and the line.

use std::path::{Path, PathBuf};

use crate::SimError;
use crate::engine::Trace;

/// The suffix `sim run` gives the trace of a run that stopped early.
pub const PARTIAL_SUFFIX: &str = ".partial.csv";

/// The first non-finite value of a trace, as its CSV file shows it.
#[derive(Debug, Clone, PartialEq)]
pub struct NonFinite {
    /// The CSV column (`tau1`, `l1`, …).
    pub column: String,
    /// The 0-based sample.
    pub sample: usize,
    /// The value (NaN or ±∞).
    pub value: f64,
}

impl NonFinite {
    /// The 1-based line of the CSV file holding the sample (line 1 is the
    /// header).
    pub fn line(&self) -> usize {
        self.sample + 2
    }
}

/// A trace read for drawing, with the legend label its file stem gives.
#[derive(Debug, Clone)]
pub struct TraceFile {
    /// The file.
    pub path: PathBuf,
    /// The file stem (`tfcmac.partial` for `tfcmac.partial.csv`), the
    /// trace's name in legends and titles.
    pub label: String,
    /// The samples to draw.
    pub trace: Trace,
    /// For a partial trace cut before its first non-finite sample: that
    /// value, and how many samples the file had.
    pub truncated: Option<(NonFinite, usize)>,
}

/// The first sample (in time order; columns in CSV order within a sample)
/// at which a signal of `trace` is not finite.
pub fn first_non_finite(trace: &Trace) -> Option<NonFinite> {
    let dof = trace.dof.max(1);
    // (sample, CSV column index, what)
    let mut best: Option<(usize, usize, NonFinite)> = None;
    let mut offer = |sample: usize, col: usize, column: String, value: f64| {
        if best.as_ref().is_none_or(|b| (sample, col) < (b.0, b.1)) {
            best = Some((
                sample,
                col,
                NonFinite {
                    column,
                    sample,
                    value,
                },
            ));
        }
    };
    if let Some(k) = trace.t.iter().position(|v| !v.is_finite()) {
        offer(k, 0, "t".to_owned(), trace.t[k]);
    }
    let mut col = 1;
    for (name, per_joint, data) in trace.groups() {
        if let Some(i) = data.iter().position(|v| !v.is_finite()) {
            if per_joint {
                let j = i % dof;
                offer(i / dof, col + j, format!("{name}{}", j + 1), data[i]);
            } else {
                offer(i, col, name.to_owned(), data[i]);
            }
        }
        col += if per_joint { dof } else { 1 };
    }
    best.map(|b| b.2)
}

/// `trace` cut to its first `keep` samples.
fn truncate(trace: &mut Trace, keep: usize) {
    let dof = trace.dof;
    trace.t.truncate(keep);
    for v in [
        &mut trace.q,
        &mut trace.dq,
        &mut trace.q_des,
        &mut trace.dq_des,
        &mut trace.e,
        &mut trace.alpha,
        &mut trace.tau,
        &mut trace.f_hat,
        &mut trace.f_star,
    ] {
        v.truncate(keep * dof);
    }
    trace.l1.truncate(keep);
    trace.param_norm.truncate(keep);
}

/// Reads the trace CSV at `path` for drawing (see [`Trace::read_csv`] for
/// the format and its errors). A file named `NAME.partial.csv` (a failed
/// run's trace) keeps the samples before its first non-finite value and
/// reports the cut in [`TraceFile::truncated`]; a partial trace with no
/// finite sample, and any other trace with a non-finite value, is a
/// [`SimError::TraceFormat`] (bad input) naming the file, the line and the
/// column.
pub fn read_trace_file(path: &Path) -> Result<TraceFile, SimError> {
    let mut trace = Trace::read_csv(path)?;
    let name = path
        .file_name()
        .and_then(|s| s.to_str())
        .unwrap_or("trace.csv");
    let partial = name.ends_with(PARTIAL_SUFFIX) && name.len() > PARTIAL_SUFFIX.len();
    let label = path
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("trace")
        .to_owned();
    let mut truncated = None;
    if let Some(bad) = first_non_finite(&trace) {
        let reason = |extra: &str| {
            format!(
                "column `{}` is not finite (`{}`) at sample {}, t = {}{extra}",
                bad.column,
                bad.value,
                bad.sample,
                trace
                    .t
                    .get(bad.sample)
                    .map_or("?".to_owned(), f64::to_string)
            )
        };
        if !partial {
            return Err(SimError::TraceFormat {
                path: path.to_path_buf(),
                line: bad.line(),
                reason: reason(
                    "; only a failed run's `NAME.partial.csv` may end in non-finite values",
                ),
            });
        }
        if bad.sample == 0 {
            return Err(SimError::TraceFormat {
                path: path.to_path_buf(),
                line: bad.line(),
                reason: reason("; the partial trace has no finite sample to draw"),
            });
        }
        let total = trace.len();
        truncate(&mut trace, bad.sample);
        truncated = Some((bad, total));
    }
    Ok(TraceFile {
        path: path.to_path_buf(),
        label,
        trace,
        truncated,
    })
}
