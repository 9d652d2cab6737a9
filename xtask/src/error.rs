//! The error type of the xtask commands.

use std::path::PathBuf;

use sim::SimError;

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
    /// A command's input is inconsistent (a shard of another design, a
    /// scenario without the table a command needs); the message says what.
    Invalid(String),
    /// `--bless` found no results block to rewrite in the README.
    ReadmeMarkers {
        /// The README.
        path: PathBuf,
    },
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
            Error::Invalid(why) => write!(f, "{why}"),
            Error::ReadmeMarkers { path } => write!(
                f,
                "{}: no results block to bless (the lines `{}` … `{}`)",
                path.display(),
                crate::readme::BEGIN,
                crate::readme::END
            ),
        }
    }
}

impl From<SimError> for Error {
    fn from(e: SimError) -> Self {
        Error::Sim(e)
    }
}
