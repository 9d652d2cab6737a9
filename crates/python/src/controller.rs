//! `ratfc.Controller`: a controller of a scenario, built exactly as a run
//! builds it, for a loop of the caller's own.

use std::path::PathBuf;
use std::sync::Mutex;

use adaptive_control::{Measurement, ReferenceSample};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{finite_scalar, floats, vector};
use crate::errors::{control_error, guard, sim_error};

/// A joint-torque controller of a scenario (PD, computed torque, RBF, CMAC,
/// RCMAC, TFCMAC/RATFC: whatever the scenario's `[[controllers]]` define),
/// built exactly as `ratfc.run` builds it.
///
/// Example:
///     >>> c = ratfc.Controller.from_scenario("crates/sim/scenarios/paper.toml", "tfcmac")
///     >>> tau = c.update(0.0, [0.09, -0.09], [0.0, 0.0], [0.0, 0.0], [0.1, 0.1], [0.0, 0.0])
///     >>> tau.shape
///     (2,)
#[pyclass(module = "ratfc")]
pub(crate) struct Controller {
    // `Mutex` only to make the class `Sync`; methods take `&mut self` and
    // reach it through `get_mut` (no locking).
    inner: Mutex<Box<dyn adaptive_control::Controller + Send>>,
    name: String,
    dof: usize,
    sample_time: f64,
}

impl Controller {
    fn inner(&mut self) -> &mut (dyn adaptive_control::Controller + Send) {
        self.inner
            .get_mut()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .as_mut()
    }
}

#[pymethods]
impl Controller {
    /// The controller called `name` in the scenario file `path`.
    ///
    /// Raises `FileNotFoundError` for a missing file and `RatfcError` for an
    /// invalid scenario or a name the scenario does not have (the message
    /// lists the names it has).
    ///
    /// Example:
    ///     >>> pd = ratfc.Controller.from_scenario("crates/sim/scenarios/paper.toml", "pd")
    ///     >>> pd.dof, pd.sample_time
    ///     (2, 0.001)
    #[staticmethod]
    fn from_scenario(py: Python<'_>, path: PathBuf, name: String) -> PyResult<Self> {
        py.detach(|| {
            guard(|| {
                let scenario = sim::Scenario::load(&path).map_err(|e| sim_error(&e))?;
                let inner = sim::Experiment::new(&scenario)
                    .controller(&name)
                    .map_err(|e| sim_error(&e))?;
                Ok(Self {
                    dof: inner.dof(),
                    inner: Mutex::new(inner),
                    name,
                    sample_time: scenario.sample_time,
                })
            })
        })
    }

    /// The controller's name in its scenario.
    #[getter]
    fn name(&self) -> &str {
        &self.name
    }

    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.dof
    }

    /// The scenario's sample time `T_s` (s): the default `period` of
    /// `update`.
    #[getter]
    fn sample_time(&self) -> f64 {
        self.sample_time
    }

    /// One controller sample: the torque `τ` (shape `(dof,)`) for time `t`,
    /// the measured `q`, `qd` and the reference `q_des`, `qd_des`,
    /// `qdd_des`. `period` is the time since the previous update (default:
    /// the scenario's `sample_time`); adaptive controllers update their
    /// parameters with it.
    ///
    /// Raises `RatfcError` for a wrong length, a NaN or a non-float
    /// argument (naming it), and when the controller refuses the sample;
    /// the controller's state is then unchanged.
    ///
    /// Example:
    ///     >>> pd = ratfc.Controller.from_scenario("crates/sim/scenarios/paper.toml", "pd")
    ///     >>> pd.update(0.0, [0.09, -0.09], [0.0, 0.0], [0.0, 0.0], [0.1, 0.1], [0.0, 0.0])
    ///     array([-70.,  74.])
    #[pyo3(signature = (t, q, qd, q_des, qd_des, qdd_des, *, period=None))]
    fn update<'py>(
        &mut self,
        py: Python<'py>,
        t: f64,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        q_des: &Bound<'py, PyAny>,
        qd_des: &Bound<'py, PyAny>,
        qdd_des: &Bound<'py, PyAny>,
        period: Option<f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let n = self.dof;
        finite_scalar("t", t)?;
        let period = period.unwrap_or(self.sample_time);
        finite_scalar("period", period)?;
        let q = floats(q, "q", n)?;
        let qd = floats(qd, "qd", n)?;
        let q_des = floats(q_des, "q_des", n)?;
        let qd_des = floats(qd_des, "qd_des", n)?;
        let qdd_des = floats(qdd_des, "qdd_des", n)?;
        let mut tau = vec![0.0; n];
        guard(|| {
            self.inner()
                .update(
                    t,
                    period,
                    Measurement {
                        q: q.as_slice(),
                        dq: qd.as_slice(),
                    },
                    ReferenceSample {
                        q: q_des.as_slice(),
                        dq: qd_des.as_slice(),
                        ddq: qdd_des.as_slice(),
                    },
                    &mut tau,
                )
                .map_err(|e| control_error(&e))
        })?;
        Ok(vector(py, tau))
    }

    /// Restores the initial state (adaptive parameters, recurrent memory).
    fn reset(&mut self) -> PyResult<()> {
        guard(|| {
            self.inner().reset();
            Ok(())
        })
    }

    /// What the controller computed at its last update, as a dict:
    /// `alpha` (the sliding variable `α = ė + Λe`), `f_hat` (the
    /// approximator's output, `None` without one), `u_r` (the robust term,
    /// `None` without one), `saturated` (whether the torque was clipped) and
    /// `param_norm` (‖θ‖ of the adaptive parameters, `None` when not
    /// adaptive).
    ///
    /// Example:
    ///     >>> c = ratfc.Controller.from_scenario("crates/sim/scenarios/paper.toml", "tfcmac")
    ///     >>> _ = c.update(0.0, [0.09, -0.09], [0.0, 0.0], [0.0, 0.0], [0.1, 0.1], [0.0, 0.0])
    ///     >>> sorted(c.telemetry())
    ///     ['alpha', 'f_hat', 'param_norm', 'saturated', 'u_r']
    fn telemetry<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let (alpha, f_hat, u_r, saturated, param_norm) = guard(|| {
            let t = self.inner().telemetry();
            let some = |x: &[f64]| (!x.is_empty()).then(|| x.to_vec());
            Ok((
                t.alpha.to_vec(),
                some(t.f_hat),
                some(t.u_r),
                t.saturated,
                t.param_norm,
            ))
        })?;
        let d = PyDict::new(py);
        d.set_item("alpha", vector(py, alpha))?;
        d.set_item("f_hat", f_hat.map(|v| vector(py, v)))?;
        d.set_item("u_r", u_r.map(|v| vector(py, v)))?;
        d.set_item("saturated", saturated)?;
        d.set_item("param_norm", param_norm)?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "Controller(name={:?}, dof={}, sample_time={})",
            self.name, self.dof, self.sample_time
        )
    }
}
