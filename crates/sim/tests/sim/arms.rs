//! The arm scenarios (`scenarios/ur5.toml`, `scenarios/panda.toml`): URDF
//! plants, the minimum-jerk reference inside the URDF limits, the settings
//! derived by the rules their comments state, every controller running, and
//! the typed errors of a bad `plant.model.urdf`.

#![allow(
    clippy::float_cmp,
    reason = "the scenario files state exact values (Λ = 40, μ = 0.3, the waypoints)"
)]

use std::path::{Path, PathBuf};

use robot_dynamics::{FrictionModel, Inertia, UrdfOptions};
use sim::spec::{ControllerKind, ModelSpec, ReferenceSpec, UrdfModel};
use sim::{Scenario, SimError};

use crate::run;

const ARMS: [&str; 2] = ["ur5", "panda"];

fn scenario_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(format!("{name}.toml"))
}

fn load(name: &str) -> Scenario {
    Scenario::load(&scenario_path(name)).unwrap()
}

/// `q_d`, `q̇_d`, `q̈_d` of the scenario's reference every millisecond of the
/// run, joint-major: `[signal][joint][sample]`.
fn sampled_reference(s: &Scenario) -> [Vec<Vec<f64>>; 3] {
    let n = s.dof();
    let r = s.reference.trajectory();
    let (mut q, mut dq, mut ddq) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut out: [Vec<Vec<f64>>; 3] = std::array::from_fn(|_| vec![Vec::new(); n]);
    for k in 0..=s.intervals() {
        r.sample_into(k as f64 * s.sample_time, &mut q, &mut dq, &mut ddq);
        for (signal, v) in [&q, &dq, &ddq].into_iter().enumerate() {
            for j in 0..n {
                out[signal][j].push(v[j]);
            }
        }
    }
    out
}

fn min_max(v: &[f64]) -> (f64, f64) {
    v.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
            (lo.min(x), hi.max(x))
        })
}

fn urdf(s: &Scenario) -> &UrdfModel {
    s.plant.model.urdf().expect("a URDF plant")
}

/// A scratch directory removed when dropped.
struct Scratch(PathBuf);

impl Scratch {
    fn new(name: &str) -> Self {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos());
        let dir =
            std::env::temp_dir().join(format!("sim-arms-{name}-{}-{nanos}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        Self(dir)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

#[test]
fn both_arms_load_from_their_urdf_files() {
    for (name, dof, robots_file, tip) in [
        ("ur5", 6, "ur5.urdf", "wrist_3_link"),
        ("panda", 7, "panda.urdf", "panda_link7"),
    ] {
        let s = load(name);
        assert_eq!(s.dof(), dof, "{name}");
        assert_eq!(s.plant.model.key(), "plant.model.urdf");
        let u = urdf(&s);
        assert!(u.file().ends_with(Path::new("robots").join(robots_file)));
        assert_eq!(u.chain().tip, tip);
        assert_eq!(u.chain().joint_names.len(), dof);
        assert_eq!(s.plant.model.joint_limits().map(<[_]>::len), Some(dof));
        // The loaded chain is the one robot-dynamics loads from the file.
        let direct = robot_dynamics::SerialChain::from_urdf_file(u.file(), u.options()).unwrap();
        assert_eq!(u.chain(), &direct);
        assert_eq!(
            s.controller_names(),
            ["pd", "computed-torque", "rbf", "cmac", "rcmac", "tfcmac"]
        );
        assert!(s.faults.as_ref().and_then(|f| f.error_bound).is_some());
    }
}

/// What is wrong with the reference of an arm scenario: it must stay inside
/// the URDF's position limits with a 0.1 rad margin and below 80 % of the
/// velocity limits, move every joint over at least 20 % of its range (of
/// one turn, for joints that may turn further), and start where the plant
/// does, at rest.
fn reference_problems(s: &Scenario) -> Vec<String> {
    let mut out = Vec::new();
    let limits = s.plant.model.joint_limits().unwrap();
    let [q, dq, _] = sampled_reference(s);
    for (j, l) in limits.iter().enumerate() {
        let (lower, upper) = (l.lower.unwrap(), l.upper.unwrap());
        let (lo, hi) = min_max(&q[j]);
        if lo < lower + 0.1 || hi > upper - 0.1 {
            out.push(format!(
                "joint {j}: q_d in [{lo}, {hi}], limits [{lower}, {upper}]"
            ));
        }
        let range = (upper - lower).min(std::f64::consts::TAU);
        if hi - lo < 0.2 * range {
            out.push(format!("joint {j}: moves {} of {range}", hi - lo));
        }
        let (vlo, vhi) = min_max(&dq[j]);
        let (v, vmax) = (vlo.abs().max(vhi.abs()), l.velocity.unwrap());
        if v > 0.8 * vmax {
            out.push(format!("joint {j}: |q̇_d| up to {v}, limit {vmax}"));
        }
    }
    let n = s.dof();
    let (mut q0, mut dq0, mut ddq0) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    s.reference
        .trajectory()
        .sample_into(0.0, &mut q0, &mut dq0, &mut ddq0);
    if s.initial_state.q != q0 || s.initial_state.dq != dq0 {
        out.push("the plant does not start on the reference".to_owned());
    }
    if dq0.iter().chain(&ddq0).any(|&x| x != 0.0) {
        out.push("the reference does not start at rest".to_owned());
    }
    out
}

#[test]
fn the_reference_moves_every_joint_inside_the_urdf_limits() {
    for name in ARMS {
        let s = load(name);
        assert!(matches!(s.reference, ReferenceSpec::MinJerk(_)));
        assert_eq!(reference_problems(&s), Vec::<String>::new(), "{name}");
    }
    // The check on a wrong reference: the first move of the UR5's pan
    // joint to 6.2 rad leaves the margin and the velocity limit (the moves
    // to and from it are too fast for 2.5 s),
    // and the plant no longer starts on the reference.
    let wrong = load("ur5")
        .edit(|s| {
            let ReferenceSpec::MinJerk(r) = &mut s.reference else {
                unreachable!()
            };
            r.waypoints[1][0] = 6.2;
            r.waypoints[0][1] = -1.5;
        })
        .unwrap();
    let problems = reference_problems(&wrong);
    assert_eq!(problems.len(), 3, "{problems:?}");
    assert!(
        problems[0].starts_with("joint 0: q_d in [-1.2, 6.2]"),
        "{problems:?}"
    );
    assert!(
        problems[1].starts_with("joint 0: |q̇_d| up to 5.5"),
        "{problems:?}"
    );
    assert_eq!(problems[2], "the plant does not start on the reference");
}

/// Torque limits are the URDF's efforts; friction is the URDF's damping as
/// viscous friction (the Panda), none where the URDF gives zeros (the UR5).
#[test]
fn actuators_and_friction_come_from_the_urdf() {
    for name in ARMS {
        let s = load(name);
        let limits = s.plant.model.joint_limits().unwrap();
        let effort: Vec<f64> = limits.iter().map(|l| l.effort.unwrap()).collect();
        let faults = s.faults.as_ref().unwrap();
        assert_eq!(faults.torque_limit.as_deref(), Some(effort.as_slice()));
        let damping: Vec<f64> = limits.iter().map(|l| l.damping.unwrap_or(0.0)).collect();
        assert!(limits.iter().all(|l| l.friction.unwrap_or(0.0) == 0.0));
        if damping.iter().all(|&d| d == 0.0) {
            assert_eq!(s.plant.friction, FrictionModel::None, "{name}");
        } else {
            let FrictionModel::Viscous(v) = &s.plant.friction else {
                panic!(
                    "{name}: viscous friction expected, got {:?}",
                    s.plant.friction
                )
            };
            assert_eq!(v.coefficients(), damping.as_slice(), "{name}");
        }
    }
}

/// The settings the scenario comments derive: `K_v,j = 20 s⁻¹ · M_jj(q(0))`
/// (three significant digits), `Λ = 40`, `μ = 0.3` on every controller; the
/// rates of `paper.toml` times `min_j M_jj(q(0)) / 2.3`; the input ranges by
/// the paper arm's rule from the reference's own extremes.
fn rule_problems(s: &Scenario) -> Vec<String> {
    let mut out = Vec::new();
    let paper = Scenario::paper();
    {
        let n = s.dof();
        let body = &urdf(s).chain().chain;
        let m = body.inertia(&s.initial_state.q).unwrap();
        let mjj: Vec<f64> = (0..n).map(|j| m[(j, j)]).collect();
        let m_min = mjj.iter().copied().fold(f64::INFINITY, f64::min);
        let [q, dq, ddq] = sampled_reference(s);
        let half = |v: &[f64]| {
            let (lo, hi) = min_max(v);
            lo.abs().max(hi.abs())
        };
        let widened = |v: &[f64], extra: f64| {
            let (lo, hi) = min_max(v);
            let (c, h) = (0.5 * (lo + hi), 0.6 * (hi - lo));
            [c - h - extra, c + h + extra]
        };
        let lewis: Vec<[f64; 2]> = (0..n)
            .map(|_| [-0.1, 0.1])
            .chain((0..n).map(|_| [-0.5, 0.5]))
            .chain(q.iter().map(|v| widened(v, 0.0)))
            .chain(dq.iter().map(|v| [-1.2 * half(v), 1.2 * half(v)]))
            .chain(ddq.iter().map(|v| [-1.2 * half(v), 1.2 * half(v)]))
            .collect();
        let state: Vec<[f64; 2]> = q
            .iter()
            .map(|v| widened(v, 0.1))
            .chain(
                dq.iter()
                    .map(|v| [-(1.2 * half(v) + 0.5), 1.2 * half(v) + 0.5]),
            )
            .collect();
        // m_j = 1 / (M⁻¹)_jj, the inertia joint j moves with the others
        // free, at its smallest along the reference (every sample).
        let mut m_free = vec![f64::INFINITY; n];
        for k in 0..q[0].len() {
            let qk: Vec<f64> = (0..n).map(|j| q[j][k]).collect();
            let inv = body.inertia(&qk).unwrap().try_inverse().unwrap();
            for (j, m) in m_free.iter_mut().enumerate() {
                *m = m.min(1.0 / inv[(j, j)]);
            }
        }
        for c in &s.controllers {
            for (j, (&kv, &mj)) in c.gains.kv.iter().zip(&mjj).enumerate() {
                let want = (20.0 * mj).min(100.0 * m_free[j]);
                if (kv - want).abs() > 5e-3 * want {
                    out.push(format!(
                        "{} kv[{j}] = {kv}, min(20 M_jj, 100 m_j) = {want}",
                        c.name
                    ));
                }
            }
            if c.gains.lambda.iter().any(|&l| l != 40.0) || c.gains.mu != 0.3 {
                out.push(format!("{}: lambda or mu", c.name));
            }
            let Some(a) = &c.approximator else { continue };
            let p = paper.controller(&c.name).unwrap();
            if c.input != p.input {
                out.push(format!("{}: input {:?}", c.name, c.input));
            }
            let (r, pr) = (c.rates.as_ref().unwrap(), p.rates.as_ref().unwrap());
            for (what, got, base) in [
                ("consequents", r.consequents, pr.consequents),
                ("means", r.means, pr.means),
                ("widths", r.widths, pr.widths),
                ("recurrent", r.recurrent, pr.recurrent),
            ] {
                let want = base * m_min / 2.3;
                if (got - want).abs() > 5e-3 * want.abs() {
                    out.push(format!("{} rates.{what} = {got}, want {want}", c.name));
                }
            }
            let want = match c.input {
                Some(adaptive_control::InputVector::State) => &state,
                _ => &lewis,
            };
            if a.ranges().len() != want.len() {
                out.push(format!("{}: {} ranges", c.name, a.ranges().len()));
            }
            for (i, (got, w)) in a.ranges().iter().zip(want).enumerate() {
                if (0..2).any(|k| (got[k] - w[k]).abs() > 1e-3) {
                    out.push(format!(
                        "{} ranges[{i}] = {got:?}, the rule gives {w:?}",
                        c.name
                    ));
                }
            }
        }
    }
    out
}

#[test]
fn gains_rates_and_input_ranges_follow_the_stated_rules() {
    for name in ARMS {
        assert_eq!(rule_problems(&load(name)), Vec::<String>::new(), "{name}");
    }
    // The check on wrong settings: a doubled K_v and a stale range.
    let wrong = load("panda")
        .edit(|s| {
            s.controllers[0].gains.kv[1] *= 2.0;
            let tfcmac = s.controllers.last_mut().unwrap();
            tfcmac.approximator.as_mut().unwrap().ranges_mut()[14] = [-0.12, 0.12];
        })
        .unwrap();
    let problems = rule_problems(&wrong);
    assert_eq!(problems.len(), 2, "{problems:?}");
    assert!(problems[0].starts_with("pd kv[1] = 62"), "{problems:?}");
    assert!(
        problems[1].starts_with("tfcmac ranges[14] = [-0.12, 0.12]"),
        "{problems:?}"
    );
}

/// Every controller runs the first second of each arm to the end; the
/// computed-torque controller (exact model) keeps every joint within
/// 3e-4 rad of the reference (PD: about 2.5e-2 rad on the UR5, 6e-2 rad on
/// the Panda).
#[test]
fn every_controller_runs_one_second_and_computed_torque_tracks() {
    for name in ARMS {
        let s = load(name).edit(|s| s.duration = 1.0).unwrap();
        for c in &s.controllers {
            let out = run(&s, &c.name).unwrap_or_else(|e| panic!("{name} {}: {e}", c.name));
            assert_eq!(out.trace.len(), 1001);
            assert!(out.metrics.rmse_q.iter().all(|x| x.is_finite()));
            if c.kind == ControllerKind::ComputedTorque {
                let worst = out.trace.e.iter().fold(0.0_f64, |m, e| m.max(e.abs()));
                assert!(worst < 3e-4, "{name}: computed torque max |e| = {worst}");
            }
        }
    }
}

/// `faults.payload` on a URDF plant: until `at` the trace's `f*` is that of
/// the URDF chain, from the first sample at or after it that of the chain
/// with the point mass on its last link; each against the other shows the
/// check can fail. The bad keys are named.
#[test]
fn a_payload_joins_the_last_link_at_the_stated_time() {
    let (mass, com) = (2.0, [0.0, 0.0, 0.2]);
    let s = load("panda")
        .edit(|s| {
            s.duration = 0.3;
            let f = s.faults.get_or_insert_with(Default::default);
            f.payload = Some(sim::spec::PayloadChange::point_mass(0.15, mass, com));
        })
        .unwrap();
    let chain = s.plant.model.chain().unwrap().clone();
    let loaded = chain.with_point_mass(6, mass, com).unwrap();
    let out = run(&s, "pd").unwrap();
    let tr = &out.trace;
    let n = 7;
    let lambda = &s.controller("pd").unwrap().gains.lambda;
    let f_star = |body: &robot_dynamics::SerialChain, k: usize| {
        let p = sim::engine::Plant {
            body: body.clone(),
            friction: s.plant.friction.clone(),
            disturbance: sim::engine::NoDisturbance,
        };
        let mut ws = p.workspace();
        let (q, qd) = (&tr.q[n * k..n * (k + 1)], &tr.dq[n * k..n * (k + 1)]);
        let (mut qr, mut dqr, mut ddqr) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        s.reference
            .trajectory()
            .sample_into(tr.t[k], &mut qr, &mut dqr, &mut ddqr);
        let dq_r: Vec<f64> = (0..n)
            .map(|j| dqr[j] + lambda[j] * (qr[j] - q[j]))
            .collect();
        let ddq_r: Vec<f64> = (0..n)
            .map(|j| ddqr[j] + lambda[j] * (dqr[j] - qd[j]))
            .collect();
        let mut f = vec![0.0; n];
        p.f_star_into(&mut ws, q, qd, &dq_r, &ddq_r, &mut f)
            .unwrap();
        f
    };
    let k_change = 150;
    for k in [0, 100, k_change - 1, k_change, 200, 300] {
        let (want, other) = if k >= k_change {
            (&loaded, &chain)
        } else {
            (&chain, &loaded)
        };
        let rec = &tr.f_star[n * k..n * (k + 1)];
        let (w, o) = (f_star(want, k), f_star(other, k));
        for j in 0..n {
            approx::assert_relative_eq!(rec[j], w[j], max_relative = 1e-12, epsilon = 1e-12);
        }
        // 2 kg 0.2 m out on the flange weighs on the shoulder (joint 2).
        assert!(
            (rec[1] - o[1]).abs() > 0.1,
            "k = {k}: {} vs {}",
            rec[1],
            o[1]
        );
    }
    let bad = |p: sim::spec::PayloadChange| {
        let e = s.edit(|s| s.faults.as_mut().unwrap().payload = Some(p));
        match e {
            Err(SimError::InvalidScenario { key, reason, .. }) => (key, reason),
            other => panic!("{p:?}: expected InvalidScenario, got {other:?}"),
        }
    };
    let good = sim::spec::PayloadChange::point_mass(0.1, mass, com);
    let (key, reason) = bad(sim::spec::PayloadChange { m2: 1.5, ..good });
    assert_eq!(key, "faults.payload.m2_factor");
    assert!(reason.contains("two_link"), "{reason}");
    let (key, _) = bad(sim::spec::PayloadChange { mass: -1.0, ..good });
    assert_eq!(key, "faults.payload.mass");
    let (key, _) = bad(sim::spec::PayloadChange {
        com: [0.0, f64::NAN, 0.0],
        ..good
    });
    assert_eq!(key, "faults.payload.com[1]");
}

/// A scenario written back keeps the `urdf` table (not the chain), with the
/// file that was read, and reads back to the same scenario.
#[test]
fn a_written_arm_scenario_keeps_the_urdf_table() {
    let s = load("panda");
    let text = s.to_toml_string().unwrap();
    let table: toml::Table = text.parse().unwrap();
    let urdf = &table["plant"]["model"]["urdf"];
    assert_eq!(
        urdf["path"].as_str().map(PathBuf::from).as_deref(),
        Some(s.plant.model.urdf().unwrap().file())
    );
    assert_eq!(urdf["tip"].as_str(), Some("panda_link7"));
    let model = table["plant"]["model"].as_table().unwrap();
    assert_eq!(model.keys().collect::<Vec<_>>(), ["urdf"]);
    let keys: Vec<&String> = urdf.as_table().unwrap().keys().collect();
    assert_eq!(keys, ["base", "path", "tip"]);
    assert_eq!(Scenario::from_toml_str(&text).unwrap(), s);
}

/// `path` is relative to the file that sets it: inherited from the shipped
/// scenario it is read from the scenarios directory, set in a file of
/// another directory it is read from that one.
#[test]
fn urdf_paths_are_relative_to_the_file_that_sets_them() {
    let dir = Scratch::new("relative");
    let shipped = scenario_path("ur5");
    let child = dir.0.join("child.toml");
    std::fs::write(
        &child,
        format!(
            "extends = {:?}\n[plant.model.urdf]\ntip = \"wrist_2_link\"\n",
            shipped.display().to_string()
        ),
    )
    .unwrap();
    let err = Scenario::load(&child).unwrap_err();
    // Five joints now, the controllers of ur5.toml have six gains: the
    // chain was loaded from the inherited path with the child's tip.
    assert!(err.to_string().contains("needs 5 entries"), "{err}");

    let robots = Path::new(env!("CARGO_MANIFEST_DIR")).join("../robot-dynamics/robots");
    std::fs::copy(robots.join("ur5.urdf"), dir.0.join("my-arm.urdf")).unwrap();
    let own = dir.0.join("own.toml");
    std::fs::write(
        &own,
        format!(
            "extends = {:?}\n[plant.model.urdf]\npath = \"my-arm.urdf\"\n",
            shipped.display().to_string()
        ),
    )
    .unwrap();
    let s = Scenario::load(&own).unwrap();
    assert_eq!(urdf(&s).file(), dir.0.join("my-arm.urdf"));
    assert_eq!(urdf(&s).chain().chain, urdf(&load("ur5")).chain().chain);

    // In code: a model replaced through `Scenario::edit`.
    let edited = load("ur5")
        .edit(|e| {
            e.plant.model = ModelSpec::Urdf(
                UrdfModel::load(robots.join("ur5.urdf"), UrdfOptions::default()).unwrap(),
            );
        })
        .unwrap();
    assert_eq!(edited.dof(), 6);
}

/// The key path and the file of an error, and its message.
fn key_file_message(e: &SimError) -> (String, Option<PathBuf>, String) {
    match e {
        SimError::ScenarioParse {
            key, file, message, ..
        } => (
            key.clone().unwrap_or_default(),
            file.clone(),
            message.clone(),
        ),
        SimError::InvalidScenario { key, file, reason } => {
            (key.clone(), file.clone(), reason.clone())
        }
        other => panic!("unexpected error {other:?}"),
    }
}

/// A missing URDF file, an unknown tip link and a wrong key under `urdf`:
/// typed errors (bad input) naming the scenario file, the key path and,
/// for the URDF's own errors, the URDF file and element.
#[test]
fn bad_urdf_tables_name_the_key_and_the_files() {
    let dir = Scratch::new("bad");
    let shipped = scenario_path("ur5");
    let write = |name: &str, table: &str| {
        let f = dir.0.join(name);
        let text = format!(
            "extends = {:?}\n[plant.model.urdf]\n{table}\n",
            shipped.display().to_string()
        );
        std::fs::write(&f, text).unwrap();
        f
    };

    let missing = write("missing.toml", "path = \"no-such.urdf\"");
    let e = Scenario::load(&missing).unwrap_err();
    assert!(
        matches!(&e, SimError::ScenarioParse { urdf: Some(u), .. }
            if matches!(**u, robot_dynamics::UrdfError::Read { .. })),
        "{e:?}"
    );
    assert_eq!(e.kind(), sim::ErrorKind::BadInput);
    let (key, file, message) = key_file_message(&e);
    assert_eq!(key, "plant.model.urdf.path");
    assert_eq!(file.as_deref(), Some(missing.as_path()));
    // The message, e.g.: "`path`: /tmp/…/no-such.urdf: cannot read the URDF
    // file: No such file or directory (os error 2)".
    let urdf_file = dir.0.join("no-such.urdf").display().to_string();
    assert!(
        message.starts_with(&format!("`path`: {urdf_file}: cannot read the URDF file")),
        "{message}"
    );
    assert!(e.to_string().contains("missing.toml"), "{e}");

    let tip = write("tip.toml", "tip = \"no_such_link\"");
    let e = Scenario::load(&tip).unwrap_err();
    let (key, file, message) = key_file_message(&e);
    assert_eq!(key, "plant.model.urdf.tip");
    assert_eq!(file.as_deref(), Some(tip.as_path()));
    // "`tip`: …/crates/sim/scenarios/../../robot-dynamics/robots/ur5.urdf:
    // unknown link `no_such_link` (named by options.tip)"
    assert!(
        message.contains("robots/ur5.urdf: unknown link `no_such_link` (named by options.tip)"),
        "{message}"
    );
    assert!(
        matches!(e, SimError::ScenarioParse { line: 3, .. }),
        "{e:?}"
    );
    // The loader's own typed error rides along as the source.
    match &e {
        SimError::ScenarioParse { urdf: Some(u), .. } => assert!(
            matches!(&**u, robot_dynamics::UrdfError::UnknownLink { link, .. } if link == "no_such_link"),
            "{u:?}"
        ),
        other => panic!("no typed URDF error: {other:?}"),
    }
    assert!(std::error::Error::source(&e).is_some());

    let typo = write("typo.toml", "tipp = \"wrist_3_link\"");
    let e = Scenario::load(&typo).unwrap_err();
    // A schema error is not the loader's: no stale URDF error is attached.
    assert!(
        matches!(e, SimError::ScenarioParse { urdf: None, .. }),
        "{e:?}"
    );
    let (key, file, message) = key_file_message(&e);
    assert_eq!(key, "plant.model.urdf.tipp");
    assert_eq!(file.as_deref(), Some(typo.as_path()));
    assert!(message.starts_with("unknown field `tipp`"), "{message}");

    // Without a file: relative to the current directory, and the same keys.
    let text = std::fs::read_to_string(&shipped)
        .unwrap()
        .replace("tip = \"wrist_3_link\"", "tip = \"wrist_9_link\"");
    let e = Scenario::from_toml_str(&text).unwrap_err();
    let (key, file, message) = key_file_message(&e);
    assert_eq!((key.as_str(), file), ("plant.model.urdf.path", None));
    assert!(
        message.contains("../../robot-dynamics/robots/ur5.urdf: cannot read"),
        "{message}"
    );
}

/// The shipped URDF of `name` with the shipped scenario's base and tip.
fn derived(name: &str) -> sim::spec::arm::ArmScenario {
    let shipped = load(name);
    let u = urdf(&shipped);
    sim::spec::arm::ArmScenario::from_urdf_file(u.file(), u.options().clone()).unwrap()
}

/// `sim init`'s derivation (`sim::spec::arm`) on the shipped URDFs obeys
/// the rules the shipped scenarios are checked against (this file's own
/// implementation of them), takes the same actuators and friction, and
/// reads back from the text it writes.
#[test]
fn a_derived_arm_scenario_follows_the_rules_of_the_shipped_ones() {
    for name in ARMS {
        let arm = derived(name);
        let s = arm.scenario();
        assert_eq!(reference_problems(s), Vec::<String>::new(), "{name}");
        assert_eq!(rule_problems(s), Vec::<String>::new(), "{name}");
        let shipped = load(name);
        assert_eq!(s.plant.friction, shipped.plant.friction, "{name}");
        let (f, g) = (s.faults.as_ref().unwrap(), shipped.faults.as_ref().unwrap());
        assert_eq!(f.torque_limit, g.torque_limit, "{name}");
        assert_eq!(f.error_bound, g.error_bound, "{name}");
        assert_eq!(s.controller_names(), shipped.controller_names(), "{name}");
        // The file: its URDF path is relative to the file, and it reads back.
        let dir = Scratch::new(&format!("init-{name}"));
        let file = dir.0.join("scenario").join(format!("{name}.toml"));
        let text = arm.to_toml_file_text(&file).unwrap();
        assert!(text.starts_with("# "), "a header comment first");
        std::fs::create_dir_all(file.parent().unwrap()).unwrap();
        std::fs::write(&file, &text).unwrap();
        let back = Scenario::load(&file).unwrap();
        assert_eq!(back.controllers, s.controllers, "{name}");
        assert_eq!(back.reference, s.reference, "{name}");
        assert_eq!(back.initial_state, s.initial_state, "{name}");
        assert_eq!(urdf(&back).chain(), urdf(s).chain(), "{name}");
    }
}

/// A three-joint arm no scenario ships, with a continuous joint (no
/// position limits), a prismatic joint and a slow joint whose velocity limit
/// sets its amplitude: its derived scenario keeps every joint inside its
/// limits and every controller runs.
#[test]
fn a_three_joint_urdf_gets_a_scenario_that_every_controller_runs() {
    let link = |name: &str, mass: f64, z: f64| {
        format!(
            r#"<link name="{name}"><inertial><origin xyz="0 0 {z}"/><mass value="{mass}"/>
               <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.01"/></inertial></link>"#
        )
    };
    let urdf = format!(
        r#"<robot name="three">
  <link name="base"/>
  {l1}{l2}{l3}
  <joint name="pan" type="continuous"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><limit effort="40" velocity="4.0"/></joint>
  <joint name="lift" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 1 0"/><limit lower="-1.5" upper="1.5" effort="60" velocity="0.3"/>
    <dynamics damping="0.05"/></joint>
  <joint name="slide" type="prismatic"><parent link="l2"/><child link="l3"/>
    <origin xyz="0.3 0 0"/><axis xyz="1 0 0"/><limit lower="0" upper="0.3" effort="100" velocity="0.5"/></joint>
</robot>"#,
        l1 = link("l1", 2.0, 0.05),
        l2 = link("l2", 1.5, 0.1),
        l3 = link("l3", 0.5, 0.05),
    );
    let dir = Scratch::new("three");
    let file = dir.0.join("three.urdf");
    std::fs::write(&file, urdf).unwrap();
    let arm = sim::spec::arm::ArmScenario::from_urdf_file(&file, UrdfOptions::default()).unwrap();
    let s = arm.scenario();
    assert_eq!(s.dof(), 3);
    let [q, dq, _] = sampled_reference(s);
    // pan: no limits, so one turn about 0 less 0.1 rad; a = 0.4 (π − 0.1).
    let (lo, hi) = min_max(&q[0]);
    assert!(lo >= -std::f64::consts::PI + 0.1 && hi <= std::f64::consts::PI - 0.1);
    assert!(
        (hi - 0.4 * (std::f64::consts::PI - 0.1)).abs() < 2e-3,
        "{hi}"
    );
    // lift: the velocity limit sets a = 0.8 · 0.3 · 2.5 / 1.875 / 2 = 0.16.
    let (lo, hi) = min_max(&q[1]);
    assert!(
        (hi - 0.16).abs() < 1e-3 && (lo + 0.16).abs() < 1e-3,
        "[{lo}, {hi}]"
    );
    let (vlo, vhi) = min_max(&dq[1]);
    assert!(vlo.abs().max(vhi.abs()) <= 0.8 * 0.3 + 1e-9);
    // slide: the margin is a tenth of its 0.3 m range.
    let (lo, hi) = min_max(&q[2]);
    assert!(lo >= 0.03 - 1e-9 && hi <= 0.27 + 1e-9, "[{lo}, {hi}]");
    assert_eq!(
        s.faults.as_ref().unwrap().torque_limit.as_deref(),
        Some([40.0, 60.0, 100.0].as_slice())
    );
    assert!(matches!(s.plant.friction, FrictionModel::Viscous(_)));
    let short = s.edit(|s| s.duration = 1.0).unwrap();
    for c in &short.controllers {
        let out = run(&short, &c.name).unwrap_or_else(|e| panic!("{}: {e}", c.name));
        assert!(
            out.metrics.rmse_q.iter().all(|x| x.is_finite()),
            "{}",
            c.name
        );
    }
}

/// Bad input to the derivation: an unknown tip names the option and the
/// link; a joint whose position limits leave no room names the joint.
#[test]
fn a_bad_arm_is_refused_naming_the_option_or_the_joint() {
    let ur5 = Path::new(env!("CARGO_MANIFEST_DIR")).join("../robot-dynamics/robots/ur5.urdf");
    let options = UrdfOptions {
        tip: Some("no_such_link".into()),
        ..UrdfOptions::default()
    };
    match sim::spec::arm::ArmScenario::from_urdf_file(&ur5, options) {
        Err(SimError::InvalidOption { option, reason }) => {
            assert_eq!(option, "tip");
            assert!(reason.contains("no_such_link"), "{reason}");
        }
        other => panic!("expected InvalidOption, got {other:?}"),
    }
    let text = std::fs::read_to_string(&ur5).unwrap();
    let stuck = text.replacen(
        r#"lower="-3.14159265359" upper="3.14159265359""#,
        r#"lower="0.5" upper="0.5""#,
        1,
    );
    assert_ne!(stuck, text, "the UR5 URDF names the elbow's limits");
    let dir = Scratch::new("stuck");
    let file = dir.0.join("ur5.urdf");
    std::fs::write(&file, stuck).unwrap();
    match sim::spec::arm::ArmScenario::from_urdf_file(&file, UrdfOptions::default()) {
        Err(SimError::InvalidOption { option, reason }) => {
            assert_eq!(option, "urdf");
            assert!(reason.starts_with("joint `elbow_joint`"), "{reason}");
            assert!(reason.contains("no room to move"), "{reason}");
        }
        other => panic!("expected InvalidOption, got {other:?}"),
    }
}
