//! `cargo xtask arms-robustness`: every controller of the tuned arm
//! scenarios (`crates/sim/scenarios/{ur5,panda}-tuned.toml`) under the
//! perturbations an engineer checks before running a controller on the
//! robot, and each controller's delay margin; recorded in [`RECORD`] for the
//! report.
//!
//! # The perturbations
//!
//! Each is one run of the tuned scenario with one thing changed (the torque
//! limit and the error bound of the scenario stay):
//!
//! - **start off the reference**: `q(0) = q_d(0) + δ`, `δ_j = ±`[`OFFSET`]
//!   rad, the sign alternating from `+` on joint 1 (the arm starts at rest,
//!   away from where the reference begins);
//! - **half / full rated payload**: a point mass of half / all of the arm's
//!   rated payload ([`ArmSet::rated_payload`]) on the last link from
//!   [`PAYLOAD_AT`] s (`faults.payload`), at the tool point
//!   ([`ArmSet::tool_point`]): the arm carries a part it was not tuned with,
//!   from the start, so that the transient of taking up its weight falls in
//!   the first window (as the offset start's). The computed torque keeps the
//!   model without it;
//! - **measurement noise**: zero-mean Gaussian noise on the measured `q` and
//!   `q̇` ([`NOISE_Q`], [`NOISE_DQ`], seed [`NOISE_SEED`]), encoder and
//!   differentiated-velocity noise;
//! - **measurement delay**: the controller at `t_k` sees the state of
//!   `t_(k−d)`, `d` in [`DELAYS`] samples (1 ms each).
//!
//! # What passes
//!
//! A run passes when it completes (the error stays within the scenario's
//! 1 rad bound, state and torque finite) and its torque does not chatter by
//! the tuning's own rule (`arms::ChatterBound`) in every window after the
//! first: the first window holds the start-up and, for the offset start, the
//! transient the perturbation causes, which is what is being tested. The
//! torque limit may clip (the offset start needs more torque than the motors
//! give for a few tens of milliseconds); the clipped samples are recorded. A
//! controller's **delay margin** is the largest `d` of [`DELAYS`] such that
//! it passes with every delay up to `d`.
//!
//! Each completed run also records its fast share (`arms::fast_share`: how
//! much of the torque's variation is left after a centred
//! `arms::FAST_AVERAGE` moving average), reported and not judged: it tells
//! an oscillating torque from one that is only larger.
//!
//! # Regression
//!
//! The record keeps the tuned controllers it ran and, for [`PREFIX_RUNS`],
//! every controller's RMSE per joint over the first `arms::PREFIX` s.
//! `reproduce-paper --check-regression` ([`regression`]) fails when the
//! tuned scenarios hold other controllers (a retune without a rerun of this
//! command) or when those prefixes, rerun, differ from the record (a change
//! of the code or of the perturbations).

use std::path::Path;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sim::{Experiment, RunOptions};

use crate::arms::{self, ChatterBound};
use crate::check::Failure;
use crate::error::Error;
use crate::files;
use crate::setup::Setup;

/// The committed record.
pub(crate) const RECORD: &str = "xtask/arms-robustness.json";
/// The start offset per joint (rad).
pub(crate) const OFFSET: f64 = 0.2;
/// When the payload joins the last link (s).
pub(crate) const PAYLOAD_AT: f64 = 0.0;
/// Measurement noise: standard deviation on `q` (rad) and `q̇` (rad/s).
pub(crate) const NOISE_Q: f64 = 1e-4;
/// See [`NOISE_Q`].
pub(crate) const NOISE_DQ: f64 = 1e-3;
/// The noise seed.
pub(crate) const NOISE_SEED: u64 = 7;
/// The measurement delays tried (samples of 1 ms), in increasing order.
pub(crate) const DELAYS: [usize; 8] = [1, 2, 3, 4, 5, 6, 8, 10];
/// The perturbations whose first `arms::PREFIX` s `--check-regression`
/// reruns: one of each kind.
pub(crate) const PREFIX_RUNS: [Perturbation; 4] = [
    Perturbation::Offset,
    Perturbation::Payload(1.0),
    Perturbation::Noise,
    Perturbation::Delay(5),
];

/// What is specific to one arm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ArmSet {
    /// Scenario stem.
    pub(crate) arm: &'static str,
    /// The maker's rated payload (kg).
    pub(crate) rated_payload: f64,
    /// Where a payload sits, in the last link's frame (m).
    pub(crate) tool_point: [f64; 3],
    /// Where those two come from.
    pub(crate) source: &'static str,
}

/// The arms of [`arms::ARMS`], with their payload data.
pub(crate) const SETS: [ArmSet; 2] = [
    ArmSet {
        arm: "ur5",
        rated_payload: 5.0,
        tool_point: [0.0, 0.1323, 0.0],
        source: "UR5 data sheet: 5 kg; 5 cm beyond the tool flange `tool0`, which sits 0.0823 m \
                 along `wrist_3_link`'s y axis with its z axis along that y (the URDF's \
                 `wrist_3_link-tool0_fixed_joint`)",
    },
    ArmSet {
        arm: "panda",
        rated_payload: 3.0,
        tool_point: [0.0, 0.0, 0.2104],
        source: "Franka Emika Panda data sheet: 3 kg; the hand's tool centre point \
                 `panda_hand_tcp`, 0.107 + 0.1034 m along `panda_link7`'s z axis (the URDF's \
                 `panda_joint8` and `panda_hand_tcp_joint`)",
    },
];

impl ArmSet {
    /// The payload data of an arm of one's own, from the options of `cargo
    /// xtask arms --scenario`: the rated payload `mass` (kg, finite and
    /// above 0) at `at` (three finite lengths in m, in the last link's
    /// frame); the error names the option.
    pub(crate) fn given(mass: f64, at: &[f64]) -> Result<Self, Error> {
        let at: [f64; 3] = at.try_into().map_err(|_| {
            Error::Invalid(format!(
                "--tool-point: expected X,Y,Z (3 lengths in m), got {} value{}",
                at.len(),
                if at.len() == 1 { "" } else { "s" }
            ))
        })?;
        if !(mass.is_finite() && mass > 0.0) {
            return Err(Error::Invalid(format!(
                "--payload {mass}: the arm's rated payload must be a finite mass above 0 kg"
            )));
        }
        if let Some(i) = at.iter().position(|v| !v.is_finite()) {
            return Err(Error::Invalid(format!(
                "--tool-point: coordinate {i} is {}, not a finite length (m)",
                at[i]
            )));
        }
        Ok(Self {
            arm: "scenario",
            rated_payload: mass,
            tool_point: at,
            source: "given with `--payload` and `--tool-point`",
        })
    }
}

/// The payload data of the shipped arm `arm` (a stem of [`arms::ARMS`]).
pub(crate) fn set_of(arm: &str) -> Result<&'static ArmSet, Error> {
    SETS.iter()
        .find(|s| s.arm == arm)
        .ok_or_else(|| Error::Invalid(format!("no perturbation set for the arm {arm}")))
}

/// One perturbation of the set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Perturbation {
    Offset,
    Payload(f64),
    Noise,
    Delay(usize),
}

impl Perturbation {
    /// The whole set, in the report's order.
    pub(crate) fn all() -> Vec<Self> {
        let mut v = vec![
            Self::Offset,
            Self::Payload(0.5),
            Self::Payload(1.0),
            Self::Noise,
        ];
        v.extend(DELAYS.iter().map(|&d| Self::Delay(d)));
        v
    }

    /// The report's label.
    pub(crate) fn label(&self, set: &ArmSet) -> String {
        match self {
            Self::Offset => format!("start {OFFSET} rad off (± per joint)"),
            Self::Payload(f) => format!(
                "{} kg payload from t = {PAYLOAD_AT} s ({} rated)",
                f * set.rated_payload,
                if *f >= 1.0 { "full" } else { "half" }
            ),
            Self::Noise => format!("noise σ = {NOISE_Q} rad, {NOISE_DQ} rad/s"),
            Self::Delay(d) => format!("delay {d} ms"),
        }
    }

    /// The tuned scenario with this perturbation.
    pub(crate) fn apply(&self, tuned: &Setup, set: &ArmSet) -> Result<Setup, Error> {
        let n = tuned.scenario().dof();
        tuned.edited(|s| {
            let faults = s.faults.get_or_insert_with(Default::default);
            match *self {
                Self::Offset => {
                    for (j, q) in s.initial_state.q.iter_mut().enumerate() {
                        *q += if j % 2 == 0 { OFFSET } else { -OFFSET };
                    }
                }
                Self::Payload(f) => {
                    faults.payload = Some(sim::spec::PayloadChange::point_mass(
                        PAYLOAD_AT,
                        f * set.rated_payload,
                        set.tool_point,
                    ));
                }
                Self::Noise => {
                    faults.noise = Some(sim::engine::NoiseSpec {
                        q_std: vec![NOISE_Q; n],
                        qd_std: vec![NOISE_DQ; n],
                        seed: NOISE_SEED,
                    });
                }
                Self::Delay(d) => faults.delay_samples = d,
            }
        })
    }
}

/// One controller's run under one perturbation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct Outcome {
    /// `Σ_j RMSE(q_j)` (rad), when the run completed.
    pub(crate) rmse_sum: Option<f64>,
    /// Samples the torque limit clipped, summed over the joints.
    pub(crate) limit_hits: usize,
    /// `max_(j, w ≥ 2) TV_w(τ_j) ÷ TV_w(τ*_j)`, when the run completed.
    pub(crate) window_ratio: Option<f64>,
    /// Why the run does not pass (stopped, or chatters), if it does not.
    pub(crate) failure: Option<String>,
    /// The largest share of the torque's variation that is fast
    /// (`arms::fast_share`, over the joints and the windows after the
    /// first), when the run completed: reported, not judged.
    #[serde(default)]
    pub(crate) fast_share: Option<f64>,
}

/// One row of an arm's table: a perturbation, each controller's outcome.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct Row {
    /// The perturbation ([`Perturbation::label`]).
    pub(crate) perturbation: String,
    /// Whether the chatter bound judged these runs (not under noise).
    pub(crate) judged: bool,
    /// In the order of [`arms::CONTROLLERS`].
    pub(crate) outcomes: Vec<Outcome>,
}

/// Everything recorded for one arm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct ArmRobustness {
    /// Scenario stem.
    pub(crate) arm: String,
    /// Label.
    pub(crate) label: String,
    /// The rated payload (kg) and where it is placed, with the source.
    pub(crate) payload: String,
    /// The controllers of the tuned scenario that ran (its `[[controllers]]`
    /// as JSON: the staleness check compares them).
    pub(crate) controllers: serde_json::Value,
    /// The nominal run, then one row per perturbation.
    pub(crate) rows: Vec<Row>,
    /// Per controller ([`arms::CONTROLLERS`]), the delay margin in samples
    /// (`0` when even [`DELAYS`]`[0]` fails).
    pub(crate) delay_margin: Vec<usize>,
    /// Per perturbation of [`PREFIX_RUNS`], its label and per controller
    /// the RMSE per joint over the first `arms::PREFIX` s (`None`: the
    /// prefix did not complete).
    pub(crate) prefix: Vec<(String, Vec<Option<Vec<f64>>>)>,
}

/// Per controller ([`arms::CONTROLLERS`]), the RMSE per joint of the first
/// `arms::PREFIX` s of `p` on `tuned` (`None` when it did not complete).
fn prefix_rmse(
    tuned: &Setup,
    set: &ArmSet,
    p: Perturbation,
) -> Result<Vec<Option<Vec<f64>>>, Error> {
    let short = p.apply(&tuned.with_duration(arms::PREFIX)?, set)?;
    Ok(arms::CONTROLLERS
        .par_iter()
        .map(|c| {
            Experiment::new(short.scenario())
                .run(c, RunOptions::new())
                .ok()
                .filter(|r| r.failure.is_none())
                .and_then(|r| r.metrics.map(|m| m.rmse_q))
        })
        .collect())
}

/// The committed record ([`RECORD`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct Record {
    /// What a pass is.
    pub(crate) criterion: String,
    /// One record per arm.
    pub(crate) arms: Vec<ArmRobustness>,
}

/// The outcome of `controller` on `setup`; with `judge`, its torque
/// variation is judged against `bound` (the windows after the first).
pub(crate) fn outcome(
    setup: &Setup,
    controller: &str,
    bound: &ChatterBound,
    ideal: &[Vec<f64>],
    judge: bool,
) -> Outcome {
    let run = match Experiment::new(setup.scenario()).run(controller, RunOptions::new()) {
        Ok(r) => r,
        Err(e) => {
            return Outcome {
                rmse_sum: None,
                limit_hits: 0,
                window_ratio: None,
                failure: Some(e.to_string()),
                fast_share: None,
            };
        }
    };
    let limit_hits = run.saturated_samples.iter().sum();
    if let Some(f) = &run.failure {
        return Outcome {
            rmse_sum: None,
            limit_hits,
            window_ratio: None,
            failure: Some(f.to_string()),
            fast_share: None,
        };
    }
    let rmse_sum = run
        .metrics
        .as_ref()
        .map(|m| m.rmse_q.iter().sum::<f64>())
        .filter(|s| s.is_finite());
    let (windows, span) = arms::chatter_windows(&run.trace);
    let failure = if rmse_sum.is_none() {
        Some("no finite RMSE".to_owned())
    } else if judge {
        arms::window_chatter(&windows, bound, span)
    } else {
        None
    };
    let trace = &run.trace;
    let dt = trace.t.get(1).zip(trace.t.first()).map(|(b, a)| b - a);
    let fast_share = dt.filter(|dt| *dt > 0.0).and_then(|dt| {
        let half = (arms::FAST_AVERAGE / (2.0 * dt)).round() as usize;
        arms::fast_share(&trace.tau, trace.dof, half).map(|(_, _, s)| s)
    });
    Outcome {
        rmse_sum,
        limit_hits,
        window_ratio: arms::later_window_ratio(&windows, ideal),
        failure,
        fast_share,
    }
}

/// The delay margin of each controller from its outcomes under
/// [`DELAYS`] (in that order): the largest delay up to which every run
/// passes.
pub(crate) fn delay_margins(delay_rows: &[&Row], controllers: usize) -> Vec<usize> {
    (0..controllers)
        .map(|c| {
            DELAYS
                .iter()
                .zip(delay_rows)
                .take_while(|(_, row)| row.outcomes[c].failure.is_none())
                .last()
                .map_or(0, |(d, _)| *d)
        })
        .collect()
}

/// Runs the set on both arms and writes [`RECORD`] (or prints only, with
/// `dry_run`).
pub(crate) fn arms_robustness(root: &Path, dry_run: bool) -> Result<bool, Error> {
    let mut record = Record {
        criterion: format!(
            "a run passes when it completes (|e| within the scenario's 1 rad bound, state and \
             torque finite) and, in each of the {} equal windows of the run after the first, \
             every joint's torque varies by at most {} times as much as the exact \
             inverse-dynamics torque along the reference in that window (the loaded arm's once \
             a payload joins); the torque limit may clip (its hits are counted). Under \
             measurement noise the variation is the noise's and only completion counts. The \
             delay margin is the largest delay of {:?} ms up to which every delay passes.",
            arms::CHATTER_WINDOWS,
            arms::CHATTER_FACTOR,
            DELAYS
        ),
        arms: Vec::new(),
    };
    for ((arm, label), set) in arms::ARMS.iter().zip(&SETS) {
        debug_assert_eq!(*arm, set.arm);
        let tuned = Setup::load_file(&root.join(arms::tuned_scenario(arm)))?;
        let perturbations = Perturbation::all();
        // Per run: its label, scenario, ideal torque variation (the loaded
        // arm's after a payload joins), bound, and whether the bound judges
        // it (not under noise: there the variation is the noise's, reported).
        let mut setups = vec![("nominal".to_owned(), tuned.clone(), true)];
        for p in &perturbations {
            setups.push((
                p.label(set),
                p.apply(&tuned, set)?,
                *p != Perturbation::Noise,
            ));
        }
        let ideals = setups
            .iter()
            .map(|(_, s, _)| arms::ideal_torque_variation(s))
            .collect::<Result<Vec<_>, _>>()?;
        let bounds: Vec<ChatterBound> = ideals.iter().map(|i| arms::chatter_bound(i)).collect();
        let jobs: Vec<(usize, usize)> = (0..setups.len())
            .flat_map(|s| (0..arms::CONTROLLERS.len()).map(move |c| (s, c)))
            .collect();
        let outcomes: Vec<Outcome> = jobs
            .par_iter()
            .map(|&(s, c)| {
                let (_, setup, judge) = &setups[s];
                outcome(setup, arms::CONTROLLERS[c], &bounds[s], &ideals[s], *judge)
            })
            .collect();
        let rows: Vec<Row> = setups
            .iter()
            .zip(outcomes.chunks(arms::CONTROLLERS.len()))
            .map(|((label, _, judged), o)| Row {
                perturbation: label.clone(),
                judged: *judged,
                outcomes: o.to_vec(),
            })
            .collect();
        let delay_rows: Vec<&Row> = rows
            .iter()
            .skip(1)
            .zip(&perturbations)
            .filter(|(_, p)| matches!(p, Perturbation::Delay(_)))
            .map(|(r, _)| r)
            .collect();
        let delay_margin = delay_margins(&delay_rows, arms::CONTROLLERS.len());
        for row in &rows {
            println!(
                "{label} {:<44} {}",
                row.perturbation,
                row.outcomes
                    .iter()
                    .map(|o| match (&o.failure, o.rmse_sum) {
                        (None, Some(s)) => format!("{s:.2e}"),
                        _ => "FAIL".to_owned(),
                    })
                    .collect::<Vec<_>>()
                    .join("  ")
            );
        }
        println!("{label} delay margin (ms): {delay_margin:?}");
        record.arms.push(ArmRobustness {
            arm: (*arm).to_owned(),
            label: (*label).to_owned(),
            payload: format!(
                "{} kg rated at {:?} m in the last link's frame ({})",
                set.rated_payload, set.tool_point, set.source
            ),
            controllers: controllers_json(&tuned)?,
            rows,
            delay_margin,
            prefix: PREFIX_RUNS
                .iter()
                .map(|&p| Ok((p.label(set), prefix_rmse(&tuned, set, p)?)))
                .collect::<Result<Vec<_>, Error>>()?,
        });
    }
    if dry_run {
        println!("--dry-run: nothing written");
        return Ok(true);
    }
    files::write_json(&root.join(RECORD), &record)?;
    println!("wrote {RECORD}; `cargo xtask reproduce-paper` reports it");
    Ok(true)
}

/// The controllers of `setup` as JSON (what the staleness check compares).
fn controllers_json(setup: &Setup) -> Result<serde_json::Value, Error> {
    serde_json::to_value(&setup.scenario().controllers)
        .map_err(|e| Error::Invalid(format!("the tuned controllers as JSON: {e}")))
}

/// The check of `reproduce-paper --check-regression` (module docs): one
/// failure per arm whose tuned controllers are not those the record ran, and
/// one per prefix run that differs from the record (relative `1e-6`, absolute
/// `1e-10`, as every regression check; `None` on one side only differs).
pub(crate) fn regression(root: &Path, record: &Record) -> Result<Vec<Failure>, Error> {
    let mut failures = Vec::new();
    for a in &record.arms {
        let stale = |detail: String| Failure::ArmsRobustnessStale {
            arm: a.arm.clone(),
            detail,
        };
        let tuned = Setup::load_file(&root.join(arms::tuned_scenario(&a.arm)))?;
        if controllers_json(&tuned)? != a.controllers {
            failures.push(stale(format!(
                "it was run on other controllers than those of {}",
                arms::tuned_scenario(&a.arm)
            )));
            continue;
        }
        let Some(set) = SETS.iter().find(|s| s.arm == a.arm) else {
            failures.push(stale("no perturbation set for this arm".to_owned()));
            continue;
        };
        for &p in &PREFIX_RUNS {
            let label = p.label(set);
            let Some((_, recorded)) = a.prefix.iter().find(|(l, _)| *l == label) else {
                failures.push(stale(format!("no prefix recorded for `{label}`")));
                continue;
            };
            let now = prefix_rmse(&tuned, set, p)?;
            for ((c, n), r) in arms::CONTROLLERS.iter().zip(&now).zip(recorded) {
                let agrees = match (n, r) {
                    (Some(n), Some(r)) => {
                        n.len() == r.len()
                            && n.iter().zip(r).all(|(x, y)| crate::check::agrees(*x, *y))
                    }
                    (None, None) => true,
                    _ => false,
                };
                if !agrees {
                    failures.push(stale(format!(
                        "`{label}`, {c}: RMSE over the first {} s is {n:?}, recorded {r:?}",
                        arms::PREFIX
                    )));
                }
            }
        }
    }
    Ok(failures)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(pass: &[bool]) -> Row {
        Row {
            perturbation: String::new(),
            judged: true,
            outcomes: pass
                .iter()
                .map(|&p| Outcome {
                    rmse_sum: Some(0.1),
                    limit_hits: 0,
                    window_ratio: Some(1.0),
                    failure: (!p).then(|| "chatters".to_owned()),
                    fast_share: Some(0.01),
                })
                .collect(),
        }
    }

    #[test]
    fn the_delay_margin_is_the_last_delay_of_an_unbroken_run_of_passes() {
        // Controller 0 passes 1–3 ms, fails 4, passes 5 again: margin 3.
        // Controller 1 fails at once: 0. Controller 2 passes all: the last.
        let passes = [
            [true, false, true],
            [true, false, true],
            [true, false, true],
            [false, false, true],
            [true, false, true],
            [true, false, true],
            [true, false, true],
            [true, false, true],
        ];
        let rows: Vec<Row> = passes.iter().map(|p| row(p)).collect();
        let refs: Vec<&Row> = rows.iter().collect();
        assert_eq!(
            delay_margins(&refs, 3),
            vec![3, 0, DELAYS[DELAYS.len() - 1]]
        );
    }

    fn root() -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
    }

    #[test]
    fn each_perturbation_changes_only_its_own_part_of_the_scenario() {
        let root = root();
        let tuned = Setup::load_file(&root.join(arms::tuned_scenario("panda"))).unwrap();
        let set = &SETS[1];
        let base = tuned.scenario().spec();
        let off = Perturbation::Offset.apply(&tuned, set).unwrap();
        let q0 = &off.scenario().spec().initial_state.q;
        for (j, (a, b)) in q0.iter().zip(&base.initial_state.q).enumerate() {
            let want = if j % 2 == 0 { OFFSET } else { -OFFSET };
            assert!((a - b - want).abs() < 1e-12, "joint {j}");
        }
        let heavy = Perturbation::Payload(0.5).apply(&tuned, set).unwrap();
        let f = heavy.scenario().spec().faults.clone().unwrap();
        let p = f.payload.unwrap();
        assert_eq!((p.at, p.mass, p.com), (PAYLOAD_AT, 1.5, set.tool_point));
        assert!(Perturbation::Payload(0.5).label(set).contains("1.5 kg"));
        // The scenario's own faults stay.
        assert_eq!(f.torque_limit, base.faults.as_ref().unwrap().torque_limit);
        let late = Perturbation::Delay(4).apply(&tuned, set).unwrap();
        assert_eq!(
            late.scenario()
                .spec()
                .faults
                .as_ref()
                .unwrap()
                .delay_samples,
            4
        );
        let noisy = Perturbation::Noise.apply(&tuned, set).unwrap();
        let noise = noisy
            .scenario()
            .spec()
            .faults
            .clone()
            .unwrap()
            .noise
            .unwrap();
        assert_eq!(noise.q_std, vec![NOISE_Q; 7]);
        assert_eq!(noise.qd_std, vec![NOISE_DQ; 7]);
    }

    /// The payload's ideal torque is the loaded arm's from the sample it
    /// joins: the window before is unchanged, the one holding the step
    /// varies by more, the step in the shoulder's gravity torque included.
    #[test]
    fn the_ideal_torque_carries_the_payload_from_when_it_joins() {
        let root = root();
        let tuned = Setup::load_file(&root.join(arms::tuned_scenario("panda"))).unwrap();
        let set = &SETS[1];
        let plain = arms::ideal_torque_variation(&tuned).unwrap();
        let heavy = tuned
            .edited(|s| {
                s.faults.get_or_insert_with(Default::default).payload = Some(
                    sim::spec::PayloadChange::point_mass(5.0, set.rated_payload, set.tool_point),
                );
            })
            .unwrap();
        let loaded = arms::ideal_torque_variation(&heavy).unwrap();
        // At 5 s: window 1 (0–2.5 s) is before it; the increment into
        // t = 5 s, the step, is window 2's last (`arms::windowed_variation`).
        assert_eq!(plain[0], loaded[0]);
        assert!(
            loaded[1][1] > plain[1][1] + 1.0,
            "{} vs {}",
            loaded[1][1],
            plain[1][1]
        );
        // Without the payload switch the two are the same computation.
        let none = tuned.edited(|_| {}).unwrap();
        assert_eq!(arms::ideal_torque_variation(&none).unwrap(), plain);
    }

    /// The record's gate, run on the committed record: it passes; a
    /// recorded prefix moved by 1e-4 relative fails, naming the run; a
    /// record of other controllers fails.
    #[test]
    fn the_committed_record_passes_its_gate_and_a_changed_one_fails() {
        let root = root();
        let record: Record = files::read_json_if_present(&root.join(RECORD))
            .unwrap()
            .expect("the record is committed");
        assert_eq!(regression(&root, &record).unwrap(), vec![]);
        let mut moved = record.clone();
        let cell = moved.arms[0].prefix[0].1[0].as_mut().unwrap();
        cell[1] *= 1.0 + 1e-4;
        let f = regression(&root, &moved).unwrap();
        assert_eq!(f.len(), 1, "{f:?}");
        assert!(f[0].to_string().contains("start 0.2 rad off"), "{}", f[0]);
    }

    #[test]
    fn a_record_of_other_controllers_is_stale() {
        let root = root();
        let tuned = Setup::load_file(&root.join(arms::tuned_scenario("ur5"))).unwrap();
        let mut record = Record {
            criterion: String::new(),
            arms: vec![ArmRobustness {
                arm: "ur5".to_owned(),
                label: "UR5".to_owned(),
                payload: String::new(),
                controllers: controllers_json(&tuned).unwrap(),
                rows: vec![],
                delay_margin: vec![],
                prefix: vec![],
            }],
        };
        // Right controllers, no prefixes recorded: each missing one is named.
        let missing = regression(&root, &record).unwrap();
        assert_eq!(missing.len(), PREFIX_RUNS.len());
        assert!(missing[0].to_string().contains("no prefix recorded"));
        let retuned = tuned
            .edited(|s| {
                let c = s
                    .controllers
                    .iter_mut()
                    .find(|c| c.name == "tfcmac")
                    .unwrap();
                c.rates.as_mut().unwrap().consequents *= 1.01;
            })
            .unwrap();
        record.arms[0].controllers = controllers_json(&retuned).unwrap();
        let failures = regression(&root, &record).unwrap();
        assert_eq!(failures.len(), 1);
        assert!(
            failures[0].to_string().contains("arms-robustness"),
            "{}",
            failures[0]
        );
    }
}
