//! The crate's one error type, how its variants are classified, and
//! [`Failure`]: why a run stopped (the one representation of it).

use adaptive_control::ControlError;
use robot_dynamics::DynamicsError;
use serde::{Deserialize, Serialize};

/// Everything that can go wrong when loading a scenario or running it.
///
/// [`SimError::kind`] classifies each variant as bad input, a failed run or
/// an output problem (the `sim` command turns that into its exit code).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// Error from the plant model.
    #[error(transparent)]
    Dynamics(#[from] DynamicsError),
    /// Error from a controller.
    #[error(transparent)]
    Control(#[from] ControlError),
    /// An input file (scenario, trace CSV, sweep shard) is missing or cannot
    /// be read: bad input, like a malformed file.
    #[error("cannot read input file `{path}`: {source}")]
    Input {
        /// The file.
        path: std::path::PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// Writing a file (or creating an output directory) failed, or another
    /// i/o error.
    #[error("i/o error on `{path}`: {source}")]
    Io {
        /// The file.
        path: std::path::PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// Drawing or encoding a figure failed.
    #[error("cannot draw figure `{path}`: {message}")]
    Plot {
        /// The figure file being written.
        path: std::path::PathBuf,
        /// What the plotting backend reported.
        message: String,
    },
    /// A scenario file is not valid TOML or does not match the schema
    /// (unknown key, wrong type, missing key).
    #[error("{}: {}line {line}, column {column}: {message}", scenario_name(file.as_deref()), key.as_deref().map(|k| format!("key `{k}`, ")).unwrap_or_default())]
    ScenarioParse {
        /// The scenario file, when the scenario was read from one
        /// (`Scenario::load`).
        file: Option<std::path::PathBuf>,
        /// Dotted key path of the offending entry (`controllers[2].gains.kv`),
        /// where it could be located.
        key: Option<String>,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What the parser reported.
        message: String,
        /// The URDF loader's own error, when the entry is `plant.model.urdf`
        /// and its file could not be loaded (the message says the same; the
        /// typed error names the URDF file, element and attribute).
        #[source]
        urdf: Option<Box<robot_dynamics::UrdfError>>,
    },
    /// A scenario value is well-typed but out of its admissible range, or the
    /// scenario is inconsistent.
    #[error("{}: key `{key}`: {reason}", scenario_name(file.as_deref()))]
    InvalidScenario {
        /// The scenario file, when the scenario was read from one
        /// (`Scenario::load`).
        file: Option<std::path::PathBuf>,
        /// Dotted key path, e.g. `controllers[5].rates.eta1`.
        key: String,
        /// Why the value is rejected.
        reason: String,
    },
    /// An argument of a library call that is not part of the scenario (a
    /// sweep's sample count or shard, the files to merge) is unusable.
    #[error("option `{option}`: {reason}")]
    InvalidOption {
        /// The option, as the call names it (`samples`, `shard`, `files`).
        option: &'static str,
        /// Why the value is rejected.
        reason: String,
    },
    /// The requested controller is not in the scenario.
    #[error("no controller named `{name}` in the scenario (available: {})", available.join(", "))]
    UnknownController {
        /// The name asked for.
        name: String,
        /// The names the scenario defines.
        available: Vec<String>,
    },
    /// A run stopped before its last sample (see [`Failure`]); the trace up
    /// to the last good sample is kept by the run that stopped.
    #[error("{0}")]
    Stopped(Box<Failure>),
    /// The error-controlled integrator could not meet its tolerance.
    #[error("integrator failed at t = {t} s: {reason}")]
    Integrator {
        /// Time reached (s).
        t: f64,
        /// What went wrong.
        reason: &'static str,
    },
    /// A trace CSV file is malformed.
    #[error("trace `{path}`, line {line}: {reason}")]
    TraceFormat {
        /// The file.
        path: std::path::PathBuf,
        /// 1-based line (1 is the header).
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// Serialising the metrics summary failed.
    #[error("cannot serialise summary: {0}")]
    Json(#[from] serde_json::Error),
    /// Serialising a scenario back to TOML failed.
    #[error("cannot serialise scenario: {0}")]
    TomlSer(#[from] toml::ser::Error),
}

/// What kind of problem a [`SimError`] is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum ErrorKind {
    /// The input is wrong: a scenario, trace or shard file that is missing,
    /// unreadable or malformed, an out-of-range value, an unknown name.
    BadInput,
    /// A run failed: divergence, integrator, plant or controller error.
    RunFailed,
    /// An output could not be written, or serialising one failed.
    Output,
}

impl SimError {
    /// Classifies the error: bad input, a failed run, or an output problem.
    ///
    /// ```
    /// use sim::{ErrorKind, Scenario};
    /// let missing = Scenario::load(std::path::Path::new("/no/such/file.toml")).unwrap_err();
    /// assert!(matches!(missing, sim::SimError::Input { .. }));
    /// assert_eq!(missing.kind(), ErrorKind::BadInput);
    /// ```
    pub fn kind(&self) -> ErrorKind {
        match self {
            Self::Input { .. }
            | Self::ScenarioParse { .. }
            | Self::InvalidScenario { .. }
            | Self::InvalidOption { .. }
            | Self::UnknownController { .. }
            | Self::TraceFormat { .. } => ErrorKind::BadInput,
            Self::Dynamics(_) | Self::Control(_) | Self::Stopped(_) | Self::Integrator { .. } => {
                ErrorKind::RunFailed
            }
            Self::Io { .. } | Self::Plot { .. } | Self::Json(_) | Self::TomlSer(_) => {
                ErrorKind::Output
            }
        }
    }

    /// Shorthand for [`SimError::InvalidScenario`].
    pub(crate) fn invalid(key: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::InvalidScenario {
            file: None,
            key: key.into(),
            reason: reason.into(),
        }
    }

    /// The same error, naming `path` as the scenario file it is about
    /// (scenario parse and check errors only; others are returned as they
    /// are).
    pub(crate) fn in_file(mut self, path: &std::path::Path) -> Self {
        if let Self::ScenarioParse { file, .. } | Self::InvalidScenario { file, .. } = &mut self {
            *file = Some(path.to_path_buf());
        }
        self
    }

    /// Shorthand for [`SimError::Input`].
    pub(crate) fn input(path: &std::path::Path, source: std::io::Error) -> Self {
        Self::Input {
            path: path.to_path_buf(),
            source,
        }
    }

    /// Shorthand for [`SimError::Io`].
    pub(crate) fn io(path: &std::path::Path, source: std::io::Error) -> Self {
        Self::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

/// What stopped a run early.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FailureKind {
    /// A signal became NaN or infinite.
    NonFinite,
    /// `|e_j|` exceeded `faults.error_bound`.
    ErrorBound {
        /// The bound (rad).
        bound: f64,
    },
    /// The controller, plant model or integrator returned an error.
    RunError {
        /// Its message.
        message: String,
    },
}

/// The diagnosis of a run that stopped early.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Failure {
    /// What happened.
    pub kind: FailureKind,
    /// Time at which it was detected (s).
    pub t: f64,
    /// The signal: `q`, `qd`, `tau`, `e` (or `run` for a [`FailureKind::RunError`]).
    pub signal: String,
    /// Joint index (0-based).
    pub index: usize,
    /// The offending value.
    pub value: f64,
    /// The last finite values of `signal` (all joints), at the last good
    /// sample; empty when there was none.
    pub last_finite: Vec<f64>,
    /// Number of samples kept in the trace.
    pub samples_kept: usize,
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.kind {
            FailureKind::NonFinite => write!(
                f,
                "run stopped at t = {} s: `{}`[{}] = {} is not finite",
                self.t, self.signal, self.index, self.value
            )?,
            FailureKind::ErrorBound { bound } => write!(
                f,
                "run stopped at t = {} s: |`{}`[{}]| = {} exceeds error_bound = {bound}",
                self.t,
                self.signal,
                self.index,
                self.value.abs()
            )?,
            FailureKind::RunError { message } => {
                write!(f, "run stopped at t = {} s: {message}", self.t)?;
            }
        }
        write!(
            f,
            "; last finite {} = {:?}; trace kept up to sample {}",
            self.signal,
            self.last_finite,
            self.samples_kept.saturating_sub(1)
        )
    }
}

/// How an error message names a scenario: its file when known.
fn scenario_name(file: Option<&std::path::Path>) -> String {
    match file {
        Some(p) => format!("scenario `{}`", p.display()),
        None => "scenario".to_owned(),
    }
}
