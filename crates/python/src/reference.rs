//! `ratfc.Reference`: a scenario's reference trajectory, for a loop of the
//! caller's own.

use std::path::PathBuf;

use numpy::PyArray1;
use pyo3::prelude::*;

use crate::convert::{finite_scalar, vector};
use crate::errors::{guard, sim_error};

/// The reference trajectory `q_d(t)` of a scenario (its `[reference]`
/// table: a sine per joint, or minimum-jerk moves through waypoints), with
/// its first two derivatives.
///
/// Example:
///     >>> r = ratfc.Reference.from_scenario("crates/sim/scenarios/paper.toml")
///     >>> q, qd, qdd = r.sample(0.0)
///     >>> q, qd
///     (array([0., 0.]), array([0.1, 0.1]))
#[pyclass(module = "ratfc", frozen)]
pub(crate) struct Reference {
    spec: sim::spec::ReferenceSpec,
    dof: usize,
}

#[pymethods]
impl Reference {
    /// The reference of the scenario file `path`.
    ///
    /// Raises `FileNotFoundError` for a missing file and `RatfcError` for an
    /// invalid scenario.
    ///
    /// Example:
    ///     >>> ratfc.Reference.from_scenario("crates/sim/scenarios/panda.toml").dof
    ///     7
    #[staticmethod]
    fn from_scenario(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        py.detach(|| {
            guard(|| {
                let scenario = sim::Scenario::load(&path).map_err(|e| sim_error(&e))?;
                Ok(Self {
                    dof: scenario.dof(),
                    spec: scenario.into_spec().reference,
                })
            })
        })
    }

    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.dof
    }

    /// `(q_d(t), q̇_d(t), q̈_d(t))`, each of shape `(dof,)`.
    ///
    /// Raises `RatfcError` for a non-finite `t`.
    ///
    /// Example:
    ///     >>> r = ratfc.Reference.from_scenario("crates/sim/scenarios/paper.toml")
    ///     >>> r.sample(1.5707963267948966)[0]
    ///     array([0.1, 0.1])
    #[allow(clippy::type_complexity)]
    fn sample<'py>(
        &self,
        py: Python<'py>,
        t: f64,
    ) -> PyResult<(
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
    )> {
        finite_scalar("t", t)?;
        let n = self.dof;
        let (mut q, mut dq, mut ddq) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        guard(|| {
            self.spec
                .trajectory()
                .sample_into(t, &mut q, &mut dq, &mut ddq);
            Ok(())
        })?;
        Ok((vector(py, q), vector(py, dq), vector(py, ddq)))
    }

    fn __repr__(&self) -> String {
        format!("Reference(dof={})", self.dof)
    }
}
