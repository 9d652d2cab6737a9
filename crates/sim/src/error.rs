//! The crate's one error type.

use adaptive_control::ControlError;
use robot_dynamics::DynamicsError;

/// Everything that can go wrong when loading a scenario or running it.
///
/// [`SimError::exit_code`] maps each variant onto the `sim` command's exit
/// codes: `2` bad input (including an input file that is missing or cannot
/// be read), `3` failed run, `1` other i/o (writing an output).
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
    #[error("scenario: {}line {line}, column {column}: {message}", key.as_deref().map(|k| format!("key `{k}`, ")).unwrap_or_default())]
    ScenarioParse {
        /// Dotted key path of the offending entry (`controllers[2].gains.kv`),
        /// where it could be located.
        key: Option<String>,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What the parser reported.
        message: String,
    },
    /// A scenario value is well-typed but out of its admissible range, or the
    /// scenario is inconsistent.
    #[error("scenario: key `{key}`: {reason}")]
    InvalidScenario {
        /// Dotted key path, e.g. `controllers[5].rates.eta1`.
        key: String,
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
    /// The plant state became NaN or infinite during a run.
    #[error("run diverged at t = {t} s: `{what}`[{index}] = {value}")]
    Diverged {
        /// Simulation time of the sample where it was detected (s).
        t: f64,
        /// Which signal (`q`, `qd`).
        what: &'static str,
        /// Joint index.
        index: usize,
        /// The value found.
        value: f64,
    },
    /// A fail-safe run ([`crate::run_robust`]) stopped early; the partial
    /// trace was kept.
    #[error("{0}")]
    Stopped(Box<crate::faults::Failure>),
    /// Some of several runs failed (`sim compare`); each failure was
    /// reported with its run, and the other runs completed.
    #[error("{} of {total} runs failed: {}", failed.len(), failed.join(", "))]
    RunsFailed {
        /// The names of the failed runs, in scenario order.
        failed: Vec<String>,
        /// How many runs there were.
        total: usize,
    },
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

impl SimError {
    /// Exit code of the `sim` command for this error: `2` for bad input (a
    /// scenario, a trace file, a sweep shard or a command-line value that is
    /// malformed, or an input file that is missing or unreadable), `3` for a
    /// run that failed (divergence, integrator, plant or controller error
    /// during the run; any failed run of `sim compare`), `1` for other i/o
    /// (an output that cannot be written) and serialisation failures.
    ///
    /// ```
    /// let missing = sim::Scenario::load(std::path::Path::new("/no/such/file.toml")).unwrap_err();
    /// assert!(matches!(missing, sim::SimError::Input { .. }));
    /// assert_eq!(missing.exit_code(), 2);
    /// ```
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Input { .. }
            | Self::ScenarioParse { .. }
            | Self::InvalidScenario { .. }
            | Self::UnknownController { .. }
            | Self::TraceFormat { .. } => 2,
            Self::Dynamics(_)
            | Self::Control(_)
            | Self::Diverged { .. }
            | Self::Stopped(_)
            | Self::RunsFailed { .. }
            | Self::Integrator { .. } => 3,
            Self::Io { .. } | Self::Plot { .. } | Self::Json(_) | Self::TomlSer(_) => 1,
        }
    }

    /// Shorthand for [`SimError::InvalidScenario`].
    pub(crate) fn invalid(key: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::InvalidScenario {
            key: key.into(),
            reason: reason.into(),
        }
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
