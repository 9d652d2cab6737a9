//! The io layer: everything the library writes or reads besides scenario
//! files: traces (CSV), run summaries (JSON), the partial trace and the
//! saturation count of a run, the per-sample files of a sweep. Every file is
//! written atomically ([`write_atomic`]).

mod records;
mod trace_csv;

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

pub use crate::atomic::write_atomic;
pub use records::{
    merge, read_records_csv, write_records_csv, write_summary_files, write_sweep_files,
};

use crate::SimError;
use crate::build::{Run, RunOutput};
use crate::engine::Metrics;

/// The JSON summary of a run: the controller's name and its metrics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Summary {
    /// Controller name.
    pub controller: String,
    /// The metrics.
    pub metrics: Metrics,
}

impl From<&RunOutput> for Summary {
    fn from(o: &RunOutput) -> Self {
        Self {
            controller: o.controller.clone(),
            metrics: o.metrics.clone(),
        }
    }
}

/// Writes `value` as pretty-printed JSON, atomically.
pub fn write_json<T: Serialize + ?Sized>(path: &Path, value: &T) -> Result<(), SimError> {
    // Serialise first, so that a serialisation error leaves no file at all.
    let text = serde_json::to_string_pretty(value)?;
    write_atomic(path, |w| {
        w.write_all(text.as_bytes())?;
        w.write_all(b"\n")
    })
}

/// Creates `dir` (and its parents) unless it exists.
pub fn create_dir(dir: &Path) -> Result<(), SimError> {
    if dir.exists() && !dir.is_dir() {
        return Err(SimError::io(
            dir,
            std::io::Error::new(
                std::io::ErrorKind::AlreadyExists,
                "exists and is not a directory (the output must be a directory)",
            ),
        ));
    }
    std::fs::create_dir_all(dir).map_err(|e| SimError::io(dir, e))
}

impl RunOutput {
    /// Writes `DIR/NAME.csv` (the trace) and `DIR/NAME.json` (the
    /// [`Summary`]), each atomically; returns both paths.
    pub fn write_files(&self, dir: &Path) -> Result<(PathBuf, PathBuf), SimError> {
        let csv = dir.join(format!("{}.csv", self.controller));
        let json = dir.join(format!("{}.json", self.controller));
        self.trace.write_csv(&csv)?;
        write_json(&json, &Summary::from(self))?;
        Ok((csv, json))
    }
}

impl Run {
    /// For a run that stopped early and kept samples, writes its trace up to
    /// the failure to `DIR/NAME.partial.csv` and returns the path.
    pub fn write_partial(&self, dir: &Path) -> Result<Option<PathBuf>, SimError> {
        if self.failure.is_none() && self.metrics.is_some() || self.trace.t.is_empty() {
            return Ok(None);
        }
        create_dir(dir)?;
        let path = dir.join(format!("{}.partial.csv", self.controller));
        self.trace.write_csv(&path)?;
        Ok(Some(path))
    }

    /// Writes `DIR/NAME.saturation.json`: how often each joint's torque was
    /// clipped by `torque_limit`.
    pub fn write_saturation(&self, dir: &Path, torque_limit: &[f64]) -> Result<PathBuf, SimError> {
        create_dir(dir)?;
        let path = dir.join(format!("{}.saturation.json", self.controller));
        write_json(
            &path,
            &serde_json::json!({
                "controller": self.controller,
                "torque_limit": torque_limit,
                "samples": self.trace.len(),
                "saturated_samples": self.saturated_samples,
            }),
        )?;
        Ok(path)
    }
}
