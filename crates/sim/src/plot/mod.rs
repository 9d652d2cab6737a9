//! Figures from traces (SVG and PNG, bundled font, no system font libraries).

use std::path::{Path, PathBuf};

use crate::SimError;

/// Draws the standard figures for the trace stored in the CSV file `trace_csv`
/// into `out_dir` and returns the files written.
pub fn plot_trace_file(trace_csv: &Path, out_dir: &Path) -> Result<Vec<PathBuf>, SimError> {
    let _ = (trace_csv, out_dir);
    Err(SimError::Plot {
        path: out_dir.to_path_buf(),
        message: "plotting is not implemented yet".to_owned(),
    })
}
