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

/// Writes the scenario of a URDF arm to `file` (its text:
/// [`ArmScenario::to_toml_file_text`](crate::spec::arm::ArmScenario::to_toml_file_text)),
/// atomically, creating its directory, and returns it as read back from the
/// file. An existing `file` is kept unless `overwrite`
/// ([`SimError::InvalidOption`] `out`); a file that does not read back to
/// the derived scenario (its controllers, reference and initial state) is
/// an error too. What `sim init` does.
///
/// ```
/// # fn main() -> Result<(), Box<dyn std::error::Error>> {
/// let urdf = concat!(env!("CARGO_MANIFEST_DIR"), "/../robot-dynamics/robots/ur5.urdf");
/// let arm = sim::spec::arm::ArmScenario::from_urdf_file(urdf.as_ref(), Default::default())?;
/// let file = std::env::temp_dir().join(format!("ur5-doc-{}.toml", std::process::id()));
/// let scenario = sim::io::write_arm_scenario(&arm, &file, true)?;
/// assert_eq!(scenario.dof(), 6);
/// assert!(sim::io::write_arm_scenario(&arm, &file, false).is_err());
/// # std::fs::remove_file(&file)?;
/// # Ok(())
/// # }
/// ```
pub fn write_arm_scenario(
    arm: &crate::spec::arm::ArmScenario,
    file: &Path,
    overwrite: bool,
) -> Result<crate::spec::Scenario, SimError> {
    if file.exists() && !overwrite {
        return Err(SimError::InvalidOption {
            option: "out",
            reason: format!("`{}` exists (overwrite it explicitly)", file.display()),
        });
    }
    let text = arm.to_toml_file_text(file)?;
    if let Some(dir) = file.parent().filter(|d| !d.as_os_str().is_empty()) {
        create_dir(dir)?;
    }
    write_atomic(file, |w| w.write_all(text.as_bytes()))?;
    let back = crate::spec::Scenario::load(file)?;
    let derived = arm.scenario();
    if back.controllers != derived.controllers
        || back.reference != derived.reference
        || back.initial_state != derived.initial_state
    {
        return Err(SimError::InvalidOption {
            option: "out",
            reason: format!(
                "the written `{}` does not read back to the derived scenario",
                file.display()
            ),
        });
    }
    Ok(back)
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
