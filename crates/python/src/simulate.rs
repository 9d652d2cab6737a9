//! `ratfc.run` and `ratfc.controller_names`: a scenario's runs, their traces
//! and metrics as numpy arrays and dicts; `ratfc.write_arm_scenario`: a
//! scenario for a URDF arm.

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

/// Writes a scenario for the URDF arm `urdf` to `out` and returns `out`:
/// a minimum-jerk reference inside the URDF's limits and every controller
/// (PD, computed torque and the four networks), with the gains, learning
/// rates and input ranges derived by the rules of the shipped arm
/// scenarios (what `sim init` writes; `docs/robots.md`, "Your own arm").
/// `base` and `tip` name the chain's links (defaults: the single root, the
/// end of the chain when there is one); `locked` maps joints to the
/// positions they are held at (rad or m). The URDF's path in the file is
/// relative to the file. The networks are untuned starting points.
///
/// Raises `FileNotFoundError` for a missing URDF, `RatfcError` for a URDF
/// or an option that is refused (the message names the file and element, or
/// the option or joint) and when `out` exists and `overwrite` is false.
///
/// Example:
///     >>> import pathlib, tempfile
///     >>> out = pathlib.Path(tempfile.mkdtemp()) / "ur5.toml"
///     >>> path = ratfc.write_arm_scenario("crates/robot-dynamics/robots/ur5.urdf", out)
///     >>> ratfc.controller_names(path)
///     ['pd', 'computed-torque', 'rbf', 'cmac', 'rcmac', 'tfcmac']
#[pyfunction]
#[pyo3(signature = (urdf, out, base=None, tip=None, locked=None, overwrite=false))]
pub(crate) fn write_arm_scenario(
    py: Python<'_>,
    urdf: PathBuf,
    out: PathBuf,
    base: Option<String>,
    tip: Option<String>,
    locked: Option<std::collections::BTreeMap<String, f64>>,
    overwrite: bool,
) -> PyResult<String> {
    let locked = locked.unwrap_or_default();
    for (joint, &p) in &locked {
        crate::convert::finite_scalar(&format!("locked[{joint:?}]"), p)?;
    }
    py.detach(|| {
        guard(|| {
            let options = robot_dynamics::UrdfOptions {
                base,
                tip,
                locked,
                ..Default::default()
            };
            let model = sim::spec::UrdfModel::load(&urdf, options)
                .map_err(|e| crate::errors::urdf_error(&e, &urdf))?;
            let arm = sim::spec::arm::ArmScenario::from_urdf(model).map_err(|e| sim_error(&e))?;
            sim::io::write_arm_scenario(&arm, &out, overwrite).map_err(|e| sim_error(&e))?;
            Ok(out.to_string_lossy().into_owned())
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

/// A Monte Carlo sweep of the scenario file `path` (it needs a `[sweep]`
/// table): `samples` samples drawn from `seed`, each run with every
/// controller the sweep names, on `threads` threads. A sample is a pure
/// function of `(scenario, seed, index)`, so the thread count changes no
/// number, and the result equals `sim sweep`'s on the same arguments.
///
/// Returns a dict: `seed`, `samples`, `params` (the drawn keys), `values`
/// (the drawn values, shape `(samples, len(params))`), `controllers`
/// (per controller name, in scenario order, a dict of per-sample arrays:
/// `rmse` (the joint-averaged RMSE, `(samples,)`), `rmse_q` and `rms_tau`
/// (`(samples, dof)`), `ok` (bool, `(samples,)`) and `failure` (a list of
/// `None` or the reason a sample's run stopped); the numbers of a failed
/// sample are NaN, marked by `ok` and `failure`), and `summary` (`sim`'s
/// statistics: per controller `ok`, `failures`, `mean_rmse`,
/// `median_rmse`, `p95_rmse`, `worst_rmse`, `worst_sample`;
/// `failure_count` and `failed`, a list of `(sample, controller, reason)`).
///
/// Raises `FileNotFoundError` for a missing file, `RatfcError` for an
/// invalid scenario, one without `[sweep]`, `samples` or `threads` of 0.
///
/// Example:
///     >>> s = ratfc.sweep("crates/python/tests/data/sweep-short.toml", 3, seed=7)
///     >>> s["values"].shape, s["controllers"]["pd"]["rmse"].shape
///     ((3, 2), (3,))
///     >>> s["summary"]["controllers"]["pd"]["ok"]
///     3
#[pyfunction]
#[pyo3(signature = (path, samples, seed, threads=1))]
pub(crate) fn sweep<'py>(
    py: Python<'py>,
    path: PathBuf,
    samples: usize,
    seed: u64,
    threads: usize,
) -> PyResult<Bound<'py, PyDict>> {
    if threads == 0 {
        return Err(crate::errors::bad_input(
            "argument `threads`: must be at least 1",
        ));
    }
    let (scenario, records) = py.detach(|| {
        guard(|| {
            let scenario = Scenario::load(&path).map_err(|e| sim_error(&e))?;
            let options = sim::build::SweepOptions {
                samples,
                seed,
                shard: sim::build::Shard::ALL,
            };
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .map_err(|e| RunFailed::new_err(format!("cannot start {threads} threads: {e}")))?;
            let records = pool
                .install(|| sim::sweep(&scenario, &options, &|| ()))
                .map_err(|e| sim_error(&e))?;
            Ok((scenario, records))
        })
    })?;
    let spec = scenario.sweep.as_ref().ok_or_else(|| {
        crate::errors::InternalError::new_err("a sweep ran without a [sweep] table")
    })?;
    let params: Vec<String> = spec.params.iter().map(|p| p.key.clone()).collect();
    let names = sim::build::controllers(&scenario, spec);
    let n = scenario.dof();
    let d = PyDict::new(py);
    d.set_item("seed", seed)?;
    d.set_item("samples", samples)?;
    d.set_item("params", params.clone())?;
    // Records come in (sample, controller) order.
    let mut values = Vec::with_capacity(samples * params.len());
    for r in records.iter().step_by(names.len().max(1)) {
        values.extend_from_slice(&r.values);
    }
    d.set_item("values", signal(py, values, params.len())?)?;
    let per = PyDict::new(py);
    for (c, name) in names.iter().enumerate() {
        let mine: Vec<&sim::build::Record> = records.iter().skip(c).step_by(names.len()).collect();
        let padded = |v: &[f64]| {
            if v.len() == n {
                v.to_vec()
            } else {
                vec![f64::NAN; n]
            }
        };
        let e = PyDict::new(py);
        e.set_item("rmse", vector(py, mine.iter().map(|r| r.rmse).collect()))?;
        e.set_item(
            "rmse_q",
            signal(py, mine.iter().flat_map(|r| padded(&r.rmse_q)).collect(), n)?,
        )?;
        e.set_item(
            "rms_tau",
            signal(
                py,
                mine.iter().flat_map(|r| padded(&r.rms_tau)).collect(),
                n,
            )?,
        )?;
        let ok: Vec<bool> = mine.iter().map(|r| r.failure.is_none()).collect();
        e.set_item("ok", PyArray1::from_vec(py, ok))?;
        let failure: Vec<Option<String>> = mine.iter().map(|r| r.failure.clone()).collect();
        e.set_item("failure", failure)?;
        per.set_item(name, e)?;
    }
    d.set_item("controllers", per)?;
    let summary = sim::build::summarize(seed, &params, &records);
    let s = PyDict::new(py);
    let stats = PyDict::new(py);
    for c in &summary.controllers {
        let e = PyDict::new(py);
        e.set_item("ok", c.ok)?;
        e.set_item("failures", c.failures)?;
        e.set_item("mean_rmse", c.mean_rmse)?;
        e.set_item("median_rmse", c.median_rmse)?;
        e.set_item("p95_rmse", c.p95_rmse)?;
        e.set_item("worst_rmse", c.worst_rmse)?;
        e.set_item("worst_sample", c.worst_sample)?;
        stats.set_item(&c.controller, e)?;
    }
    s.set_item("controllers", stats)?;
    s.set_item("failure_count", summary.failure_count)?;
    let failed: Vec<(usize, String, String)> = summary
        .failed
        .iter()
        .map(|f| (f.sample, f.controller.clone(), f.reason.clone()))
        .collect();
    s.set_item("failed", failed)?;
    d.set_item("summary", s)?;
    Ok(d)
}
