//! The module's exceptions and the mapping of Rust errors (and panics) to
//! them.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;

use pyo3::PyErr;
use pyo3::create_exception;
use pyo3::exceptions::{PyFileNotFoundError, PyRuntimeError, PyValueError};

create_exception!(
    ratfc,
    RatfcError,
    PyValueError,
    "Bad input: an argument of the wrong shape or dtype, a NaN, an invalid scenario or URDF, an unknown controller. The message is the Rust library's and names the argument or key."
);
create_exception!(
    ratfc,
    RunFailed,
    PyRuntimeError,
    "A run or an evaluation that started from valid input went wrong (a diverging state, a non-finite torque, an integrator failure); the message says where and why."
);
create_exception!(
    ratfc,
    InternalError,
    PyRuntimeError,
    "A panic inside the Rust library (a bug): caught at the boundary, so that it never aborts the interpreter."
);

/// Bad input with `message`.
pub(crate) fn bad_input(message: impl Into<String>) -> PyErr {
    RatfcError::new_err(message.into())
}

/// A `sim` error as a Python exception: a missing input file is
/// `FileNotFoundError`, other bad input `RatfcError`, the rest `RunFailed`;
/// the message is the error's own.
pub(crate) fn sim_error(e: &sim::SimError) -> PyErr {
    if let sim::SimError::Input { source, .. } = e
        && source.kind() == std::io::ErrorKind::NotFound
    {
        return PyFileNotFoundError::new_err(e.to_string());
    }
    match e.kind() {
        sim::ErrorKind::BadInput => RatfcError::new_err(e.to_string()),
        _ => RunFailed::new_err(e.to_string()),
    }
}

/// A URDF error: `FileNotFoundError` when `path` does not exist, otherwise
/// `RatfcError`; the message (naming the file) is the error's own.
pub(crate) fn urdf_error(e: &robot_dynamics::UrdfError, path: &Path) -> PyErr {
    let missing = matches!(e, robot_dynamics::UrdfError::Read { .. })
        && std::fs::metadata(path).is_err_and(|io| io.kind() == std::io::ErrorKind::NotFound);
    if missing {
        PyFileNotFoundError::new_err(e.to_string())
    } else {
        RatfcError::new_err(e.to_string())
    }
}

/// A dynamics error (inputs are checked before the call, so what is left is
/// a singular inertia matrix or an overflow): `RatfcError`.
pub(crate) fn dynamics_error(e: &robot_dynamics::DynamicsError) -> PyErr {
    RatfcError::new_err(e.to_string())
}

/// A controller error: `RatfcError` (the input was refused, or it drove the
/// controller to a non-finite signal; either way τ was not written).
pub(crate) fn control_error(e: &adaptive_control::ControlError) -> PyErr {
    RatfcError::new_err(e.to_string())
}

/// Runs `f`, turning a panic into [`InternalError`] so that no panic
/// crosses into Python.
pub(crate) fn guard<T>(f: impl FnOnce() -> Result<T, PyErr>) -> Result<T, PyErr> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(result) => result,
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| (*s).to_owned())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic payload".to_owned());
            Err(InternalError::new_err(format!(
                "internal error in the Rust library (a bug, please report it): {what}"
            )))
        }
    }
}
