//! `ratfc.Controller`: a controller of a scenario, built exactly as a run
//! builds it, for a loop of the caller's own.

use std::path::PathBuf;
use std::sync::Mutex;

use adaptive_control::{Measurement, ReferenceSample};
use numpy::PyArray1;
use pyo3::buffer::PyBuffer;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{finite_scalar, floats, vector};
use crate::errors::{bad_input, control_error, guard, sim_error};

/// Joints up to which `update` keeps τ on the stack.
const SMALL: usize = 16;

/// The `out` argument of `update`: a writable, C-contiguous, 1-D buffer of
/// `n` float64 values (a numpy array, `array.array("d")`), reached through
/// the buffer protocol (cheaper than numpy's tracked borrow).
fn out_buffer(out: &Bound<'_, PyAny>, n: usize) -> PyResult<PyBuffer<f64>> {
    let describe = || {
        let what = out
            .get_type()
            .name()
            .map_or_else(|_| "?".to_owned(), |n| n.to_string());
        let dtype = out
            .getattr("dtype")
            .map_or_else(|_| String::new(), |d| format!(" of dtype {d}"));
        let shape = out
            .getattr("shape")
            .map_or_else(|_| String::new(), |s| format!(" and shape {s}"));
        bad_input(format!(
            "argument `out`: expected a 1-D float64 numpy array, got {what}{dtype}{shape}"
        ))
    };
    let buffer = PyBuffer::<f64>::get(out).map_err(|_| describe())?;
    if buffer.dimensions() != 1 {
        return Err(describe());
    }
    if buffer.item_count() != n {
        return Err(bad_input(format!(
            "argument `out`: expected {n} values, got {}",
            buffer.item_count()
        )));
    }
    if buffer.readonly() {
        return Err(bad_input("argument `out`: the array is read-only"));
    }
    if !buffer.is_c_contiguous() {
        return Err(bad_input("argument `out`: not contiguous"));
    }
    Ok(buffer)
}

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
    /// The controller `name` of `scenario`, built as a run builds it.
    fn built(scenario: &sim::Scenario, name: String) -> PyResult<Self> {
        let inner = sim::Experiment::new(scenario)
            .controller(&name)
            .map_err(|e| sim_error(&e))?;
        Ok(Self {
            dof: inner.dof(),
            inner: Mutex::new(inner),
            name,
            sample_time: scenario.sample_time,
        })
    }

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
                Self::built(&scenario, name)
            })
        })
    }

    /// A controller from keyword arguments that mirror the keys of a
    /// scenario's `[[controllers]]` table (`gains`, `options`, `input`,
    /// `rates`, `approximator`, as dicts, lists, numbers and strings), for
    /// the plant, timing and reference of `scenario` (a scenario file, or
    /// the shipped paper scenario when `None`).
    ///
    /// `kind` is the table's `kind` (`"pd"`, `"computed-torque"`,
    /// `"neural"`) or an approximator (`"tfcmac"`, `"cmac"`, `"rcmac"`,
    /// `"rbf"`: a `neural` controller whose `approximator` argument is that
    /// approximator's table); with `kind`, the keys are the whole table of
    /// a new controller called `name` (default: `kind`; it replaces the
    /// scenario's controller of that name, if any). Without `kind`, the
    /// keys are laid over the scenario's controller `name` as a scenario
    /// that `extends` it would (tables merge key by key, other values
    /// replace).
    ///
    /// The table goes through the scenario parser's serde structure and the
    /// scenario's checks, so errors are `sim`'s and name the key path
    /// (``controllers[6].gains.kv: expected 2 values, got 1``); an unknown
    /// key raises `RatfcError` naming it.
    ///
    /// Example:
    ///     >>> pd = ratfc.Controller.from_config(None, kind="pd",
    ///     ...     gains={"kv": [20.0, 20.0], "lambda": [40.0, 40.0], "mu": 0.3})
    ///     >>> pd.update(0.0, [0.09, -0.09], [0.0, 0.0], [0.0, 0.0], [0.1, 0.1], [0.0, 0.0])
    ///     array([-70.,  74.])
    ///     >>> fast = ratfc.Controller.from_config(None, name="tfcmac", rates={"consequents": 2e4})
    ///     >>> fast.name
    ///     'tfcmac'
    #[staticmethod]
    #[pyo3(signature = (scenario=None, kind=None, *, name=None, **keys))]
    fn from_config(
        py: Python<'_>,
        scenario: Option<PathBuf>,
        kind: Option<String>,
        name: Option<String>,
        keys: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let keys = guard(|| crate::config::keys_table(keys))?;
        py.detach(|| {
            guard(|| {
                let base = match &scenario {
                    Some(path) => sim::Scenario::load(path).map_err(|e| sim_error(&e))?,
                    None => sim::Scenario::paper(),
                };
                let (edited, name) = crate::config::scenario_with(base, kind, name, keys)?;
                Self::built(&edited, name)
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
    /// `out`: a writable, contiguous `float64` array of shape `(dof,)` (or
    /// another such buffer) to write τ into (and return) instead of a new
    /// array, for loops that call `update` at a high rate. The inputs are
    /// read first, so `out` may be one of them.
    ///
    /// Raises `RatfcError` for a wrong length, a NaN or a non-float
    /// argument (naming it), for an `out` that is not such an array, and
    /// when the controller refuses the sample; the controller's state (and
    /// `out`) is then unchanged.
    ///
    /// Example:
    ///     >>> pd = ratfc.Controller.from_scenario("crates/sim/scenarios/paper.toml", "pd")
    ///     >>> pd.update(0.0, [0.09, -0.09], [0.0, 0.0], [0.0, 0.0], [0.1, 0.1], [0.0, 0.0])
    ///     array([-70.,  74.])
    ///     >>> tau = np.zeros(2)
    ///     >>> _ = pd.update(0.0, [0.09, -0.09], [0.0, 0.0], [0.0, 0.0], [0.1, 0.1], [0.0, 0.0], out=tau)
    ///     >>> tau
    ///     array([-70.,  74.])
    #[pyo3(signature = (t, q, qd, q_des, qd_des, qdd_des, *, period=None, out=None))]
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
        out: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.dof;
        finite_scalar("t", t)?;
        let period = period.unwrap_or(self.sample_time);
        finite_scalar("period", period)?;
        let q = floats(q, "q", n)?;
        let qd = floats(qd, "qd", n)?;
        let q_des = floats(q_des, "q_des", n)?;
        let qd_des = floats(qd_des, "qd_des", n)?;
        let qdd_des = floats(qdd_des, "qdd_des", n)?;
        let mut update = |tau: &mut [f64]| {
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
                        tau,
                    )
                    .map_err(|e| control_error(&e))
            })
        };
        let mut tau = [0.0; SMALL];
        let mut heap = Vec::new();
        let tau: &mut [f64] = if n <= SMALL {
            &mut tau[..n]
        } else {
            heap.resize(n, 0.0);
            &mut heap
        };
        match out {
            None => {
                update(tau)?;
                Ok(PyArray1::from_slice(py, tau).into_any())
            }
            Some(out) => {
                let buffer = out_buffer(&out, n)?;
                update(tau)?;
                buffer.copy_from_slice(py, tau)?;
                Ok(out)
            }
        }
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
