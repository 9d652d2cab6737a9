//! The adapter between xtask and the `sim` library: the one module that
//! knows the scenario schema. Everything else in xtask works on
//! [`Outcome`]s, [`crate::tune::Axis`] lists and parameter rows.

use std::path::{Path, PathBuf};

use sim::{SimError, Trace};

use crate::check::Failure;
use crate::tune::Axis;

/// Errors of the xtask commands.
#[derive(Debug)]
pub(crate) enum Error {
    /// The simulation library failed.
    Sim(SimError),
    /// A file could not be read or written.
    Io {
        /// The file.
        path: PathBuf,
        /// What failed.
        source: std::io::Error,
    },
    /// A JSON file is malformed.
    Json {
        /// The file.
        path: PathBuf,
        /// What the parser reported.
        source: serde_json::Error,
    },
    /// A run of the shipped scenario failed, so no table can be made.
    RunFailed {
        /// The controller.
        controller: String,
        /// Why.
        reason: String,
    },
    /// A part of the `sim` library API this command needs has not landed.
    ApiMissing(&'static str),
}

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Error::Sim(e) => write!(f, "{e}"),
            Error::Io { path, source } => write!(f, "{}: {source}", path.display()),
            Error::Json { path, source } => write!(f, "{}: {source}", path.display()),
            Error::RunFailed { controller, reason } => {
                write!(f, "the run of `{controller}` failed: {reason}")
            }
            Error::ApiMissing(what) => write!(
                f,
                "the `sim` library does not provide {what} yet; no result is produced"
            ),
        }
    }
}

impl From<SimError> for Error {
    fn from(e: SimError) -> Self {
        Error::Sim(e)
    }
}

/// Reads a file, naming it in the error.
pub(crate) fn read(path: &Path) -> Result<String, Error> {
    std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Writes a file (creating its directory), naming it in the error.
pub(crate) fn write(path: &Path, contents: &str) -> Result<(), Error> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|source| Error::Io {
            path: dir.to_path_buf(),
            source,
        })?;
    }
    std::fs::write(path, contents).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// The result of one closed-loop run.
#[derive(Debug, Clone)]
pub(crate) struct Outcome {
    /// Controller name.
    pub(crate) controller: String,
    /// RMSE of joint positions (rad).
    pub(crate) rmse_q: [f64; 2],
    /// RMSE of joint velocities (rad/s).
    pub(crate) rmse_qd: [f64; 2],
    /// The recorded run.
    pub(crate) trace: Trace,
}

/// One row of the parameter table of the report.
#[derive(Debug, Clone)]
pub(crate) struct ParamRow {
    /// Parameter.
    pub(crate) name: String,
    /// Value used.
    pub(crate) value: String,
    /// Where it comes from: `paper` or `chosen`.
    pub(crate) source: &'static str,
    /// Why this value (empty for stated values).
    pub(crate) reason: String,
}

/// Path of the shipped paper scenario.
pub(crate) fn scenario_path(root: &Path) -> PathBuf {
    root.join("crates/sim/scenarios/paper.toml")
}

/// A loaded scenario, with the variations the report and the tuner need.
#[derive(Debug, Clone)]
pub(crate) struct Setup {
    _private: (),
}

const MISSING: &str = "`sim::Scenario` (load, run, to_toml_string) and `sim::run`";

impl Setup {
    /// Loads the shipped paper scenario.
    pub(crate) fn load(root: &Path) -> Result<Self, Error> {
        let _ = scenario_path(root);
        Err(Error::ApiMissing(MISSING))
    }

    /// Controller names, in the scenario's order.
    pub(crate) fn controllers(&self) -> Vec<String> {
        Vec::new()
    }

    /// Runs `controller`.
    pub(crate) fn run(&self, controller: &str) -> Result<Outcome, Error> {
        let _ = controller;
        Err(Error::ApiMissing(MISSING))
    }

    /// The simulated duration (s).
    pub(crate) fn duration(&self) -> f64 {
        f64::NAN
    }

    /// The controller sample time (s).
    pub(crate) fn sample_time(&self) -> f64 {
        f64::NAN
    }

    /// The same scenario with another duration (s).
    pub(crate) fn with_duration(&self, duration: f64) -> Self {
        let _ = duration;
        self.clone()
    }

    /// The same scenario with another sample time (s).
    pub(crate) fn with_sample_time(&self, sample_time: f64) -> Self {
        let _ = sample_time;
        self.clone()
    }

    /// The same scenario with every learning rate of every scheme scaled by
    /// `factor`.
    pub(crate) fn with_rates_scaled(&self, factor: f64) -> Self {
        let _ = factor;
        self.clone()
    }

    /// The free parameters of `controller` (those the paper leaves
    /// unstated) and their current values.
    pub(crate) fn free_parameters(&self, controller: &str) -> (Vec<Axis>, Vec<f64>) {
        let _ = controller;
        (Vec::new(), Vec::new())
    }

    /// The same scenario with `controller`'s free parameters set to `values`
    /// (in the order of [`Setup::free_parameters`]).
    pub(crate) fn with_free_parameters(
        &self,
        controller: &str,
        values: &[f64],
    ) -> Result<Self, Error> {
        let _ = (controller, values);
        Err(Error::ApiMissing(MISSING))
    }

    /// Where the scenario departs from the gains, plant and initial state
    /// the paper states.
    pub(crate) fn stated_mismatches(&self) -> Vec<Failure> {
        Vec::new()
    }

    /// Every parameter used, with its source and, when chosen, the reason.
    pub(crate) fn parameter_rows(&self) -> Vec<ParamRow> {
        Vec::new()
    }

    /// The scenario as TOML.
    pub(crate) fn to_toml(&self) -> Result<String, Error> {
        Err(Error::ApiMissing(MISSING))
    }
}
