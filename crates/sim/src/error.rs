//! The crate's one error type.

use adaptive_control::ControlError;
use robot_dynamics::DynamicsError;

/// Everything that can go wrong when loading a scenario or running it.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// Error from the plant model.
    #[error(transparent)]
    Dynamics(#[from] DynamicsError),
    /// Error from a controller.
    #[error(transparent)]
    Control(#[from] ControlError),
    /// Reading or writing a file failed.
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
}
