//! Integration tests: sim — the closed loop, the shipped scenario through the
//! library API, and the `sim` command line driven in-process (the real
//! binary is driven as a subprocess in `crates/sim/tests/cli.rs`).

// Sample times and determinism are checked for exact (bit-identical) values.
#![allow(
    clippy::float_cmp,
    reason = "exact sample times and bit-identical re-runs are the point"
)]

use std::path::{Path, PathBuf};

use adaptive_control::{
    ControlError, Controller, Measurement, ReferenceSample, SineReference, Telemetry,
};
use robot_dynamics::{Inertia, NoFriction, TwoLinkArm};
use sim::engine::{NoDisturbance, Plant};
use sim::spec::ControllerKind;
use sim::{
    ErrorKind, Experiment, Integrator, LoopConfig, Metrics, Run, RunOptions, RunOutput, Scenario,
    ScenarioSpec, SimError, Summary, Trace,
};

fn paper_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../crates/sim/scenarios/paper.toml")
}

fn paper() -> Scenario {
    Scenario::load(&paper_path()).expect("shipped scenario loads")
}

fn paper_spec() -> ScenarioSpec {
    paper().into_spec()
}

/// The completed run of `name` (a run that stopped early is an error).
fn run(s: &Scenario, name: &str) -> Result<RunOutput, SimError> {
    Experiment::new(s)
        .run(name, RunOptions::new())
        .and_then(Run::completed)
}

/// Every controller's completed run in file order, or the first failure.
fn compare(s: &Scenario) -> Result<Vec<RunOutput>, SimError> {
    Experiment::new(s)
        .run_all()
        .into_iter()
        .map(|(_, r)| r.and_then(Run::completed))
        .collect()
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sim-it-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

// ------------------------------------------------------------ stand-ins
// Test-only controllers: zero torque, and one that records its calls.

/// `τ = 0`; records every `(t, period)` it is called with.
#[derive(Default)]
struct ZeroTorque {
    calls: Vec<(f64, f64)>,
}

impl Controller for ZeroTorque {
    fn dof(&self) -> usize {
        2
    }
    fn update(
        &mut self,
        t: f64,
        period: f64,
        _m: Measurement<'_>,
        _r: ReferenceSample<'_>,
        tau: &mut [f64],
    ) -> Result<(), ControlError> {
        self.calls.push((t, period));
        tau.fill(0.0);
        Ok(())
    }
    fn reset(&mut self) {
        self.calls.clear();
    }
    fn telemetry(&self) -> Telemetry<'_> {
        Telemetry::default()
    }
}

/// Total energy `½ q̇ᵀ M q̇ + U(q)` of the paper's arm, with
/// `U = (m1 + m2) l1 g sin q1 + m2 l2 g sin(q1 + q2)` (so that `∂U/∂q = G`).
fn energy(arm: &TwoLinkArm, q: &[f64], qd: &[f64]) -> f64 {
    let m = arm.inertia(q).unwrap();
    let mut kin = 0.0;
    for i in 0..2 {
        for j in 0..2 {
            kin += 0.5 * qd[i] * m[(i, j)] * qd[j];
        }
    }
    let u = (arm.m1 + arm.m2) * arm.l1 * arm.g * q[0].sin()
        + arm.m2 * arm.l2 * arm.g * (q[0] + q[1]).sin();
    kin + u
}

fn free_swing(integrator: Integrator) -> (Trace, Vec<(f64, f64)>) {
    let arm = TwoLinkArm::paper();
    let plant = Plant {
        body: arm,
        friction: NoFriction,
        disturbance: NoDisturbance,
    };
    let cfg = LoopConfig {
        duration: 2.0,
        sample_time: 1e-3,
        integrator,
        q0: vec![0.3, 0.5],
        dq0: vec![0.0, 0.0],
        lambda: vec![40.0, 40.0],
    };
    let mut c = ZeroTorque::default();
    let trace = sim::engine::simulate(
        &plant,
        &mut c,
        &SineReference::paper(),
        &cfg,
        &mut |_, _| {},
    )
    .unwrap();
    (trace, c.calls)
}

fn max_energy_drift(trace: &Trace) -> f64 {
    let arm = TwoLinkArm::paper();
    let e0 = energy(&arm, &trace.q[0..2], &trace.dq[0..2]);
    (0..trace.len())
        .map(|k| {
            (energy(
                &arm,
                &trace.q[2 * k..2 * k + 2],
                &trace.dq[2 * k..2 * k + 2],
            ) - e0)
                .abs()
        })
        .fold(0.0, f64::max)
}

#[test]
fn free_swing_conserves_energy_at_fourth_order_and_with_dormand_prince() {
    let (coarse, _) = free_swing(Integrator::Rk4 { substeps: 1 });
    let (fine, _) = free_swing(Integrator::Rk4 { substeps: 2 });
    let (dp, _) = free_swing(Integrator::DormandPrince {
        rtol: 1e-11,
        atol: 1e-12,
        max_steps: 10_000,
    });
    // The arm really moves (a test on a resting arm would prove nothing).
    let swing = coarse.q.iter().map(|v| v.abs()).fold(0.0, f64::max);
    assert!(swing > 1.0, "arm barely moved: {swing}");
    let (d1, d2, d_dp) = (
        max_energy_drift(&coarse),
        max_energy_drift(&fine),
        max_energy_drift(&dp),
    );
    assert!(d1 < 1e-6, "RK4 energy drift {d1}");
    // Halving the step divides the error by about 2⁴ = 16.
    let ratio = d1 / d2;
    assert!(
        ratio > 10.0 && ratio < 24.0,
        "drift ratio {ratio} ({d1} vs {d2})"
    );
    assert!(d_dp < 1e-8, "Dormand–Prince energy drift {d_dp}");
}

#[test]
fn controller_is_sampled_every_ts_with_zero_order_hold() {
    let (trace, calls) = free_swing(Integrator::Rk4 { substeps: 3 });
    assert_eq!(calls.len(), 2001, "N + 1 samples");
    assert_eq!(trace.len(), 2001);
    for (k, &(t, period)) in calls.iter().enumerate() {
        assert_eq!(t, k as f64 * 1e-3);
        assert_eq!(period, 1e-3);
        assert_eq!(trace.t[k], t);
    }
    // Non-adaptive stand-in without f̂: those columns are absent, f* present.
    assert!(trace.f_hat.is_empty() && trace.param_norm.is_empty());
    assert_eq!(trace.f_star.len(), 2 * 2001);
}

// ------------------------------------------------------ shipped scenario

#[test]
fn paper_scenario_runs_every_controller() {
    let s = paper();
    let outs = compare(&s).unwrap();
    let names: Vec<&str> = outs.iter().map(|o| o.controller.as_str()).collect();
    assert_eq!(
        names,
        ["pd", "computed-torque", "rbf", "cmac", "rcmac", "tfcmac"]
    );
    for o in &outs {
        let m = &o.metrics;
        assert_eq!(o.trace.len(), 10_001, "{}", o.controller);
        assert_eq!(m.samples, 10_001);
        for v in m
            .rmse_q
            .iter()
            .chain(&m.rmse_dq)
            .chain(&m.rms_tau)
            .chain(&m.iae)
        {
            assert!(v.is_finite() && *v > 0.0, "{}: {m:?}", o.controller);
        }
        let kind = s.controller(&o.controller).unwrap().kind;
        assert_eq!(
            m.final_param_norm.is_some(),
            kind == ControllerKind::Neural,
            "{}",
            o.controller
        );
        assert_eq!(
            o.trace.f_hat.is_empty(),
            kind == ControllerKind::Pd,
            "{}",
            o.controller
        );
        // Initial error is the plant's offset from q_d(0) = 0.
        assert_eq!(&o.trace.e[0..2], &[-0.09, 0.09]);
    }
    // The exact-model controller brackets the comparison from above.
    let pd = &outs[0].metrics;
    let ct = &outs[1].metrics;
    for j in 0..2 {
        assert!(
            ct.rmse_q[j] < 0.5 * pd.rmse_q[j],
            "joint {j}: {} vs {}",
            ct.rmse_q[j],
            pd.rmse_q[j]
        );
    }
}

#[test]
fn computed_torque_f_hat_matches_independently_computed_f_star() {
    // The computed-torque controller uses the exact model: its f̂ is f* as
    // the controller computes it; the trace's f* is computed by `sim` from
    // the plant. They must agree.
    let out = run(&paper(), "computed-torque").unwrap();
    assert_eq!(out.trace.f_hat.len(), out.trace.f_star.len());
    for (a, b) in out.trace.f_hat.iter().zip(&out.trace.f_star) {
        approx::assert_relative_eq!(*a, *b, epsilon = 1e-9, max_relative = 1e-12);
    }
    // L₁ = ½ αᵀ M α ≥ 0 and recorded from α.
    assert!(out.trace.l1.iter().all(|v| *v >= 0.0));
    assert!(out.trace.l1[0] > 0.0);
}

#[test]
fn reruns_are_bit_identical_and_compare_equals_single_runs() {
    let s = paper();
    let a = run(&s, "tfcmac").unwrap();
    let b = run(&s, "tfcmac").unwrap();
    assert_eq!(a, b);
    let dir = scratch("determinism");
    a.write_files(&dir.join("a").tap_mkdir()).unwrap();
    b.write_files(&dir.join("b").tap_mkdir()).unwrap();
    for f in ["tfcmac.csv", "tfcmac.json"] {
        let x = std::fs::read(dir.join("a").join(f)).unwrap();
        let y = std::fs::read(dir.join("b").join(f)).unwrap();
        assert!(x == y, "{f} differs between re-runs");
    }
    let all = compare(&s).unwrap();
    let single: Vec<RunOutput> = s
        .controller_names()
        .iter()
        .map(|n| run(&s, n).unwrap())
        .collect();
    assert_eq!(all, single);
}

trait TapMkdir {
    fn tap_mkdir(self) -> Self;
}
impl TapMkdir for PathBuf {
    fn tap_mkdir(self) -> Self {
        std::fs::create_dir_all(&self).unwrap();
        self
    }
}

/// The paper's scenario with Coulomb friction smoothed to `0.02 tanh(q̇/0.01)`
/// (an error-controlled integrator cannot step through the stiction of a
/// discontinuous `sgn(q̇)`: its step size collapses) and the given integrator.
fn with_integrator(integrator: Integrator) -> Scenario {
    let mut s = paper_spec();
    s.integrator = integrator;
    s.plant.friction = robot_dynamics::FrictionModel::SmoothCoulomb(
        robot_dynamics::SmoothCoulomb::new(vec![0.02, 0.02], 0.01).unwrap(),
    );
    Scenario::new(s).unwrap()
}

#[test]
fn rmse_converges_as_substeps_shrink_and_rk4_agrees_with_dormand_prince() {
    let name = "tfcmac";
    let reference = run(
        &with_integrator(Integrator::DormandPrince {
            rtol: 1e-10,
            atol: 1e-12,
            max_steps: 100_000,
        }),
        name,
    )
    .unwrap();
    let rmse = |m: &Metrics| m.rmse_q.clone();
    let r_ref = rmse(&reference.metrics);
    let mut errs = Vec::new();
    for substeps in [1, 4, 16] {
        let out = run(&with_integrator(Integrator::Rk4 { substeps }), name).unwrap();
        let r = rmse(&out.metrics);
        let err = (0..2)
            .map(|j| (r[j] - r_ref[j]).abs() / r_ref[j])
            .fold(0.0, f64::max);
        // State difference at the end of the run, too.
        let last = out.trace.q.len() - 2;
        let dq = (0..2)
            .map(|j| (out.trace.q[last + j] - reference.trace.q[last + j]).abs())
            .fold(0.0, f64::max);
        errs.push((substeps, err, dq));
    }
    eprintln!("(substeps, relative RMSE gap, final max abs q gap): {errs:?}");
    // RK4 with the default single substep is already close to the
    // error-controlled reference...
    assert!(errs[0].1 < 1e-4, "{errs:?}");
    // ...and the gap shrinks as the substep shrinks.
    assert!(errs[1].1 < errs[0].1 && errs[2].1 < errs[1].1, "{errs:?}");
    assert!(errs[2].2 < errs[0].2, "{errs:?}");
}

#[test]
fn the_generic_chain_form_of_the_paper_arm_gives_the_same_run() {
    let two_link = paper();
    let mut chain = two_link.spec().clone();
    chain.plant.model = sim::spec::ModelSpec::Chain(robot_dynamics::SerialChain::paper_arm());
    // Through TOML and back, as a file would carry it.
    let chain = Scenario::from_toml_str(&chain.to_toml_string().unwrap()).unwrap();
    assert!(matches!(chain.plant.model, sim::spec::ModelSpec::Chain(_)));
    for name in ["pd", "computed-torque", "tfcmac"] {
        let a = run(&two_link, name).unwrap();
        let b = run(&chain, name).unwrap();
        for j in 0..2 {
            approx::assert_relative_eq!(
                a.metrics.rmse_q[j],
                b.metrics.rmse_q[j],
                max_relative = 1e-6
            );
        }
        let last = a.trace.q.len() - 2;
        approx::assert_abs_diff_eq!(a.trace.q[last], b.trace.q[last], epsilon = 1e-8);
    }
}

/// With the exact model and no robust term, `τ = f* + K_v α` turns Eq. (5)
/// into `M α̇ = −(K_v + V) α + τ_d`, so by the skew symmetry of `Ṁ − 2V`
/// (Eq. (9)) `L̇₁ = −αᵀ K_v α + αᵀ τ_d`. The recorded `L₁` must follow it; the
/// same check with the disturbance's sign flipped must fail, so the check
/// sees the sign convention of `τ_d` in Eq. (1).
#[test]
fn recorded_l1_follows_the_lyapunov_derivative_of_eq_9() {
    let mut s = paper_spec();
    let ct = s
        .controllers
        .iter_mut()
        .find(|c| c.name == "computed-torque")
        .unwrap();
    ct.gains.mu = 0.0;
    // A disturbance large enough to matter at the start: 20 cos t.
    s.plant.disturbance = sim::engine::DisturbanceModel::Sine(sim::engine::SineDisturbance {
        amplitude: vec![20.0, 20.0],
        frequency: vec![1.0, 1.0],
        phase: vec![std::f64::consts::FRAC_PI_2; 2],
        offset: vec![],
    });
    // A short sample time, so that the zero-order hold is close to the
    // continuous law the identity is derived for.
    s.duration = 0.5;
    s.sample_time = 1e-4;
    let s = Scenario::new(s).unwrap();
    let tr = run(&s, "computed-torque").unwrap().trace;
    let ts = 1e-4;
    let kv = [20.0, 20.0];
    let mismatch = |sign: f64| {
        let mut worst = 0.0f64;
        let mut scale = 0.0f64;
        for k in 5..tr.len() - 1 {
            let a = &tr.alpha[2 * k..2 * k + 2];
            let d = 20.0 * tr.t[k].cos() * sign;
            let predicted = -(kv[0] * a[0] * a[0] + kv[1] * a[1] * a[1]) + (a[0] + a[1]) * d;
            let numeric = (tr.l1[k + 1] - tr.l1[k - 1]) / (2.0 * ts);
            worst = worst.max((numeric - predicted).abs());
            scale = scale.max(predicted.abs());
        }
        worst / scale
    };
    let right = mismatch(1.0);
    let wrong = mismatch(-1.0);
    eprintln!("L̇₁ relative mismatch: {right} (flipped τ_d sign: {wrong})");
    assert!(right < 0.01, "L̇₁ mismatch {right}");
    assert!(
        wrong > 5.0 * right,
        "flipped-sign check did not fail: {wrong} vs {right}"
    );
}

// ------------------------------------------------------ failed runs

/// The paper's scenario with an absurd TFCMAC learning rate.
fn diverging_scenario() -> Scenario {
    let mut s = paper_spec();
    let c = s
        .controllers
        .iter_mut()
        .find(|c| c.name == "tfcmac")
        .unwrap();
    c.rates.as_mut().unwrap().consequents = 1e12;
    c.options.width_floor = None;
    Scenario::new(s).unwrap()
}

#[test]
fn a_diverging_run_is_a_typed_failure_not_a_nan_trace() {
    let err = run(&diverging_scenario(), "tfcmac").unwrap_err();
    assert_eq!(err.kind(), ErrorKind::RunFailed, "{err}");
}

#[test]
fn unknown_controller_is_bad_input() {
    let err = run(&paper(), "lqr").unwrap_err();
    assert!(matches!(err, SimError::UnknownController { .. }));
    assert_eq!(err.kind(), ErrorKind::BadInput);
}

// ------------------------------------------------------ command line

fn cli(args: &[&str]) -> u8 {
    let mut v = vec!["sim".to_owned()];
    v.extend(args.iter().map(|s| (*s).to_owned()));
    v.push("--quiet".to_owned());
    // Clap's help and usage text stays out of the test log.
    sim_cli::main_with_args_to(v, &mut Vec::new(), &mut Vec::new())
}

#[test]
fn cli_run_writes_trace_and_summary_equal_to_the_library_run() {
    let dir = scratch("cli-run");
    let p = paper_path();
    let code = cli(&[
        "run",
        p.to_str().unwrap(),
        "--controller",
        "tfcmac",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 0);
    let lib = run(&paper(), "tfcmac").unwrap();
    let trace = Trace::read_csv(&dir.join("tfcmac.csv")).unwrap();
    assert_eq!(trace, lib.trace);
    let json = std::fs::read_to_string(dir.join("tfcmac.json")).unwrap();
    // Byte-identical to the library's summary (parsing back could lose the
    // last bit: serde_json's default float parser is not round-trip exact).
    assert_eq!(
        json,
        serde_json::to_string_pretty(&Summary::from(&lib)).unwrap() + "\n"
    );
    let summary: Summary = serde_json::from_str(&json).unwrap();
    assert_eq!(summary.controller, "tfcmac");
    for (a, b) in summary.metrics.rmse_q.iter().zip(&lib.metrics.rmse_q) {
        approx::assert_relative_eq!(*a, *b, max_relative = 1e-15);
    }
    // Only the two outputs: no temporary files left behind.
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["tfcmac.csv", "tfcmac.json"]);
}

#[test]
fn cli_compare_check_and_plot_succeed_on_the_shipped_scenario() {
    let dir = scratch("cli-compare");
    let p = paper_path();
    assert_eq!(cli(&["check", p.to_str().unwrap()]), 0);
    assert_eq!(
        cli(&[
            "compare",
            p.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap()
        ]),
        0
    );
    let summary: Vec<Summary> =
        serde_json::from_str(&std::fs::read_to_string(dir.join("compare.json")).unwrap()).unwrap();
    assert_eq!(summary.len(), 6);
    let figs = dir.join("figs");
    assert_eq!(
        cli(&[
            "plot",
            dir.join("tfcmac.csv").to_str().unwrap(),
            "--out",
            figs.to_str().unwrap()
        ]),
        0
    );
    assert!(std::fs::read_dir(&figs).unwrap().count() > 0);
}

#[test]
fn cli_exit_codes_distinguish_bad_input_failed_runs_and_io() {
    let dir = scratch("cli-codes");
    let p = paper_path();
    let text = std::fs::read_to_string(&p).unwrap();
    let write = |name: &str, body: String| {
        let f = dir.join(name);
        std::fs::write(&f, body).unwrap();
        f.to_str().unwrap().to_owned()
    };
    // Bad input: 2.
    let unknown_key = write(
        "unknown.toml",
        text.replace("duration = 10.0", "duratoin = 10.0"),
    );
    let bad_value = write("bad.toml", text.replace("m1 = 0.8", "m1 = -0.8"));
    let not_toml = write("syntax.toml", text.replace("l1 = 1.0", "l1 = = 1.0"));
    for f in [&unknown_key, &bad_value, &not_toml] {
        assert_eq!(cli(&["check", f]), 2, "{f}");
        assert_eq!(cli(&["run", f, "--out", dir.to_str().unwrap()]), 2, "{f}");
        assert_eq!(cli(&["compare", f]), 2, "{f}");
    }
    assert_eq!(cli(&["run", p.to_str().unwrap(), "--controller", "lqr"]), 2);
    assert_eq!(cli(&["run"]), 2, "missing argument");
    assert_eq!(cli(&["frobnicate"]), 2, "unknown subcommand");
    assert_eq!(
        cli(&["run", p.to_str().unwrap(), "--bogus"]),
        2,
        "unknown flag"
    );
    let bad_csv = write("bad.csv", "t,q1\n0,1\n".to_owned());
    assert_eq!(
        cli(&["plot", &bad_csv, "--out", dir.join("f").to_str().unwrap()]),
        2
    );
    // Failed run: 3.
    let diverging = write(
        "diverge.toml",
        diverging_scenario().to_toml_string().unwrap(),
    );
    assert_eq!(
        cli(&[
            "run",
            &diverging,
            "--controller",
            "tfcmac",
            "--out",
            dir.join("d").to_str().unwrap()
        ]),
        3
    );
    // A missing input file is bad input too: 2 (scenario, trace, shard).
    let absent = dir.join("absent.toml");
    let absent = absent.to_str().unwrap();
    assert_eq!(cli(&["check", absent]), 2);
    assert_eq!(cli(&["run", absent, "--out", dir.to_str().unwrap()]), 2);
    assert_eq!(cli(&["compare", absent]), 2);
    assert_eq!(
        cli(&["sweep", absent, "-n", "1", "--out", dir.to_str().unwrap()]),
        2
    );
    let absent_csv = dir.join("absent.csv");
    assert_eq!(
        cli(&[
            "plot",
            absent_csv.to_str().unwrap(),
            "--out",
            dir.join("g").to_str().unwrap()
        ]),
        2
    );
    assert_eq!(cli(&["merge", absent_csv.to_str().unwrap()]), 2);
    let err = Scenario::load(Path::new(absent)).unwrap_err();
    assert!(matches!(err, SimError::Input { .. }), "{err:?}");
    // An output that cannot be written: 1 (the output directory is a file).
    assert_eq!(
        cli(&["run", p.to_str().unwrap(), "-c", "pd", "--out", &bad_csv]),
        1
    );
    assert_eq!(cli(&["compare", p.to_str().unwrap(), "--out", &bad_csv]), 1);
    // Help on every subcommand: 0.
    for sub in ["run", "compare", "plot", "check", "sweep", "merge"] {
        let mut out = Vec::new();
        let code = sim_cli::main_with_args_to(["sim", sub, "--help"], &mut out, &mut Vec::new());
        assert_eq!(code, 0, "{sub}");
        assert!(
            String::from_utf8(out).unwrap().contains("Usage: sim"),
            "{sub}"
        );
    }
}
