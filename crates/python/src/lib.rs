//! `ratfc`: the Python module (PyO3). A thin binding of the workspace's
//! crates: `Chain` (robot-dynamics), `Controller` (a scenario's controller,
//! adaptive-control through sim), `Reference`, `run`, `sweep` and
//! `controller_names` (sim).
//! Every argument is checked in [`convert`] before a Rust call, every Rust
//! error becomes a Python exception with the same message ([`errors`]),
//! and every call runs under [`errors::guard`], so no panic reaches Python.

mod config;
mod controller;
mod convert;
mod dynamics;
mod errors;
mod reference;
mod simulate;

use pyo3::prelude::*;

/// Raises `InternalError` through a deliberate panic inside the guard: the
/// tests' check that no panic crosses into Python.
#[pyfunction]
fn _panic_for_tests() -> PyResult<()> {
    errors::guard(|| panic!("deliberate panic for the tests"))
}

/// The RATFC controller of Guan, Lin et al. (IEEE Access 2018), its
/// baselines, the manipulator dynamics and the closed-loop simulator, from
/// Python.
///
/// - `Chain`: a serial chain from URDF or the paper's two-link arm; M, V,
///   G, forward and inverse dynamics as numpy arrays.
/// - `Controller`: a scenario's controller for a loop of your own.
/// - `Reference`: a scenario's reference trajectory.
/// - `run`: a scenario's runs, their traces and metrics; `sweep`: a
///   Monte Carlo sweep with a seed; `write_arm_scenario`: a scenario for
///   a URDF arm.
/// - `RatfcError` (a `ValueError`): bad input; `RunFailed`: a run that
///   stopped early; `InternalError`: a bug caught at the boundary.
///
/// Example:
///     >>> import ratfc
///     >>> arm = ratfc.Chain.paper_arm()
///     >>> arm.inverse_dynamics([0.0, 0.0], [0.0, 0.0], [0.0, 0.0])
///     array([52.92, 22.54])
#[pymodule]
fn ratfc(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_class::<dynamics::Chain>()?;
    m.add_class::<controller::Controller>()?;
    m.add_class::<reference::Reference>()?;
    m.add_function(wrap_pyfunction!(simulate::run, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::controller_names, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::write_arm_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(_panic_for_tests, m)?)?;
    m.add("RatfcError", py.get_type::<errors::RatfcError>())?;
    m.add("RunFailed", py.get_type::<errors::RunFailed>())?;
    m.add("InternalError", py.get_type::<errors::InternalError>())?;
    Ok(())
}
