//! Faults, fail-safe runs and Monte Carlo sweeps, each checked against an
//! independent reconstruction (closed forms, the plant's own `f*`, the
//! controller law) rather than against recorded numbers.

#![allow(
    clippy::float_cmp,
    reason = "several checks are exact (bit-identical) on purpose"
)]

use std::path::{Path, PathBuf};

use adaptive_control::{ComputedTorque, Controller, Measurement, ReferenceSample};
use robot_dynamics::TwoLinkArm;
use sim::build::{Record, Shard, SweepOptions};
use sim::engine::{
    Disturbance, DisturbanceEvent, DisturbanceModel, FaultedDisturbance, NoDisturbance, NoiseSpec,
    Plant,
};
use sim::spec::{Distribution, FaultSpec, SweepParam, SweepSpec};
use sim::{FailureKind, Scenario, ScenarioSpec};

use crate::{run, run_robust};

fn scenario_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(name)
}

fn paper() -> ScenarioSpec {
    Scenario::load(&scenario_path("paper.toml"))
        .unwrap()
        .into_spec()
}

/// A fresh temporary directory of one test, removed when dropped (also when
/// the test fails). The name carries the test's name, the process id and
/// the time, so that no other test, no other test process and no leftover
/// of an earlier process with the same (reused) pid shares it.
struct Scratch(PathBuf);

impl Scratch {
    fn new(name: &str) -> Self {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos());
        let dir =
            std::env::temp_dir().join(format!("sim-robust-{name}-{}-{nanos}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        Self(dir)
    }
}

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The paper scenario, shortened to `duration`, with only the named
/// controllers.
fn short_spec(duration: f64, keep: &[&str]) -> ScenarioSpec {
    let mut s = paper();
    s.duration = duration;
    s.controllers.retain(|c| keep.contains(&c.name.as_str()));
    s
}

fn short(duration: f64, keep: &[&str]) -> Scenario {
    Scenario::new(short_spec(duration, keep)).unwrap()
}

fn with_faults(s: Scenario, f: FaultSpec) -> Scenario {
    s.edit(|s| s.faults = Some(f)).unwrap()
}

fn arm(s: &Scenario) -> TwoLinkArm {
    *s.plant.model.two_link().expect("a two-link plant")
}

#[test]
fn without_faults_the_robust_loop_is_bit_identical_to_run() {
    let s = short(
        0.3,
        &["pd", "computed-torque", "rbf", "cmac", "rcmac", "tfcmac"],
    );
    for name in s.controller_names() {
        let a = run(&s, &name).unwrap();
        let b = run_robust(&s, &name).unwrap();
        assert!(b.failure.is_none(), "{name}");
        assert_eq!(a.trace, b.trace, "{name}");
        assert_eq!(Some(a.metrics), b.metrics, "{name}");
        assert_eq!(b.saturated_samples, [0, 0]);
    }
}

#[test]
fn shipped_fault_scenarios_run_and_report_the_nominal_metrics() {
    for f in [
        "faults-payload.toml",
        "faults-mismatch.toml",
        "faults-friction.toml",
        "faults-disturbance.toml",
        "faults-noise.toml",
        "faults-delay.toml",
        "faults-torque-limit.toml",
    ] {
        let mut s = Scenario::load(&scenario_path(f)).unwrap().into_spec();
        assert!(s.faults.as_ref().is_some_and(|x| !x.is_empty()), "{f}");
        // Long enough to pass the 3 s step; PD only, to keep the test short.
        s.duration = 3.5;
        s.controllers.retain(|c| c.name == "pd");
        let s = Scenario::new(s).unwrap();
        let r = run_robust(&s, "pd").unwrap();
        assert!(r.failure.is_none(), "{f}: {:?}", r.failure);
        let m = r.metrics.unwrap();
        assert_eq!(m.samples, 3501, "{f}");
        assert!(m.rmse_q.iter().all(|x| x.is_finite() && *x > 0.0), "{f}");
    }
}

#[test]
fn payload_step_changes_the_plant_at_the_stated_time() {
    let s = with_faults(
        short(0.5, &["pd"]),
        FaultSpec {
            payload: Some(sim::spec::PayloadChange {
                at: 0.25,
                m1: 1.0,
                m2: 1.5,
                mass: 0.0,
                com: [0.0; 3],
            }),
            ..FaultSpec::default()
        },
    );
    let r = run_robust(&s, "pd").unwrap();
    let tr = &r.trace;
    let nominal = arm(&s);
    let heavy = TwoLinkArm {
        m2: nominal.m2 * 1.5,
        ..nominal
    };
    let lambda = &s.controllers[0].gains.lambda;
    let f_star = |body: TwoLinkArm, k: usize| {
        let p = Plant {
            body,
            friction: s.plant.friction.clone(),
            disturbance: NoDisturbance,
        };
        let mut ws = p.workspace();
        let (q, qd) = (&tr.q[2 * k..2 * k + 2], &tr.dq[2 * k..2 * k + 2]);
        let mut qd_r = [0.0; 2];
        let mut qdd_r = [0.0; 2];
        let reference = match &s.reference {
            sim::spec::ReferenceSpec::Sine(r) => r,
            other => panic!("{other:?}"),
        };
        let (mut qd_des, mut qdd_des, mut q_des) = ([0.0; 2], [0.0; 2], [0.0; 2]);
        adaptive_control::ReferenceTrajectory::sample_into(
            reference,
            tr.t[k],
            &mut q_des,
            &mut qd_des,
            &mut qdd_des,
        );
        for j in 0..2 {
            let e = q_des[j] - q[j];
            let ed = qd_des[j] - qd[j];
            qd_r[j] = qd_des[j] + lambda[j] * e;
            qdd_r[j] = qdd_des[j] + lambda[j] * ed;
        }
        let mut out = [0.0; 2];
        p.f_star_into(&mut ws, q, qd, &qd_r, &qdd_r, &mut out)
            .unwrap();
        out
    };
    let k_change = 250; // t_k = k · 1 ms ≥ 0.25 s
    for k in [0, 100, k_change - 1, k_change, 400, 500] {
        let want = if k >= k_change { heavy } else { nominal };
        let other = if k >= k_change { nominal } else { heavy };
        let rec = [tr.f_star[2 * k], tr.f_star[2 * k + 1]];
        let w = f_star(want, k);
        let o = f_star(other, k);
        for j in 0..2 {
            approx::assert_relative_eq!(rec[j], w[j], max_relative = 1e-12, epsilon = 1e-12);
        }
        // The check can fail: the other mass gives a different f*.
        assert!((rec[0] - o[0]).abs() > 1e-3, "k = {k}");
    }
}

#[test]
fn a_delay_of_d_samples_shifts_the_measurement_by_d_samples() {
    for d in [1usize, 3] {
        let s = with_faults(
            short(0.2, &["pd"]),
            FaultSpec {
                delay_samples: d,
                ..FaultSpec::default()
            },
        );
        let r = run_robust(&s, "pd").unwrap();
        let tr = &r.trace;
        let g = &s.controllers[0].gains;
        // PD: τ_k = K_v (q̇_d(t_k) − q̇_m + Λ (q_d(t_k) − q_m)), q_m = state at k − d.
        let tau_from = |k: usize, src: usize, j: usize| {
            g.kv[j]
                * ((tr.dq_des[2 * k + j] - tr.dq[2 * src + j])
                    + g.lambda[j] * (tr.q_des[2 * k + j] - tr.q[2 * src + j]))
        };
        for k in 0..tr.len() {
            for j in 0..2 {
                let want = tau_from(k, k.saturating_sub(d), j);
                approx::assert_relative_eq!(
                    tr.tau[2 * k + j],
                    want,
                    max_relative = 1e-12,
                    epsilon = 1e-12
                );
            }
        }
        // The reconstruction can fail: with a wrong shift it does not hold.
        let k = 100;
        assert!((tr.tau[2 * k] - tau_from(k, k - d + 1, 0)).abs() > 1e-9);
    }
}

#[test]
fn measurement_noise_has_the_stated_statistics_and_is_seeded() {
    let sigma = 1e-3;
    let mk = |seed| {
        with_faults(
            short(5.0, &["pd"]),
            FaultSpec {
                noise: Some(NoiseSpec {
                    q_std: vec![sigma, 0.0],
                    qd_std: Vec::new(),
                    seed,
                }),
                ..FaultSpec::default()
            },
        )
    };
    let s = mk(11);
    let r = run_robust(&s, "pd").unwrap();
    let tr = &r.trace;
    let g = &s.controllers[0].gains;
    // α_meas = α_true − Λ n, τ = K_v α_meas  ⇒  n = (α_true − τ / K_v) / Λ.
    let noise: Vec<[f64; 2]> = (0..tr.len())
        .map(|k| [0, 1].map(|j| (tr.alpha[2 * k + j] - tr.tau[2 * k + j] / g.kv[j]) / g.lambda[j]))
        .collect();
    let m = noise.len() as f64;
    let mean = noise.iter().map(|n| n[0]).sum::<f64>() / m;
    let var = noise.iter().map(|n| (n[0] - mean).powi(2)).sum::<f64>() / (m - 1.0);
    assert!(mean.abs() < 4.0 * sigma / m.sqrt(), "mean {mean}");
    assert!(
        (var.sqrt() / sigma - 1.0).abs() < 0.05,
        "std {}",
        var.sqrt()
    );
    assert!(
        noise.iter().all(|n| n[1].abs() < 1e-12),
        "joint 2 has no noise"
    );
    // Seeded: the same seed reproduces the run bit for bit, another does not.
    assert_eq!(run_robust(&s, "pd").unwrap().trace, r.trace);
    assert_ne!(run_robust(&mk(12), "pd").unwrap().trace.tau, r.trace.tau);
}

#[test]
fn torque_limits_are_respected_and_counted() {
    let lim = [5.0, 2.0];
    let s = with_faults(
        short(1.0, &["pd", "tfcmac"]),
        FaultSpec {
            torque_limit: Some(lim.to_vec()),
            ..FaultSpec::default()
        },
    );
    for name in ["pd", "tfcmac"] {
        let r = run_robust(&s, name).unwrap();
        assert!(r.failure.is_none());
        let tr = &r.trace;
        for j in 0..2 {
            let at_limit = (0..tr.len())
                .filter(|k| tr.tau[2 * k + j].abs() == lim[j])
                .count();
            assert!(
                (0..tr.len()).all(|k| tr.tau[2 * k + j].abs() <= lim[j]),
                "{name} joint {j}"
            );
            assert!(r.saturated_samples[j] > 0, "{name} joint {j}");
            assert_eq!(r.saturated_samples[j], at_limit, "{name} joint {j}");
        }
    }
    // Reported beside the trace (as `sim run` does).
    let dir = Scratch::new("saturation");
    run_robust(&s, "pd")
        .unwrap()
        .write_saturation(&dir, &lim)
        .unwrap();
    let rep: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("pd.saturation.json")).unwrap())
            .unwrap();
    let want = run_robust(&s, "pd").unwrap().saturated_samples;
    assert_eq!(rep["saturated_samples"], serde_json::json!(want));
    // Without the limit the same controller exceeds it (so the check can fail).
    let free = run_robust(&short(1.0, &["pd"]), "pd").unwrap();
    assert!(free.trace.tau.iter().step_by(2).any(|t| t.abs() > lim[0]));
}

#[test]
fn model_mismatch_reaches_the_computed_torque_controller_only() {
    let scale = sim::spec::ModelScale {
        l1: 1.0,
        l2: 1.1,
        m1: 0.8,
        m2: 1.3,
    };
    let base = short(0.1, &["pd", "computed-torque"]);
    let s = with_faults(
        base.clone(),
        FaultSpec {
            controller_model: Some(scale),
            ..FaultSpec::default()
        },
    );
    let nominal = arm(&s);
    let wrong = TwoLinkArm {
        l2: nominal.l2 * 1.1,
        m1: nominal.m1 * 0.8,
        m2: nominal.m2 * 1.3,
        ..nominal
    };
    let spec = s.controller("computed-torque").unwrap();
    let mut ct = ComputedTorque::new(wrong, s.plant.friction.clone(), spec.gains.clone())
        .unwrap()
        .with_robust(spec.options.robust)
        .unwrap();
    let r = run_robust(&s, "computed-torque").unwrap();
    let tr = &r.trace;
    let mut tau = [0.0; 2];
    ct.update(
        0.0,
        s.sample_time,
        Measurement {
            q: &tr.q[..2],
            dq: &tr.dq[..2],
        },
        ReferenceSample {
            q: &tr.q_des[..2],
            dq: &tr.dq_des[..2],
            ddq: &[0.0, 0.0], // q̈_d(0) = −0.1 sin 0 = 0
        },
        &mut tau,
    )
    .unwrap();
    assert_eq!(&tr.tau[..2], &tau);
    let exact = run(&base, "computed-torque").unwrap();
    assert!((exact.trace.tau[0] - tau[0]).abs() > 1e-3);
    // PD uses no model: unchanged.
    assert_eq!(
        run_robust(&s, "pd").unwrap().trace,
        run(&base, "pd").unwrap().trace
    );
}

#[test]
fn disturbance_steps_and_bursts_match_their_closed_form() {
    let d = FaultedDisturbance {
        base: DisturbanceModel::Sine(sim::engine::SineDisturbance::paper()),
        events: vec![
            DisturbanceEvent {
                start: 1.0,
                duration: None,
                torque: vec![2.0, 0.0],
                frequency: 0.0,
            },
            DisturbanceEvent {
                start: 2.0,
                duration: Some(0.5),
                torque: vec![5.0, 5.0],
                frequency: 20.0,
            },
        ],
    };
    let want = |t: f64| -> [f64; 2] {
        let step = if t >= 1.0 { 2.0 } else { 0.0 };
        let burst = if (2.0..2.5).contains(&t) {
            5.0 * (20.0 * (t - 2.0)).cos()
        } else {
            0.0
        };
        [0.2 * t.sin() + step + burst, 0.2 * t.sin() + burst]
    };
    for t in [0.0, 0.999, 1.0, 1.7, 2.0, 2.2, 2.4999, 2.5, 9.0] {
        let mut tau = [0.0; 2];
        d.torque_into(t, &mut tau);
        let w = want(t);
        for j in 0..2 {
            approx::assert_abs_diff_eq!(tau[j], w[j], epsilon = 1e-14);
        }
    }
}

#[test]
fn error_bound_stops_the_run_with_a_diagnosis_and_keeps_the_trace() {
    let bound = 0.5;
    let s = with_faults(
        short(2.0, &["pd"]),
        FaultSpec {
            error_bound: Some(bound),
            disturbances: vec![DisturbanceEvent {
                start: 0.5,
                duration: None,
                torque: vec![300.0, 0.0],
                frequency: 0.0,
            }],
            ..FaultSpec::default()
        },
    );
    let r = run_robust(&s, "pd").unwrap();
    let f = r.failure.expect("must stop");
    assert_eq!(f.kind, FailureKind::ErrorBound { bound });
    assert_eq!(f.signal, "e");
    let tr = &r.trace;
    let last = tr.len() - 1;
    assert_eq!(f.samples_kept, tr.len());
    assert_eq!(f.t, tr.t[last]);
    assert!(f.t > 0.5 && f.t < 2.0, "{}", f.t);
    assert_eq!(f.value, tr.e[2 * last + f.index]);
    assert!(f.value.abs() > bound);
    assert!(tr.e[..2 * last].iter().all(|e| e.abs() <= bound));
    assert!(r.metrics.is_some());
    let msg = f.to_string();
    assert!(
        msg.contains("exceeds error_bound") && msg.contains("t = "),
        "{msg}"
    );
    // The same run without the bound goes on to the end.
    let free = s
        .edit(|f| f.faults.as_mut().unwrap().error_bound = None)
        .unwrap();
    assert!(run_robust(&free, "pd").unwrap().failure.is_none());
}

/// The tfcmac with an absurd learning rate (the same case as the sim CLI
/// test): it blows up within the run.
fn diverging() -> Scenario {
    let mut s = short_spec(10.0, &["tfcmac"]);
    let c = &mut s.controllers[0];
    c.rates.as_mut().unwrap().consequents = 1e12;
    c.options.width_floor = None;
    Scenario::new(s).unwrap()
}

#[test]
fn a_non_finite_run_stops_with_time_signal_and_last_finite_values() {
    let s = diverging();
    let r = run_robust(&s, "tfcmac").unwrap();
    let f = r.failure.expect("diverges");
    let tr = &r.trace;
    assert!(!tr.t.is_empty());
    assert_eq!(f.samples_kept, tr.len());
    // Everything kept is finite.
    for v in [&tr.q, &tr.dq, &tr.tau, &tr.e, &tr.f_star] {
        assert!(v.iter().all(|x| x.is_finite()));
    }
    let last = tr.len() - 1;
    match f.kind {
        FailureKind::NonFinite => {
            assert!(!f.value.is_finite(), "{f}");
            let src = match f.signal.as_str() {
                "q" => &tr.q,
                "dq" => &tr.dq,
                "tau" => &tr.tau,
                other => panic!("signal {other}"),
            };
            assert_eq!(f.last_finite, src[2 * last..2 * last + 2]);
            assert!(f.t >= tr.t[last] && f.t <= tr.t[last] + s.sample_time + 1e-12);
        }
        FailureKind::RunError { .. } => assert!(f.t >= tr.t[last]),
        FailureKind::ErrorBound { .. } => panic!("no bound configured"),
    }
    // As `sim run` keeps it: a partial trace file, and a failed run (exit 3).
    let dir = Scratch::new("non-finite");
    let again = run_robust(&s, "tfcmac").unwrap();
    let path = again.write_partial(&dir).unwrap().expect("a partial trace");
    assert_eq!(path, dir.join("tfcmac.partial.csv"));
    let err = again.completed().unwrap_err();
    assert_eq!(err.kind(), sim::ErrorKind::RunFailed);
    assert!(err.to_string().contains("run stopped at t = "), "{err}");
    let back = sim::Trace::read_csv(&dir.join("tfcmac.partial.csv")).unwrap();
    assert_eq!(back, r.trace);
    // A complete run leaves no partial trace.
    let ok = run_robust(&short(0.1, &["pd"]), "pd").unwrap();
    assert_eq!(ok.write_partial(&dir).unwrap(), None);
}

// ------------------------------------------------------------ sweeps

fn sweep_spec() -> ScenarioSpec {
    let mut s = short_spec(0.2, &["pd", "computed-torque", "rbf"]);
    s.faults = Some(FaultSpec {
        error_bound: Some(1.0),
        noise: Some(NoiseSpec {
            q_std: vec![1e-4, 1e-4],
            qd_std: Vec::new(),
            seed: 0,
        }),
        ..FaultSpec::default()
    });
    s.sweep = Some(SweepSpec {
        controllers: Vec::new(),
        params: vec![
            SweepParam::new("plant.model.two_link.m2", Distribution::Uniform([1.8, 2.8])),
            SweepParam::new("initial_state.q[0]", Distribution::Normal([0.09, 0.02])),
            SweepParam::new(
                "plant.disturbance.sine.amplitude[1]",
                Distribution::Uniform([0.0, 0.6]),
            ),
        ],
    });
    s
}

fn sweep_scenario() -> Scenario {
    Scenario::new(sweep_spec()).unwrap()
}

fn run_on(threads: usize, s: &Scenario, opts: &SweepOptions) -> Vec<Record> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| sim::sweep(s, opts, &|| {}).unwrap())
}

/// Records compared bit for bit (NaN included).
fn bits(r: &[Record]) -> Vec<String> {
    r.iter().map(|r| format!("{r:?}")).collect()
}

#[test]
fn sweep_results_do_not_depend_on_the_thread_count() {
    let s = sweep_scenario();
    let opts = SweepOptions {
        samples: 8,
        seed: 42,
        shard: Shard::ALL,
    };
    let one = run_on(1, &s, &opts);
    let two = run_on(2, &s, &opts);
    let three = run_on(3, &s, &opts);
    assert_eq!(one.len(), 8 * 3);
    assert_eq!(bits(&one), bits(&two));
    assert_eq!(bits(&one), bits(&three));
    // Samples really differ from one another, and from another seed.
    assert_ne!(one[0].values, one[3].values);
    let other = run_on(
        2,
        &s,
        &SweepOptions {
            seed: 43,
            ..opts.clone()
        },
    );
    assert_ne!(bits(&one), bits(&other));
    // A drawn value lands in the scenario: sample 0's m2 is the one drawn.
    let (drawn, values) =
        sim::spec::sweep::draw_sample(&s, s.sweep.as_ref().unwrap(), 42, 0).unwrap();
    assert_eq!(arm(&drawn).m2, values[0]);
    assert_eq!(drawn.initial_state.q[0], values[1]);
    assert!((1.8..2.8).contains(&values[0]));
}

#[test]
fn shards_merge_into_the_unsharded_summary() {
    let mut s = sweep_spec();
    // Tight enough that some runs are stopped: failures must merge too.
    s.faults.as_mut().unwrap().error_bound = Some(0.095);
    let s = Scenario::new(s).unwrap();
    let dir = Scratch::new("shards");
    let all = SweepOptions {
        samples: 7,
        seed: 5,
        shard: Shard::ALL,
    };
    let (whole, whole_csv) = sweep_to_dir(&s, &all, &dir.join("all"));
    let mut files = Vec::new();
    for i in 0..3 {
        let o = SweepOptions {
            shard: Shard { index: i, count: 3 },
            ..all.clone()
        };
        let (_, f) = sweep_to_dir(&s, &o, &dir.join("shards"));
        files.push(f);
    }
    let paths: Vec<&Path> = files.iter().map(PathBuf::as_path).collect();
    let merged = sim::io::merge(&paths).unwrap();
    let whole_text = std::fs::read_to_string(&whole_csv).unwrap();
    let shard_rows: Vec<String> = files
        .iter()
        .flat_map(|f| {
            std::fs::read_to_string(f)
                .unwrap()
                .lines()
                .skip(2)
                .map(str::to_owned)
                .collect::<Vec<_>>()
        })
        .collect();
    assert_eq!(whole_text.lines().skip(2).collect::<Vec<_>>(), shard_rows);
    assert!(whole.failure_count > 0 && whole.failure_count < 21);
    assert_eq!(merged, whole);
    assert_eq!(sim::io::merge(&[whole_csv.as_path()]).unwrap(), whole);
    // The JSON file is the summary (compared as text: serde_json's float
    // parser is not exactly round-trip, its writer is).
    assert_eq!(
        std::fs::read_to_string(dir.join("all/summary.json")).unwrap(),
        serde_json::to_string_pretty(&whole).unwrap() + "\n"
    );
    // Missing or duplicated shards are refused.
    assert!(sim::io::merge(&paths[..2]).is_err());
    assert!(sim::io::merge(&[paths[0], paths[0], paths[1], paths[2]]).is_err());
}

#[test]
fn a_distribution_that_can_draw_an_invalid_value_is_refused_when_loaded() {
    // m1 ~ N(0.8, 1) can draw a non-physical m1 ≤ 0: the scenario is refused
    // at the distribution, naming the value and the inner error, so no
    // sample can count a bad input as a controller failure.
    let mut s = sweep_spec();
    s.sweep.as_mut().unwrap().params[0] =
        SweepParam::new("plant.model.two_link.m1", Distribution::Normal([0.8, 1.0]));
    let err = Scenario::new(s.clone()).unwrap_err().to_string();
    assert!(err.contains("sweep.params[0].dist"), "{err}");
    assert!(
        err.contains("plant.model.two_link.m1") && err.contains("truncate"),
        "{err}"
    );
    // So is a uniform whose range reaches an invalid value.
    s.sweep.as_mut().unwrap().params[0] = SweepParam::new(
        "plant.model.two_link.m1",
        Distribution::Uniform([-0.1, 0.9]),
    );
    let err = Scenario::new(s.clone()).unwrap_err().to_string();
    assert!(
        err.contains("sweep.params[0].dist") && err.contains("-0.1"),
        "{err}"
    );
    // A normal on an unbounded quantity is accepted as it is.
    s.sweep.as_mut().unwrap().params[0] =
        SweepParam::new("initial_state.q[1]", Distribution::Normal([0.0, 5.0]));
    Scenario::new(s.clone()).unwrap();
    // A truncation that keeps almost nothing is refused.
    let mut p = SweepParam::new("plant.model.two_link.m1", Distribution::Normal([0.8, 0.1]));
    p.truncate = Some([2.0, 3.0]);
    s.sweep.as_mut().unwrap().params[0] = p;
    let err = Scenario::new(s).unwrap_err().to_string();
    assert!(
        err.contains("sweep.params[0].truncate") && err.contains("1 %"),
        "{err}"
    );
}

#[test]
fn failing_samples_are_counted_and_do_not_abort_the_sweep() {
    let mut s = sweep_spec();
    // m1 ~ N(0.8, 1) truncated to [0.1, 3]: the draws stay physical, and the
    // error bound is tight enough to stop some of the runs.
    let mut p = SweepParam::new("plant.model.two_link.m1", Distribution::Normal([0.8, 1.0]));
    p.truncate = Some([0.1, 3.0]);
    s.sweep.as_mut().unwrap().params[0] = p;
    s.faults.as_mut().unwrap().error_bound = Some(0.095);
    let s = Scenario::new(s).unwrap();
    let opts = SweepOptions {
        samples: 12,
        seed: 1,
        shard: Shard::ALL,
    };
    let recs = run_on(2, &s, &opts);
    assert_eq!(recs.len(), 36);
    let params: Vec<String> = s
        .sweep
        .as_ref()
        .unwrap()
        .params
        .iter()
        .map(|p| p.key.clone())
        .collect();
    let sum = sim::build::summarize(1, &params, &recs);
    let failed = recs.iter().filter(|r| r.failure.is_some()).count();
    assert!(failed > 0 && failed < 36, "{failed}");
    assert_eq!(sum.failure_count, failed);
    assert_eq!(sum.failed.len(), failed);
    for c in &sum.controllers {
        assert_eq!(c.ok + c.failures, 12);
    }
    // Every draw is inside the truncation, and the redraws kept the draws
    // spread over it (an untruncated N(0.8, 1) falls outside in ~27 % of
    // the draws).
    assert!(recs.iter().all(|r| (0.1..=3.0).contains(&r.values[0])));
    for r in recs.iter().filter(|r| r.failure.is_some()) {
        let why = r.failure.as_deref().unwrap();
        assert!(why.contains("error_bound"), "{why}");
    }
}

#[test]
fn summary_statistics_match_their_definitions() {
    let rec = |sample: usize, rmse: f64, failed: bool| Record {
        sample,
        controller: "c".into(),
        values: vec![],
        rmse,
        rmse_q: vec![],
        rms_tau: vec![],
        failure: failed.then(|| "x".to_owned()),
    };
    // RMSE = 20, 19, …, 1 on samples 0 … 19 (reverse order), plus one failure.
    let mut recs: Vec<Record> = (0..20).map(|i| rec(i, (20 - i) as f64, false)).collect();
    recs.push(rec(20, f64::NAN, true));
    let s = sim::build::summarize(0, &[], &recs);
    let c = &s.controllers[0];
    assert_eq!((c.ok, c.failures, s.samples), (20, 1, 21));
    assert_eq!(c.mean_rmse, Some(10.5));
    assert_eq!(c.median_rmse, Some(10.5));
    assert_eq!(c.p95_rmse, Some(19.0)); // ⌈0.95·20⌉ = 19th smallest
    assert_eq!(c.worst_rmse, Some(20.0));
    assert_eq!(c.worst_sample, Some(0));
    let odd = sim::build::summarize(0, &[], &recs[..5]);
    assert_eq!(odd.controllers[0].median_rmse, Some(18.0));
    assert_eq!(odd.controllers[0].p95_rmse, Some(20.0)); // ⌈4.75⌉ = 5th
}

/// A sweep (or shard) of `s` with its files written into `dir`, as `sim
/// sweep` does.
fn sweep_to_dir(
    s: &Scenario,
    opts: &SweepOptions,
    dir: &Path,
) -> (sim::build::SweepSummary, PathBuf) {
    let records = sim::sweep(s, opts, &|| {}).unwrap();
    sim::io::write_sweep_files(s, opts, &records, dir).unwrap()
}
