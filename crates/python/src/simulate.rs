//! `ratfc.run` and `ratfc.controller_names`: a scenario's runs, their traces
//! and metrics as numpy arrays and dicts.

use std::path::PathBuf;

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sim::{Experiment, Metrics, RunOptions, RunOutput, Scenario, SimError};

use crate::convert::{signal, vector};
use crate::errors::{RunFailed, guard, sim_error};

/// Runs the controller `controller` of the scenario file `path` (every
/// controller, in parallel, when `None`) and returns its trace and metrics.
///
/// For one controller the result is a dict of numpy arrays sampled at the
/// controller samples `t_k = k T_s`: `t` and `l1` (the Lyapunov function
/// `½ αᵀ M α`) of shape `(K,)`; `q`, `dq`, `q_des`, `dq_des`, `e`
/// (`q_des − q`), `alpha`, `tau` of shape `(K, dof)`; `f_hat` and `f_star`
/// (`(K, dof)`, `None` where the controller has no approximator or the model
/// term is unknown); `param_norm` (`(K,)`, `None` for a non-adaptive
/// controller); `saturated_samples` (per joint, the samples at which the
/// torque limit clipped τ); `controller`, `dof`; and `metrics`, a dict of
/// the `sim` metrics (`samples`, `rmse_q`, `rmse_dq`,
/// `max_error_after_settling`, `iae`, `rms_tau`, `tau_total_variation`
/// as arrays of shape `(dof,)`, `convergence_time` and `final_param_norm`
/// as floats or `None`). With `controller=None` the result maps each
/// controller name, in file order, to such a dict.
///
/// Raises `FileNotFoundError` for a missing file, `RatfcError` for an
/// invalid scenario or an unknown controller, and `RunFailed` when a run
/// stops early (the message says when, which signal and why).
///
/// Example:
///     >>> r = ratfc.run("crates/sim/scenarios/paper.toml", "tfcmac")
///     >>> r["q"].shape, r["metrics"]["rmse_q"].shape
///     ((10001, 2), (2,))
#[pyfunction]
#[pyo3(signature = (path, controller=None))]
pub(crate) fn run<'py>(
    py: Python<'py>,
    path: PathBuf,
    controller: Option<String>,
) -> PyResult<Bound<'py, PyDict>> {
    let outputs = py.detach(|| {
        guard(|| {
            let scenario = Scenario::load(&path).map_err(|e| sim_error(&e))?;
            let experiment = Experiment::new(&scenario);
            let runs = match &controller {
                Some(name) => vec![(name.clone(), experiment.run(name, RunOptions::new()))],
                None => experiment.run_all(),
            };
            runs.into_iter()
                .map(|(name, run)| completed(&name, run))
                .collect::<PyResult<Vec<(RunOutput, Vec<usize>)>>>()
        })
    })?;
    match controller {
        Some(_) => {
            let output = outputs.into_iter().next().ok_or_else(|| {
                crate::errors::InternalError::new_err("a run of one controller returned none")
            })?;
            output_dict(py, output.0, output.1)
        }
        None => {
            let all = PyDict::new(py);
            for (output, saturated) in outputs {
                let name = output.controller.clone();
                all.set_item(name, output_dict(py, output, saturated)?)?;
            }
            Ok(all)
        }
    }
}

/// The controller names of the scenario file `path`, in file order.
///
/// Example:
///     >>> ratfc.controller_names("crates/sim/scenarios/paper.toml")[:2]
///     ['pd', 'computed-torque']
#[pyfunction]
pub(crate) fn controller_names(py: Python<'_>, path: PathBuf) -> PyResult<Vec<String>> {
    py.detach(|| {
        guard(|| {
            let scenario = Scenario::load(&path).map_err(|e| sim_error(&e))?;
            Ok(scenario.controller_names())
        })
    })
}

/// The completed run with its per-joint saturated-sample counts, or the
/// error: an unknown controller as the scenario error, a run that stopped
/// early as [`RunFailed`] naming the controller.
fn completed(name: &str, run: Result<sim::Run, SimError>) -> PyResult<(RunOutput, Vec<usize>)> {
    let run = run.map_err(|e| sim_error(&e))?;
    let saturated = run.saturated_samples.clone();
    let output = run.completed().map_err(|e| match e {
        SimError::Stopped(_) => RunFailed::new_err(format!("controller `{name}`: {e}")),
        other => sim_error(&other),
    })?;
    Ok((output, saturated))
}

fn output_dict(
    py: Python<'_>,
    output: RunOutput,
    saturated_samples: Vec<usize>,
) -> PyResult<Bound<'_, PyDict>> {
    let RunOutput {
        controller,
        trace,
        metrics,
    } = output;
    let n = trace.dof;
    let d = PyDict::new(py);
    d.set_item("controller", controller)?;
    d.set_item("dof", n)?;
    d.set_item("t", vector(py, trace.t))?;
    for (key, values) in [
        ("q", trace.q),
        ("dq", trace.dq),
        ("q_des", trace.q_des),
        ("dq_des", trace.dq_des),
        ("e", trace.e),
        ("alpha", trace.alpha),
        ("tau", trace.tau),
    ] {
        d.set_item(key, signal(py, values, n)?)?;
    }
    for (key, values) in [("f_hat", trace.f_hat), ("f_star", trace.f_star)] {
        let value = if values.is_empty() {
            None
        } else {
            Some(signal(py, values, n)?)
        };
        d.set_item(key, value)?;
    }
    d.set_item("l1", vector(py, trace.l1))?;
    let param_norm = (!trace.param_norm.is_empty()).then(|| vector(py, trace.param_norm));
    d.set_item("param_norm", param_norm)?;
    d.set_item(
        "saturated_samples",
        PyArray1::from_vec(py, saturated_samples),
    )?;
    d.set_item("metrics", metrics_dict(py, metrics)?)?;
    Ok(d)
}

fn metrics_dict(py: Python<'_>, m: Metrics) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("samples", m.samples)?;
    let per_joint: [(&str, Vec<f64>); 6] = [
        ("rmse_q", m.rmse_q),
        ("rmse_dq", m.rmse_dq),
        ("max_error_after_settling", m.max_error_after_settling),
        ("iae", m.iae),
        ("rms_tau", m.rms_tau),
        ("tau_total_variation", m.tau_total_variation),
    ];
    for (key, values) in per_joint {
        let values: Bound<'_, PyArray1<f64>> = vector(py, values);
        d.set_item(key, values)?;
    }
    d.set_item("convergence_time", m.convergence_time)?;
    d.set_item("final_param_norm", m.final_param_norm)?;
    Ok(d)
}
