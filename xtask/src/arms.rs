//! `cargo xtask arms`: every controller on the shipped 6- and 7-joint arms
//! (`crates/sim/scenarios/{ur5,panda}.toml`), after the same equal-budget
//! search for each scheme, recorded for the report.
//!
//! **Search.** For each arm and each of RBF, CMAC, RCMAC and TFCMAC: the
//! free parameters of the nominal search (`Setup::free_parameters`: the NN
//! input, rates, widths, layers and blocks or centres), with each input's box
//! the one the arm scenario holds for it ([`input_box`]: derived from that
//! arm's reference by the rule in the scenario's header; the paper arm's
//! boxes do not apply), plus the robust modifications the robust tune offers (`Setup::free_parameters_for`
//! with `robust`: the sign term or a boundary layer and its width, σ- or
//! e-modification and its gain, a parameter bound); the same deterministic
//! design and the same budget for every scheme, in two stages. The global
//! stage is `tune::design` over the whole box (the scenario's point, then a
//! Halton sequence; [`DEFAULT_BUDGET`] points). The local stage
//! ([`local_design`], [`DEFAULT_LOCAL_BUDGET`] points) is the same kind of
//! design in a box around the global stage's best feasible candidate, a
//! quarter of each axis's range wide with that candidate's categories held;
//! it runs only when some global candidate is feasible. Few global
//! candidates are feasible on the arms (3–28 of 192 per scheme), and the
//! local stage spends its points where they are.
//!
//! **Objective.** `Σ_j RMSE(q_j)` over the 10 s run. A candidate is
//! infeasible when it fails any of the perturbed runs of [`ROBUST_CHECKS`]
//! (the start off the reference, half the rated payload, measurement delays
//! of 2 and 5 ms; `arms_robust` defines them and what passes: completing,
//! and the chatter bound below in every window but the first), or when its
//! nominal run fails (the scenario's 1 rad error bound, a
//! non-finite state), when the scenario's torque limit (the URDF's effort
//! limits) clips any sample (a tuning that needs more than the motors give
//! is not a result), or when its torque chatters: the total variation
//! `Σ_k |τ_j(t_k) − τ_j(t_(k−1))|` of some joint exceeds [`CHATTER_FACTOR`]
//! times that of the exact inverse-dynamics torque along the reference
//! ([`ideal_torque_variation`], what a perfect tracker applies), over the
//! whole run or over any of its [`CHATTER_WINDOWS`] equal windows but the
//! first, each taken on its own ([`ChatterBound`]). Total variation counts
//! both failure modes RMSE hides: the sign term's `±μ` switching at the
//! sample rate (`0.6 N·m` per sample at `μ = 0.3`, `6 000 N·m` over the run,
//! against `0.5`–`180 N·m` for the ideal torque) and oscillation from
//! adaptation. The windows (2.5 s, one minimum-jerk move of the shipped
//! arms) keep an oscillation that starts late from hiding in the whole
//! run's sum: under the whole-run bound alone, the Panda's TFCMAC was chosen
//! with a 2 Hz oscillation from t ≈ 7.5 s. The first window holds the
//! start-up, where every controller raises its torque from `τ(0)` to carry
//! the arm (PD too: 16–24 times the ideal variation there), and is left to
//! the whole-run term. The factor `5` leaves room for the feedback a
//! tracking error needs: PD, smooth but with the largest errors of the six,
//! reaches 3.7 over the run (UR5; 2.7 on the Panda) and 2.3 in a later
//! window. The earliest candidate wins a tie; when no candidate is feasible the scheme
//! keeps its shipped values, and the report says so.
//!
//! **A scenario of one's own.** [`arms_scenario`] (`cargo xtask arms
//! --scenario FILE --payload KG [--tool-point X,Y,Z]`) runs the same
//! [`search`] on any arm scenario with a chain or URDF plant and the four
//! schemes by name (what `sim init` writes), with the payload checks at the
//! given rated payload (`arms_robust::ArmSet::given`), and writes
//! `STEM-tuned.toml` and `STEM-tuned.json` ([`TunedFiles`]) next to the file.
//!
//! **Outputs.** `crates/sim/scenarios/{arm}-tuned.toml` (extends
//! `{arm}.toml` with only the values that differ), the record
//! [`RECORD`] (every candidate, and per controller the RMSE per joint, peak
//! and RMS torque, torque-limit hits, and the RMSE over the first
//! [`PREFIX`] s) and the figures under [`FIGURES`]. `reproduce-paper`
//! renders the record; its `--check-regression` reruns only the first
//! [`PREFIX`] s of every controller and requires the recorded prefix RMSE,
//! so a stale record fails the gate.

use std::cmp::Ordering;
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sim::plot::{self, Labelled};
use sim::{Experiment, RunOptions, Trace};

use crate::arms_robust::Perturbation;
use crate::check::Failure;
use crate::error::Error;
use crate::files;
use crate::paper;
use crate::setup::Setup;
use crate::tune::{self, Axis};

/// The arms: scenario stem and label.
pub(crate) const ARMS: [(&str, &str); 2] = [("ur5", "UR5"), ("panda", "Franka Panda")];
/// The record of the searches and runs.
pub(crate) const RECORD: &str = "xtask/arms-record.json";
/// Where the figures are written (committed, embedded by the report).
pub(crate) const FIGURES: &str = "docs/figures/arms";
/// Candidates of the global stage per scheme and arm unless `--budget`
/// says otherwise: four times the nominal search's 48, because the
/// perturbed runs of [`ROBUST_CHECKS`] leave few feasible points. With 48 no
/// Panda candidate of any scheme was feasible; with 96 every scheme had one,
/// but the chosen Panda candidates were among the last of the design (67–92
/// of 96), and 192 improved three of the eight choices (the design is
/// nested: its first 96 points are those of 96, so a larger budget never
/// chooses worse).
pub(crate) const DEFAULT_BUDGET: usize = 192;
/// Candidates of the local stage per scheme and arm unless `--local` says
/// otherwise: half the global budget, spent around the global stage's best
/// feasible candidate ([`local_design`]).
pub(crate) const DEFAULT_LOCAL_BUDGET: usize = 96;
/// Half the local box's extent on every searched axis, as a fraction of
/// the axis's range (on a log scale for a continuous axis): the box spans a
/// quarter of each range ([`local_axes`]).
pub(crate) const LOCAL_SPAN: f64 = 0.125;
/// How many times the ideal torque's total variation a candidate's torque
/// may vary by, on every joint ([`chatter_bound`]).
pub(crate) const CHATTER_FACTOR: f64 = 5.0;
/// How many consecutive windows of equal length the chatter bound is
/// applied to, each on its own ([`windowed_variation`]).
pub(crate) const CHATTER_WINDOWS: usize = 4;
/// The perturbed runs every feasible candidate must pass too (module docs).
pub(crate) const ROBUST_CHECKS: [Perturbation; 4] = [
    Perturbation::Offset,
    Perturbation::Payload(0.5),
    Perturbation::Delay(2),
    Perturbation::Delay(5),
];
/// The prefix (s) of every run that `--check-regression` reruns.
pub(crate) const PREFIX: f64 = 0.5;
/// Every controller of an arm scenario, in the report's order.
pub(crate) const CONTROLLERS: [&str; 6] =
    ["rbf", "cmac", "rcmac", "tfcmac", "pd", "computed-torque"];

/// The base scenario of `arm`, relative to the root.
pub(crate) fn scenario(arm: &str) -> String {
    format!("crates/sim/scenarios/{arm}.toml")
}

/// The tuned scenario of `arm`, relative to the root.
pub(crate) fn tuned_scenario(arm: &str) -> String {
    format!("crates/sim/scenarios/{arm}-tuned.toml")
}

/// One candidate of an arm search.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct ArmCandidate {
    /// Parameter values, in the order of the axes.
    pub(crate) values: Vec<f64>,
    /// RMSE per joint (rad), when the run completed.
    pub(crate) rmse_q: Option<Vec<f64>>,
    /// Samples at which the torque limit clipped, summed over the joints.
    pub(crate) saturated: usize,
    /// Total variation of `τ_j` (N·m), when the run completed.
    #[serde(default)]
    pub(crate) tau_variation: Option<Vec<f64>>,
    /// The same per window ([`windowed_variation`]), when the run completed.
    #[serde(default)]
    pub(crate) tau_variation_windows: Option<Vec<Vec<f64>>>,
    /// Why the candidate is infeasible, if it is.
    pub(crate) failure: Option<String>,
}

impl ArmCandidate {
    /// `Σ_j RMSE(q_j)`, infinite for an infeasible candidate.
    pub(crate) fn objective(&self) -> f64 {
        match (&self.failure, &self.rmse_q) {
            (None, Some(r)) => r.iter().sum(),
            _ => f64::INFINITY,
        }
    }
}

/// The search of one scheme on one arm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct ArmSearch {
    /// The scheme.
    pub(crate) controller: String,
    /// The free parameters searched.
    pub(crate) axes: Vec<Axis>,
    /// Every candidate: the global stage's (the shipped point first), then
    /// the local stage's.
    pub(crate) candidates: Vec<ArmCandidate>,
    /// How many of `candidates` the global stage evaluated.
    pub(crate) global: usize,
    /// The global candidate the local stage searched around (the global
    /// stage's best), `None` when no global candidate was feasible and there
    /// was no local stage.
    pub(crate) local_centre: Option<usize>,
    /// The chosen candidate (lowest objective; the earliest wins a tie; `0`
    /// when none is feasible).
    pub(crate) best: usize,
}

/// One controller's run on the tuned arm scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct ArmResult {
    /// Controller name.
    pub(crate) controller: String,
    /// Why the run stopped early, if it did (then the statistics are of the
    /// part that ran).
    pub(crate) failure: Option<String>,
    /// RMSE of `q_j` (rad).
    pub(crate) rmse_q: Vec<f64>,
    /// Peak `|τ_j|` (N·m).
    pub(crate) peak_tau: Vec<f64>,
    /// RMS `τ_j` (N·m).
    pub(crate) rms_tau: Vec<f64>,
    /// Samples at which the torque limit clipped `τ_j`.
    pub(crate) limit_hits: Vec<usize>,
    /// Total variation of `τ_j` (N·m).
    #[serde(default)]
    pub(crate) tau_variation: Vec<f64>,
    /// The same per window ([`windowed_variation`]).
    #[serde(default)]
    pub(crate) tau_variation_windows: Vec<Vec<f64>>,
    /// RMSE of `q_j` over the first [`PREFIX`] s (the regression guard).
    pub(crate) prefix_rmse_q: Vec<f64>,
}

/// Everything recorded for one arm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct ArmRecord {
    /// Scenario stem (`ur5`).
    pub(crate) arm: String,
    /// Label (`UR5`).
    pub(crate) label: String,
    /// Joints.
    pub(crate) dof: usize,
    /// The torque limit of the scenario (N·m per joint).
    pub(crate) torque_limit: Vec<f64>,
    /// Total variation of the exact inverse-dynamics torque along the
    /// reference (N·m per joint, the sum of the windows').
    #[serde(default)]
    pub(crate) ideal_tau_variation: Vec<f64>,
    /// The same per window (N·m per joint, [`ideal_torque_variation`]).
    #[serde(default)]
    pub(crate) ideal_tau_variation_windows: Vec<Vec<f64>>,
    /// One search per scheme.
    pub(crate) searches: Vec<ArmSearch>,
    /// Every controller on the tuned scenario.
    pub(crate) results: Vec<ArmResult>,
}

/// The committed record ([`RECORD`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct ArmsRecord {
    /// Candidates of the global stage per scheme and arm.
    pub(crate) budget: usize,
    /// Candidates of the local stage per scheme and arm (when it runs).
    pub(crate) local_budget: usize,
    /// What is minimised, and what makes a candidate infeasible.
    pub(crate) objective: String,
    /// One record per arm.
    pub(crate) arms: Vec<ArmRecord>,
}

/// The total variation of a torque sequence per window and joint (N·m):
/// `tau` holds `samples` rows of `dof` torques (row-major, as
/// [`Trace::tau`]); the increments `k = 1..samples` are split into
/// [`CHATTER_WINDOWS`] consecutive windows of (as nearly as possible) equal
/// length, increment `k` to window `⌊(k − 1) W / (samples − 1)⌋`. The
/// windows' sums per joint are the whole sequence's total variation.
pub(crate) fn windowed_variation(tau: &[f64], dof: usize) -> [Vec<f64>; CHATTER_WINDOWS] {
    let mut tv: [Vec<f64>; CHATTER_WINDOWS] = std::array::from_fn(|_| vec![0.0; dof]);
    let rows = tau.len().checked_div(dof).unwrap_or(0);
    let increments = rows.saturating_sub(1);
    for k in 1..rows {
        let w = (k - 1) * CHATTER_WINDOWS / increments;
        let (prev, now) = (&tau[(k - 1) * dof..k * dof], &tau[k * dof..(k + 1) * dof]);
        for ((acc, a), b) in tv[w].iter_mut().zip(prev).zip(now) {
            *acc += (b - a).abs();
        }
    }
    tv
}

/// The length (s) of the centred moving average that [`fast_share`]
/// subtracts: content above about `1 / FAST_AVERAGE` (10 Hz) is fast, the
/// reference's minimum-jerk moves (2.5 s each) and their transients are not.
pub(crate) const FAST_AVERAGE: f64 = 0.1;

/// How much of a torque's variation is fast, the measure that separates
/// oscillation and chatter from a torque that is merely larger (a heavier
/// load, larger errors): per joint and window of [`windowed_variation`],
/// `TV(τ_j − τ̄_j) ÷ TV(τ_j)`, both over the window's increments at samples
/// `k` with `half ≤ k − 1` and `k + half < samples`, where `τ̄_j(t_k)` is the
/// mean of `τ_j` over the `2 · half + 1` samples centred on `t_k` (the
/// neighbours may lie in the next window; `0` for a joint whose torque does
/// not vary there). Returns the largest over the joints and the windows
/// after the first (the start-up's), with its joint and window; `None` when
/// the sequence is too short for any such increment.
pub(crate) fn fast_share(tau: &[f64], dof: usize, half: usize) -> Option<(usize, usize, f64)> {
    let rows = tau.len().checked_div(dof).unwrap_or(0);
    let increments = rows.saturating_sub(1);
    let span = 2 * half + 1;
    if increments == 0 || rows < span + 1 {
        return None;
    }
    let mut worst: Option<(usize, usize, f64)> = None;
    let mut sums = vec![vec![0.0; dof]; CHATTER_WINDOWS];
    let mut fasts = vec![vec![0.0; dof]; CHATTER_WINDOWS];
    for j in 0..dof {
        let at = |k: usize| tau[k * dof + j];
        // Running sum of the `span` samples centred on `k`.
        let mut window_sum: f64 = (0..span).map(at).sum();
        let mut residual_prev = at(half) - window_sum / span as f64;
        for k in half + 1..rows - half {
            window_sum += at(k + half) - at(k - half - 1);
            let residual = at(k) - window_sum / span as f64;
            let w = (k - 1) * CHATTER_WINDOWS / increments;
            sums[w][j] += (at(k) - at(k - 1)).abs();
            fasts[w][j] += (residual - residual_prev).abs();
            residual_prev = residual;
        }
    }
    for w in 1..CHATTER_WINDOWS {
        for j in 0..dof {
            let share = if sums[w][j] > 0.0 {
                fasts[w][j] / sums[w][j]
            } else {
                0.0
            };
            if worst.is_none_or(|(_, _, s)| share > s) {
                worst = Some((j, w, share));
            }
        }
    }
    worst
}

/// Per window ([`windowed_variation`]) and joint, the total variation
/// `Σ_k |τ*_j(t_k) − τ*_j(t_(k−1))|` (N·m) of the exact inverse-dynamics
/// torque along the reference,
/// `τ* = M(q_d) q̈_d + V(q_d, q̇_d) q̇_d + G(q_d) + F(q̇_d)`, on the loop's
/// sample grid: what a controller that tracked perfectly would apply. With a
/// `faults.payload` on a chain plant, `τ*` is the loaded chain's from the
/// first sample `t_k ≥ at` (the plant's rule), so the step the payload
/// demands counts as ideal.
pub(crate) fn ideal_torque_variation(setup: &Setup) -> Result<[Vec<f64>; CHATTER_WINDOWS], Error> {
    struct Ideal<'a>(&'a sim::ScenarioSpec);
    impl sim::spec::BodyVisitor for Ideal<'_> {
        type Output = Result<Vec<f64>, robot_dynamics::DynamicsError>;
        fn visit<R>(self, body: &R) -> Self::Output
        where
            R: robot_dynamics::RigidBody + Clone + Send + 'static,
            R::Workspace: Send,
        {
            ideal_torque(self.0, body)
        }
    }
    let spec = setup.scenario().spec();
    let err = |e: robot_dynamics::DynamicsError| {
        Error::Invalid(format!("inverse dynamics along the reference: {e}"))
    };
    let mut tau = spec.plant.model.visit(Ideal(spec)).map_err(err)?;
    let n = setup.scenario().dof();
    let payload = spec.faults.as_ref().and_then(|f| f.payload);
    if let (Some(p), Some(chain)) = (payload, spec.plant.model.chain()) {
        let after = ideal_torque(spec, &p.loaded(chain)?).map_err(err)?;
        for (k, (row, new)) in tau
            .chunks_exact_mut(n)
            .zip(after.chunks_exact(n))
            .enumerate()
        {
            if k as f64 * spec.sample_time >= p.at {
                row.copy_from_slice(new);
            }
        }
    }
    Ok(windowed_variation(&tau, n))
}

/// `τ*` of `body` at every sample of `spec`'s reference, row-major.
fn ideal_torque<R: robot_dynamics::RigidBody>(
    spec: &sim::ScenarioSpec,
    body: &R,
) -> Result<Vec<f64>, robot_dynamics::DynamicsError> {
    let n = body.dof();
    let mut ws = robot_dynamics::DynamicsWorkspace::new(body);
    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let steps = (spec.duration / spec.sample_time).round() as usize;
    let mut tau = vec![0.0; n * (steps + 1)];
    for (k, row) in tau.chunks_exact_mut(n.max(1)).enumerate() {
        let t = k as f64 * spec.sample_time;
        spec.reference
            .trajectory()
            .sample_into(t, &mut q, &mut qd, &mut qdd);
        robot_dynamics::inverse_dynamics_into(
            body,
            &spec.plant.friction,
            &mut ws,
            &q,
            &qd,
            &qdd,
            row,
        )?;
    }
    Ok(tau)
}

/// One run's statistics: RMSE per joint, peak and RMS torque, clipped
/// samples per joint, and why it stopped (if it did).
fn evaluate(setup: &Setup, controller: &str) -> Result<ArmResult, Error> {
    let run = Experiment::new(setup.scenario()).run(controller, RunOptions::new())?;
    let tr = &run.trace;
    let n = tr.dof;
    let stats = |v: &Trace, j: usize| {
        let (peak, sq, k) = v
            .joint(&v.tau, j)
            .fold((0.0f64, 0.0, 0usize), |(p, s, k), x| {
                (p.max(x.abs()), s + x * x, k + 1)
            });
        (peak, (sq / k.max(1) as f64).sqrt())
    };
    let (rmse_q, tau_variation) = match &run.metrics {
        Some(m) => (m.rmse_q.clone(), m.tau_total_variation.clone()),
        None => (vec![f64::NAN; n], vec![f64::NAN; n]),
    };
    let prefix = setup.with_duration(PREFIX)?;
    let p = Experiment::new(prefix.scenario()).run(controller, RunOptions::new())?;
    let prefix_rmse_q = p.metrics.map_or(vec![f64::NAN; n], |m| m.rmse_q);
    Ok(ArmResult {
        controller: controller.to_owned(),
        failure: run.failure.as_ref().map(ToString::to_string),
        rmse_q,
        peak_tau: (0..n).map(|j| stats(tr, j).0).collect(),
        rms_tau: (0..n).map(|j| stats(tr, j).1).collect(),
        limit_hits: if run.saturated_samples.is_empty() {
            vec![0; n]
        } else {
            run.saturated_samples.clone()
        },
        tau_variation,
        tau_variation_windows: windowed_variation(&tr.tau, n).to_vec(),
        prefix_rmse_q,
    })
}

/// The input box of `x` on the arm of `base`: the ranges of the first
/// controller of the scenario whose input is `x` (the arm scenarios derive
/// every controller's box from the reference by the rule in their header, so
/// any controller with that input holds it); `None` when none has it.
pub(crate) fn input_box(base: &Setup, x: adaptive_control::InputVector) -> Option<Vec<[f64; 2]>> {
    base.scenario()
        .controllers
        .iter()
        .filter(|c| c.input.unwrap_or_default() == x)
        .find_map(|c| c.approximator.as_ref().map(|a| a.ranges().to_vec()))
}

/// The search axes of `controller` on an arm and its shipped point: the
/// nominal search's with the robust modifications (module docs). The NN
/// input is one of them when the scenario holds a box for every input
/// ([`input_box`]); otherwise it is left out, and `Some(k)` names its index
/// in the full point (with the shipped value there).
fn arm_axes(base: &Setup, controller: &str) -> (Vec<Axis>, Vec<f64>, Vec<f64>, Option<usize>) {
    let (axes, start) = base.free_parameters_for(controller, true);
    let boxes = crate::setup::INPUTS
        .iter()
        .all(|(x, _)| input_box(base, *x).is_some());
    let input = axes
        .iter()
        .position(|a| a.name == crate::setup::INPUT_AXIS)
        .filter(|_| !boxes);
    let (kept, kept_start): (Vec<Axis>, Vec<f64>) = axes
        .into_iter()
        .zip(start.iter().copied())
        .enumerate()
        .filter(|(k, _)| Some(*k) != input)
        .map(|(_, p)| p)
        .unzip();
    (kept, kept_start, start, input)
}

/// The arm scenario with `controller`'s searched values set. The full point
/// is the search's values, with the shipped input put back when the input is
/// not searched (`input`, [`arm_axes`]); the input box is the arm's for the
/// input the point names ([`input_box`]; the nominal search derives boxes for
/// the paper arm), and the shipped box when the input is not searched.
fn with_values(
    base: &Setup,
    controller: &str,
    values: &[f64],
    full_start: &[f64],
    input: Option<usize>,
) -> Result<Setup, Error> {
    let mut full = values.to_vec();
    if let Some(k) = input {
        full.insert(k, full_start[k]);
    }
    let shipped = base.scenario().controller(controller)?.clone();
    base.with_free_parameters_for(controller, &full, true)?
        .edited(|s| {
            if let Some(c) = s.controllers.iter_mut().find(|c| c.name == controller) {
                let ranges = match input {
                    Some(_) => {
                        c.input = shipped.input;
                        shipped.approximator.as_ref().map(|a| a.ranges().to_vec())
                    }
                    None => input_box(base, c.input.unwrap_or_default()),
                };
                if let (Some(a), Some(r)) = (&mut c.approximator, ranges) {
                    *a.ranges_mut() = r;
                }
            }
        })
}

/// Runs one candidate: feasible when the run completes without clipping
/// and its torque stays within `bound` ([`chatter_bound`]).
fn candidate(
    setup: Result<Setup, Error>,
    controller: &str,
    values: Vec<f64>,
    bound: &ChatterBound,
    checks: &RobustChecks<'_>,
) -> ArmCandidate {
    let mut c = nominal_candidate(setup.as_ref(), controller, values, bound);
    if c.failure.is_none()
        && let Ok(setup) = &setup
    {
        c.failure = checks.failure(setup, controller);
    }
    c
}

/// The perturbed runs a feasible candidate must also pass
/// ([`ROBUST_CHECKS`], judged as `arms_robust` judges them), with their
/// bounds, on one arm.
pub(crate) struct RobustChecks<'a> {
    set: &'a crate::arms_robust::ArmSet,
    runs: Vec<(Perturbation, ChatterBound, Vec<Vec<f64>>)>,
}

impl<'a> RobustChecks<'a> {
    /// The checks of [`ROBUST_CHECKS`] on the arm of `base`, with the
    /// payload data of `set`.
    pub(crate) fn new(base: &Setup, set: &'a crate::arms_robust::ArmSet) -> Result<Self, Error> {
        let mut runs = Vec::new();
        for p in ROBUST_CHECKS {
            let ideal = ideal_torque_variation(&p.apply(base, set)?)?.to_vec();
            runs.push((p, chatter_bound(&ideal), ideal));
        }
        Ok(Self { set, runs })
    }

    /// Why `controller` of `setup` fails a check, if it does (the first
    /// failing check, named).
    fn failure(&self, setup: &Setup, controller: &str) -> Option<String> {
        self.runs.iter().find_map(|(p, bound, ideal)| {
            let label = p.label(self.set);
            match p.apply(setup, self.set) {
                Err(e) => Some(format!("{label}: {e}")),
                Ok(s) => crate::arms_robust::outcome(&s, controller, bound, ideal, true)
                    .failure
                    .map(|f| format!("{label}: {f}")),
            }
        })
    }
}

/// A candidate judged on the nominal run alone.
fn nominal_candidate(
    setup: Result<&Setup, &Error>,
    controller: &str,
    values: Vec<f64>,
    bound: &ChatterBound,
) -> ArmCandidate {
    let run = setup
        .map_err(|e| Error::Invalid(e.to_string()))
        .and_then(|s| {
            Experiment::new(s.scenario())
                .run(controller, RunOptions::new())
                .map_err(Error::from)
        });
    match run {
        Err(e) => ArmCandidate {
            values,
            rmse_q: None,
            saturated: 0,
            tau_variation: None,
            tau_variation_windows: None,
            failure: Some(e.to_string()),
        },
        Ok(run) => {
            let saturated: usize = run.saturated_samples.iter().sum();
            let rmse_q = run.metrics.as_ref().map(|m| m.rmse_q.clone());
            let tau_variation = run.metrics.as_ref().map(|m| m.tau_total_variation.clone());
            let (windows, span) = chatter_windows(&run.trace);
            // The first joint beyond a bound: the whole run's, then window
            // by window.
            let whole = tau_variation.as_ref().and_then(|tv| {
                beyond(tv, &bound.whole).map(|(j, v, max)| {
                    format!(
                        "the torque of joint {} varies by {v:.4} N·m in all, above the bound {max:.4}",
                        j + 1
                    )
                })
            });
            let chatter = whole.or_else(|| window_chatter(&windows, bound, span));
            let failure = if let Some(f) = &run.failure {
                Some(f.to_string())
            } else if saturated > 0 {
                Some(format!("the torque limit clipped {saturated} samples"))
            } else if rmse_q
                .as_ref()
                .is_none_or(|r| r.iter().any(|v| !v.is_finite()))
            {
                Some("no finite RMSE".to_owned())
            } else {
                chatter
            };
            ArmCandidate {
                values,
                rmse_q,
                saturated,
                tau_variation,
                tau_variation_windows: Some(windows.to_vec()),
                failure,
            }
        }
    }
}

/// The torque variation of `trace` per window ([`windowed_variation`])
/// and a window's length (s).
pub(crate) fn chatter_windows(trace: &Trace) -> ([Vec<f64>; CHATTER_WINDOWS], f64) {
    let span = trace.t.last().copied().unwrap_or(0.0) / CHATTER_WINDOWS as f64;
    (windowed_variation(&trace.tau, trace.dof), span)
}

/// The first joint and window (in window order) whose torque variation
/// `windows` exceeds the window's bound (NaN on either side too), described;
/// `span` is a window's length (s).
pub(crate) fn window_chatter(
    windows: &[Vec<f64>],
    bound: &ChatterBound,
    span: f64,
) -> Option<String> {
    windows
        .iter()
        .zip(&bound.windows)
        .enumerate()
        .find_map(|(w, (tv, max))| {
            beyond(tv, max).map(|(j, v, max)| {
                format!(
                    "the torque of joint {} varies by {v:.4} N·m in window {} \
                     ({:.2}–{:.2} s), above the bound {max:.4}",
                    j + 1,
                    w + 1,
                    w as f64 * span,
                    (w + 1) as f64 * span
                )
            })
        })
}

/// The first joint whose `tv` is not below or at `max` (NaN on either side
/// too): the joint, its variation and the bound.
fn beyond(tv: &[f64], max: &[f64]) -> Option<(usize, f64, f64)> {
    tv.iter().zip(max).enumerate().find_map(|(j, (&v, &m))| {
        (!matches!(v.partial_cmp(&m), Some(Ordering::Less | Ordering::Equal))).then_some((j, v, m))
    })
}

/// The joint with the largest ratio of a run's torque variation to the ideal
/// torque's, and the ratio (`None` when the lengths differ or are zero).
pub(crate) fn worst_ratio(tv: &[f64], ideal: &[f64]) -> Option<(usize, f64)> {
    if tv.len() != ideal.len() {
        return None;
    }
    tv.iter()
        .zip(ideal)
        .map(|(v, i)| v / i)
        .enumerate()
        .max_by(|x, y| x.1.total_cmp(&y.1))
}

/// [`worst_ratio`] over the windows after the first (those the chatter bound
/// applies to one by one): window, joint and ratio (`None` when either side
/// is missing or they do not match).
pub(crate) fn worst_later_window(
    tv: &[Vec<f64>],
    ideal: &[Vec<f64>],
) -> Option<(usize, usize, f64)> {
    if tv.len() != ideal.len()
        || tv.len() < 2
        || tv.iter().zip(ideal).any(|(a, b)| a.len() != b.len())
    {
        return None;
    }
    tv.iter()
        .zip(ideal)
        .enumerate()
        .skip(1)
        .filter_map(|(w, (v, i))| worst_ratio(v, i).map(|(j, r)| (w, j, r)))
        .max_by(|x, y| x.2.total_cmp(&y.2))
}

/// The ratio of [`worst_later_window`] alone.
pub(crate) fn later_window_ratio(tv: &[Vec<f64>], ideal: &[Vec<f64>]) -> Option<f64> {
    worst_later_window(tv, ideal).map(|(_, _, r)| r)
}

/// The chatter bound (N·m per joint), from the ideal torque's variation per
/// window ([`ideal_torque_variation`]): [`CHATTER_FACTOR`] times the ideal
/// torque's total variation over the whole run and, in every window after
/// the first, over that window. The first window holds the start-up, where
/// every controller (PD too: 16–24 times the ideal variation there on both
/// arms) raises its torque from `τ(0)` to carry the arm; it is bounded by the
/// whole-run term only.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ChatterBound {
    /// The whole run's bound per joint.
    pub(crate) whole: Vec<f64>,
    /// Per window, the window's bound per joint (infinite in the first).
    pub(crate) windows: Vec<Vec<f64>>,
}

/// The [`ChatterBound`] of an ideal torque variation per window.
pub(crate) fn chatter_bound(ideal: &[Vec<f64>]) -> ChatterBound {
    let scaled = |w: &[f64]| w.iter().map(|v| CHATTER_FACTOR * v).collect::<Vec<f64>>();
    ChatterBound {
        whole: scaled(&whole_run(ideal)),
        windows: ideal
            .iter()
            .enumerate()
            .map(|(w, v)| {
                if w == 0 {
                    vec![f64::INFINITY; v.len()]
                } else {
                    scaled(v)
                }
            })
            .collect(),
    }
}

/// The sum of the windows' variations per joint (the whole run's).
pub(crate) fn whole_run(windows: &[Vec<f64>]) -> Vec<f64> {
    let n = windows.first().map_or(0, Vec::len);
    (0..n).map(|j| windows.iter().map(|w| w[j]).sum()).collect()
}

/// The axes of the local stage around `at` (the values of a feasible
/// candidate, in the order of `axes`), each within its own range: a
/// continuous axis `[at · ρ⁻¹, at · ρ]` with `ρ = (hi / lo)^LOCAL_SPAN`; an
/// integer axis `at ± max(1, round(LOCAL_SPAN · (hi − lo)))`; a categorical
/// axis (the NN input, the kind of robust term or leakage) held at `at`'s
/// choice, so that the local stage refines one structure and does not
/// re-search the global stage's categories.
pub(crate) fn local_axes(axes: &[Axis], at: &[f64]) -> Vec<Axis> {
    axes.iter()
        .zip(at)
        .map(|(a, &v)| {
            let (lo, hi) = if !a.choices.is_empty() {
                (v, v)
            } else if a.integer {
                let step = (LOCAL_SPAN * (a.hi - a.lo)).round().max(1.0);
                ((v - step).max(a.lo), (v + step).min(a.hi))
            } else {
                let rho = (a.hi / a.lo).powf(LOCAL_SPAN);
                ((v / rho).max(a.lo), (v * rho).min(a.hi))
            };
            Axis {
                name: a.name.clone(),
                lo,
                hi,
                integer: a.integer,
                choices: Vec::new(),
            }
        })
        .collect()
}

/// The local stage's `n` points: the design of [`local_axes`] around `at`
/// (`tune::design`, the same Halton sequence), without its first point,
/// `at` itself, which the global stage evaluated.
pub(crate) fn local_design(axes: &[Axis], at: &[f64], n: usize) -> Vec<Vec<f64>> {
    tune::design(&local_axes(axes, at), at, n + 1)
        .into_iter()
        .skip(1)
        .collect()
}

/// The index of the lowest objective (the earliest wins a tie; `0` when
/// every candidate is infeasible).
pub(crate) fn best(candidates: &[ArmCandidate]) -> usize {
    let mut best = 0;
    for (k, c) in candidates.iter().enumerate() {
        if c.objective() < candidates[best].objective() {
            best = k;
        }
    }
    best
}

/// Redraws the figures from the committed tuned scenarios (no search).
pub(crate) fn figures_only(root: &Path) -> Result<bool, Error> {
    for (arm, label) in ARMS {
        let tuned = Setup::load_file(&root.join(tuned_scenario(arm)))?;
        draw(root, arm, label, &tuned)?;
    }
    println!("redrew {FIGURES}/");
    Ok(true)
}

/// What [`search`] found on one arm.
pub(crate) struct Searched {
    /// [`ideal_torque_variation`] of the arm scenario.
    pub(crate) ideal_windows: [Vec<f64>; CHATTER_WINDOWS],
    /// The arm scenario with every scheme's chosen candidate (a scheme
    /// without a feasible candidate keeps its values).
    pub(crate) tuned: Setup,
    /// One search per scheme of [`paper::SCHEMES`].
    pub(crate) searches: Vec<ArmSearch>,
}

/// The two-stage search of every scheme on the arm scenario `base` (module
/// docs), with the perturbed checks' payload data from `set`; prints one
/// line per scheme, labelled `label`.
pub(crate) fn search(
    base: &Setup,
    set: &crate::arms_robust::ArmSet,
    label: &str,
    budget: usize,
    local: usize,
) -> Result<Searched, Error> {
    let ideal_windows = ideal_torque_variation(base)?;
    let checks = RobustChecks::new(base, set)?;
    let bound = chatter_bound(&ideal_windows);
    let ideal = whole_run(&ideal_windows);
    println!(
        "{label}: total variation of the ideal torque {} (per window: {})",
        crate::format::joined(&ideal, "/", |v| format!("{v:.3}")),
        ideal_windows
            .iter()
            .map(|w| crate::format::joined(w, "/", |v| format!("{v:.3}")))
            .collect::<Vec<_>>()
            .join("; ")
    );
    let mut tuned = base.clone();
    let mut searches = Vec::new();
    for (name, scheme) in paper::SCHEMES {
        let (axes, start, full_start, input) = arm_axes(base, name);
        let run = |points: Vec<Vec<f64>>| -> Vec<ArmCandidate> {
            points
                .into_par_iter()
                .map(|values| {
                    let s = with_values(base, name, &values, &full_start, input);
                    candidate(s, name, values, &bound, &checks)
                })
                .collect()
        };
        let mut candidates = run(tune::design(&axes, &start, budget));
        let global = candidates.len();
        let centre = Some(best(&candidates)).filter(|&k| candidates[k].failure.is_none());
        if let Some(k) = centre {
            let points = local_design(&axes, &candidates[k].values, local);
            candidates.extend(run(points));
        }
        let best = best(&candidates);
        let c = &candidates[best];
        println!(
            "{label} {scheme}: candidate {best} of {} ({}), Σ RMSE {:.5}{}",
            candidates.len(),
            centre.map_or("no local stage".to_owned(), |k| format!(
                "the local stage around candidate {k}"
            )),
            c.objective(),
            c.failure
                .as_ref()
                .map_or(String::new(), |f| format!(" (none feasible: {f})"))
        );
        if c.failure.is_none() {
            let values = c.values.clone();
            tuned = tuned.edited(|s| {
                let from = with_values(base, name, &values, &full_start, input)
                    .expect("a feasible candidate's scenario builds");
                let spec = from.scenario().controller(name).ok().cloned();
                if let (Some(spec), Some(slot)) =
                    (spec, s.controllers.iter_mut().find(|c| c.name == *name))
                {
                    *slot = spec;
                }
            })?;
        }
        searches.push(ArmSearch {
            controller: (*name).to_owned(),
            axes,
            candidates,
            global,
            local_centre: centre,
            best,
        });
    }
    Ok(Searched {
        ideal_windows,
        tuned,
        searches,
    })
}

/// What the search minimises and what makes a candidate infeasible, for
/// the record (the perturbed runs labelled with `set`'s payload).
fn objective(set: &crate::arms_robust::ArmSet) -> String {
    format!(
        "Σ_j RMSE(q_j) over the 10 s run (rad); infeasible when the run fails, when the \
         torque limit (the URDF's effort limits) clips any sample, or when, in any of \
         {CHATTER_WINDOWS} equal windows of the run, the total variation of any joint's \
         torque exceeds {CHATTER_FACTOR} times that of the exact inverse-dynamics torque \
         along the reference in the same window; and infeasible when it fails any of \
         the perturbed runs {} (judged as `cargo xtask arms-robustness` judges them)",
        ROBUST_CHECKS
            .iter()
            .map(|p| format!("`{}`", p.label(set).replace(" (± per joint)", "")))
            .collect::<Vec<_>>()
            .join(", ")
    )
}

/// Runs `controllers` on the tuned scenario, prints one line each
/// (labelled `label`) and records them with the search.
fn record_arm(
    arm: &str,
    label: &str,
    tuned: &Setup,
    ideal_windows: &[Vec<f64>],
    searches: Vec<ArmSearch>,
    controllers: &[&str],
) -> Result<ArmRecord, Error> {
    let results = controllers
        .par_iter()
        .map(|c| evaluate(tuned, c))
        .collect::<Result<Vec<_>, _>>()?;
    for r in &results {
        println!(
            "{label} {:<16} Σ RMSE {:.5}  TV τ {}  peak |τ| {}  limit hits {}{}",
            r.controller,
            r.rmse_q.iter().sum::<f64>(),
            crate::format::joined(&r.tau_variation, "/", |v| format!("{v:.1}")),
            crate::format::joined(&r.peak_tau, "/", |v| format!("{v:.1}")),
            r.limit_hits.iter().sum::<usize>(),
            r.failure
                .as_ref()
                .map_or(String::new(), |f| format!("  FAILED: {f}"))
        );
    }
    let torque_limit = tuned
        .scenario()
        .faults
        .as_ref()
        .and_then(|f| f.torque_limit.clone())
        .unwrap_or_default();
    Ok(ArmRecord {
        arm: arm.to_owned(),
        label: label.to_owned(),
        dof: tuned.scenario().dof(),
        torque_limit,
        ideal_tau_variation: whole_run(ideal_windows),
        ideal_tau_variation_windows: ideal_windows.to_vec(),
        searches,
        results,
    })
}

/// Writes the tuned scenario to `path`: `header`, then only the schemes'
/// values that differ from `base`; it must load back to `tuned`'s
/// controllers.
fn write_tuned(path: &Path, header: &str, base: &Setup, tuned: &Setup) -> Result<(), Error> {
    let names: Vec<&str> = paper::SCHEMES.iter().map(|(n, _)| *n).collect();
    let text = crate::tune_robust::scenario_text(header, base, tuned, &names)?;
    files::write(path, &text)?;
    let back = Setup::load_file(path)?;
    if back.scenario().controllers != tuned.scenario().controllers {
        return Err(Error::Invalid(format!(
            "the written {} does not load back to the tuned controllers",
            path.display()
        )));
    }
    Ok(())
}

/// Searches, runs and records every arm; writes nothing when `dry_run`.
pub(crate) fn arms(root: &Path, budget: usize, local: usize, dry_run: bool) -> Result<bool, Error> {
    let mut record = ArmsRecord {
        budget,
        local_budget: local,
        objective: objective(&crate::arms_robust::SETS[0]),
        arms: Vec::new(),
    };
    let mut figures = Vec::new();
    for (arm, label) in ARMS {
        let base = Setup::load_file(&root.join(scenario(arm)))?;
        let Searched {
            ideal_windows,
            tuned,
            searches,
        } = search(
            &base,
            crate::arms_robust::set_of(arm)?,
            label,
            budget,
            local,
        )?;
        record.arms.push(record_arm(
            arm,
            label,
            &tuned,
            &ideal_windows,
            searches,
            &CONTROLLERS,
        )?);
        if !dry_run {
            let header = format!(
                "# The {label} scenario with the controllers tuned on it: written by\n\
                 # `cargo xtask arms` (the search, its objective and every candidate are in\n\
                 # {RECORD} and the `arms` module docs). Each controller block holds only the\n\
                 # values that differ from {arm}.toml; rerun the command to retune.\n\n\
                 extends = \"{arm}.toml\"\n\
                 description = \"{label}: controllers tuned on this arm by `cargo xtask arms`\"\n"
            );
            write_tuned(&root.join(tuned_scenario(arm)), &header, &base, &tuned)?;
        }
        figures.push((arm, label, tuned));
    }
    if dry_run {
        println!("--dry-run: nothing written");
        return Ok(true);
    }
    for (arm, label, setup) in &figures {
        draw(root, arm, label, setup)?;
    }
    files::write_json(&root.join(RECORD), &record)?;
    println!(
        "wrote {RECORD}, {FIGURES}/ and the tuned scenarios; `cargo xtask reproduce-paper` \
         reports them"
    );
    Ok(true)
}

/// The files `cargo xtask arms --scenario FILE` reads and writes, named
/// once: `FILE` and, next to it, `STEM-tuned.toml` and `STEM-tuned.json`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct TunedFiles {
    /// `FILE`'s stem (the record's arm).
    stem: String,
    /// `FILE`'s name (what the tuned scenario extends).
    name: String,
    /// The tuned scenario.
    toml: PathBuf,
    /// The record's file name.
    json_name: String,
    /// The record.
    json: PathBuf,
}

impl TunedFiles {
    /// The names for `file`; an error when its name is not UTF-8 or has no
    /// stem.
    pub(crate) fn of(file: &Path) -> Result<Self, Error> {
        let text = |s: Option<&std::ffi::OsStr>| {
            s.and_then(|s| s.to_str())
                .filter(|s| !s.is_empty())
                .map(str::to_owned)
        };
        let (Some(stem), Some(name)) = (text(file.file_stem()), text(file.file_name())) else {
            return Err(Error::Invalid(format!(
                "--scenario {}: the file name has no UTF-8 stem to name the tuned files after",
                file.display()
            )));
        };
        let dir = file.parent().unwrap_or(Path::new(""));
        let json_name = format!("{stem}-tuned.json");
        Ok(Self {
            toml: dir.join(format!("{stem}-tuned.toml")),
            json: dir.join(&json_name),
            json_name,
            stem,
            name,
        })
    }
}

/// The search of [`search`] on a scenario of one's own (an arm scenario as
/// `sim init` writes it: a chain or URDF plant and the four schemes by
/// name), with the payload checks at `set`'s payload
/// ([`crate::arms_robust::ArmSet::given`]). Writes, unless `dry_run`, the
/// [`TunedFiles`]: `STEM-tuned.toml` (extends `file` with the tuned values)
/// and `STEM-tuned.json` (the record: every candidate, and every controller
/// of the scenario on the tuned values) next to `file`, refusing to replace
/// either unless `force`.
pub(crate) fn arms_scenario(
    file: &Path,
    set: crate::arms_robust::ArmSet,
    budget: usize,
    local: usize,
    dry_run: bool,
    force: bool,
) -> Result<bool, Error> {
    let out = TunedFiles::of(file)?;
    if !dry_run && !force {
        for p in [&out.toml, &out.json] {
            if p.exists() {
                return Err(Error::Invalid(format!(
                    "{} exists; pass --force to replace it",
                    p.display()
                )));
            }
        }
    }
    let base = Setup::load_file(file)?;
    let scenario = base.scenario();
    if scenario.spec().plant.model.chain().is_none() {
        return Err(Error::Invalid(format!(
            "{}: plant.model is not a chain or a URDF arm; the search's payload checks need one",
            file.display()
        )));
    }
    for (name, _) in paper::SCHEMES {
        let neural = scenario
            .controller(name)
            .ok()
            .is_some_and(|c| c.approximator.is_some());
        if !neural {
            return Err(Error::Invalid(format!(
                "{}: no neural controller named `{name}`; the search tunes `rbf`, `cmac`, \
                 `rcmac` and `tfcmac` (as `sim init` writes them)",
                file.display()
            )));
        }
    }
    let label = file.display().to_string();
    let names: Vec<&str> = scenario
        .controllers
        .iter()
        .map(|c| c.name.as_str())
        .collect();
    let Searched {
        ideal_windows,
        tuned,
        searches,
    } = search(&base, &set, &label, budget, local)?;
    let arm = record_arm(&out.stem, &label, &tuned, &ideal_windows, searches, &names)?;
    if dry_run {
        println!("--dry-run: nothing written");
        return Ok(true);
    }
    let TunedFiles {
        stem,
        name,
        toml,
        json_name,
        json,
    } = &out;
    let header = format!(
        "# {name} with the controllers tuned on it: written by `cargo xtask arms\n\
         # --scenario {name} --payload {} --tool-point {}` (budget {budget} + {local}).\n\
         # The search, its objective and every candidate are in {json_name}, and\n\
         # the `arms` module docs of xtask. Each controller block holds only the values\n\
         # that differ from {name}; rerun the command (with --force) to retune.\n\n\
         extends = \"{name}\"\n\
         description = \"{stem}: controllers tuned on this arm by `cargo xtask arms --scenario`\"\n",
        set.rated_payload,
        crate::format::joined(&set.tool_point, ",", |v| format!("{v}")),
    );
    write_tuned(toml, &header, &base, &tuned)?;
    let record = ArmsRecord {
        budget,
        local_budget: local,
        objective: objective(&set),
        arms: vec![arm],
    };
    files::write_json(json, &record)?;
    println!(
        "wrote {} and {}; run `cargo run -p sim-cli -- compare {}`",
        toml.display(),
        json.display(),
        toml.display()
    );
    Ok(true)
}

/// The figure files of `arm`: tracking error, then torque.
pub(crate) fn figure_files(arm: &str) -> [String; 2] {
    [
        format!("{FIGURES}/{arm}-errors.svg"),
        format!("{FIGURES}/{arm}-torques.svg"),
    ]
}

/// Draws the tracking-error and torque figures of every controller on
/// `setup` (rerunning the 10 s runs: the record holds no traces).
fn draw(root: &Path, arm: &str, label: &str, setup: &Setup) -> Result<(), Error> {
    let runs: Vec<(String, Trace)> = CONTROLLERS
        .par_iter()
        .map(|c| {
            Experiment::new(setup.scenario())
                .run(c, RunOptions::new())
                .map(|r| (label_of(c), r.trace))
                .map_err(Error::from)
        })
        .collect::<Result<_, _>>()?;
    let runs: Vec<(String, Trace)> = runs
        .into_iter()
        .map(|(l, t)| (l, every(&t, FIGURE_STRIDE)))
        .collect();
    let labelled: Vec<Labelled<'_>> = runs.iter().map(|(l, t)| Labelled::new(l, t)).collect();
    let [errors, torques] = figure_files(arm);
    plot::error_comparison_figure(
        &labelled,
        &format!("{label}: tracking error per joint"),
        &root.join(errors),
    )?;
    plot::torque_figure(
        &labelled,
        &format!("{label}: joint torques"),
        &root.join(torques),
    )?;
    Ok(())
}

/// Every how many samples the figures draw (100 Hz of the 1 kHz loop: six
/// controllers on seven joints at every sample make files of megabytes).
pub(crate) const FIGURE_STRIDE: usize = 10;

/// Every `k`-th sample of `tr`, from the first.
fn every(tr: &Trace, k: usize) -> Trace {
    crate::setup::samples(tr, (0..tr.t.len()).step_by(k.max(1)))
}

/// The report's label of a controller of an arm scenario.
pub(crate) fn label_of(controller: &str) -> String {
    paper::label(controller).to_owned()
}

/// A rerun prefix: arm, controller, RMSE per joint or why the run failed.
pub(crate) type Rerun = (String, String, Result<Vec<f64>, String>);

/// The regression guard of the record: every recorded controller's prefix
/// RMSE must be rerun (`runs`: arm, controller, RMSE per joint or why the
/// run failed) and agree within `check::DEFAULT_REL_TOL` (plus
/// `DEFAULT_ABS_TOL`) on every joint.
pub(crate) fn regression(record: &ArmsRecord, runs: &[Rerun]) -> Vec<Failure> {
    let mut failures = Vec::new();
    for a in &record.arms {
        for r in &a.results {
            let stale = |detail: String| Failure::ArmsStale {
                arm: a.arm.clone(),
                controller: r.controller.clone(),
                detail,
            };
            let rerun = runs
                .iter()
                .find(|(arm, c, _)| *arm == a.arm && *c == r.controller);
            match rerun {
                None => failures.push(stale("not rerun".to_owned())),
                Some((_, _, Err(e))) => failures.push(stale(format!("the prefix run failed: {e}"))),
                Some((_, _, Ok(now))) => {
                    if now.len() != r.prefix_rmse_q.len() {
                        failures.push(stale(format!(
                            "{} joints now, {} recorded",
                            now.len(),
                            r.prefix_rmse_q.len()
                        )));
                        continue;
                    }
                    for (j, (n, e)) in now.iter().zip(&r.prefix_rmse_q).enumerate() {
                        if !crate::check::agrees(*n, *e) {
                            failures.push(stale(format!(
                                "RMSE of q{} over the first {PREFIX} s is {n:e}, recorded {e:e}",
                                j + 1
                            )));
                        }
                    }
                }
            }
        }
    }
    failures
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arms_robust::ArmSet;
    use approx::assert_relative_eq;

    /// A scratch directory of its own per test (removed first).
    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("xtask-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    /// The options of `--scenario` are parsed: the mass finite and above 0,
    /// three finite coordinates; each error names its option.
    #[test]
    fn a_payload_must_be_a_positive_mass_at_three_finite_coordinates() {
        let given = ArmSet::given(3.0, &[0.0, 0.0, 0.2]).unwrap();
        assert_eq!(
            (given.rated_payload, given.tool_point),
            (3.0, [0.0, 0.0, 0.2])
        );
        for mass in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let e = ArmSet::given(mass, &[0.0; 3]).unwrap_err().to_string();
            assert!(e.starts_with("--payload "), "{e}");
        }
        let e = ArmSet::given(3.0, &[0.0, 1.0]).unwrap_err().to_string();
        assert!(
            e.contains("--tool-point") && e.contains("got 2 values"),
            "{e}"
        );
        let e = ArmSet::given(3.0, &[0.0, f64::NAN, 0.0])
            .unwrap_err()
            .to_string();
        assert!(e.contains("--tool-point: coordinate 1 is NaN"), "{e}");
    }

    /// `--scenario` on an arm scenario of one's own (`sim init`'s UR5, its
    /// networks with a boundary layer and RBF's consequent rate lowered to
    /// 3, so that the search finds feasible candidates better than the
    /// file's in a few runs): it writes the tuned scenario, which extends the
    /// file and holds each scheme's chosen candidate, and the record of one
    /// arm with the four searches; it refuses to replace them without
    /// `force`, and refuses a scenario without the four schemes or without a
    /// chain plant, naming what is missing.
    #[test]
    fn a_scenario_of_ones_own_is_searched_written_and_not_replaced_unasked() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let dir = scratch("arms-scenario");
        let file = dir.join("my_arm.toml");
        let arm = sim::spec::arm::ArmScenario::from_urdf_file(
            &root.join("crates/robot-dynamics/robots/ur5.urdf"),
            robot_dynamics::UrdfOptions::default(),
        )
        .unwrap();
        let start = arm
            .scenario()
            .edit(|s| {
                for c in s
                    .controllers
                    .iter_mut()
                    .filter(|c| c.approximator.is_some())
                {
                    c.options.robust = adaptive_control::RobustTerm::BoundaryLayer { phi: 0.1 };
                    if c.name == "rbf" {
                        c.rates.as_mut().unwrap().consequents = 3.0;
                    }
                }
            })
            .unwrap();
        std::fs::write(&file, start.spec().to_toml_string().unwrap()).unwrap();
        let payload = ArmSet::given(5.0, &[0.0, 0.1323, 0.0]).unwrap();
        assert!(arms_scenario(&file, payload, 1, 8, false, false).unwrap());

        let out = TunedFiles::of(&file).unwrap();
        let (toml_path, json_path) = (out.toml, out.json);
        assert_eq!(toml_path, dir.join("my_arm-tuned.toml"));
        let written = files::read(&toml_path).unwrap();
        assert!(
            written.contains("\nextends = \"my_arm.toml\"\n"),
            "{written}"
        );
        let record: ArmsRecord = serde_json::from_str(&files::read(&json_path).unwrap()).unwrap();
        assert_eq!((record.budget, record.local_budget), (1, 8));
        assert!(
            record.objective.contains("2.5 kg payload"),
            "{}",
            record.objective
        );
        let [arm_record] = record.arms.as_slice() else {
            panic!("one arm: {:?}", record.arms.len())
        };
        assert_eq!(arm_record.arm, "my_arm");
        let schemes: Vec<&str> = arm_record
            .searches
            .iter()
            .map(|s| s.controller.as_str())
            .collect();
        assert_eq!(schemes, ["rbf", "cmac", "rcmac", "tfcmac"]);
        assert_eq!(arm_record.results.len(), 6, "every controller of the file");
        // The tuned file holds each scheme's chosen candidate (or the file's
        // own values when none was feasible).
        let base = Setup::load_file(&file).unwrap();
        let tuned = Setup::load_file(&toml_path).unwrap();
        assert_eq!(
            tuned.scenario().spec().plant,
            base.scenario().spec().plant,
            "extends the file"
        );
        let rbf = &arm_record.searches[0];
        assert!(
            rbf.best > 0 && rbf.candidates[rbf.best].failure.is_none(),
            "the search chose a feasible candidate other than the file's: {}",
            rbf.best
        );
        for s in &arm_record.searches {
            let (_, _, full_start, input) = arm_axes(&base, &s.controller);
            let chosen = &s.candidates[s.best];
            let expect = if chosen.failure.is_none() {
                with_values(&base, &s.controller, &chosen.values, &full_start, input).unwrap()
            } else {
                base.clone()
            };
            assert_eq!(
                tuned.scenario().controller(&s.controller).unwrap(),
                expect.scenario().controller(&s.controller).unwrap(),
                "{}",
                s.controller
            );
        }

        let before = files::read(&toml_path).unwrap();
        let e = arms_scenario(&file, payload, 1, 8, false, false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("my_arm-tuned.toml exists; pass --force"), "{e}");
        assert_eq!(files::read(&toml_path).unwrap(), before, "kept");

        let without = dir.join("no_rcmac.toml");
        std::fs::write(
            &without,
            files::read(&file)
                .unwrap()
                .replace("name = \"rcmac\"", "name = \"rcmac2\""),
        )
        .unwrap();
        let e = arms_scenario(&without, payload, 1, 0, true, false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("no neural controller named `rcmac`"), "{e}");
        let e = arms_scenario(&files::scenario_path(&root), payload, 1, 0, true, false)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("plant.model is not a chain or a URDF arm"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    fn cand(rmse: Option<Vec<f64>>, failure: Option<&str>) -> ArmCandidate {
        ArmCandidate {
            values: vec![],
            rmse_q: rmse,
            saturated: 0,
            tau_variation: None,
            tau_variation_windows: None,
            failure: failure.map(str::to_owned),
        }
    }

    #[test]
    fn the_local_box_spans_a_quarter_of_each_range_and_holds_the_categories() {
        let axes = vec![
            Axis::log("rates.eta1", 0.1, 1e3),
            Axis::int("approximator.layers", 2, 8),
            Axis::int("approximator.centres", 4, 64),
            Axis::categorical("input", &["reference", "state"]),
        ];
        // Inside the ranges: ρ = (1e4)^(1/8) = 10^0.5 each side.
        let local = local_axes(&axes, &[10.0, 5.0, 30.0, 1.0]);
        let rho = 10f64.sqrt();
        assert_relative_eq!(local[0].lo, 10.0 / rho, max_relative = 1e-12);
        assert_relative_eq!(local[0].hi, 10.0 * rho, max_relative = 1e-12);
        assert_eq!((local[1].lo, local[1].hi), (4.0, 6.0)); // step max(1, round(0.75))
        assert_eq!((local[2].lo, local[2].hi), (22.0, 38.0)); // step round(7.5) = 8
        assert_eq!((local[3].lo, local[3].hi), (1.0, 1.0));
        assert!(
            local[3].choices.is_empty(),
            "a held category offers no other choice"
        );
        // At the ends the box is cut at the range.
        let edge = local_axes(&axes, &[1e3, 2.0, 64.0, 0.0]);
        assert_eq!((edge[0].hi, edge[1].lo, edge[2].hi), (1e3, 2.0, 64.0));
        assert_relative_eq!(edge[0].lo, 1e3 / rho, max_relative = 1e-12);
        // The design: n points, none the centre, every value in its box, the
        // category never changed.
        let at = [10.0, 5.0, 30.0, 1.0];
        let points = local_design(&axes, &at, 20);
        assert_eq!(points.len(), 20);
        for p in &points {
            assert_ne!(p.as_slice(), at.as_slice());
            for (v, a) in p.iter().zip(&local) {
                assert!(
                    (a.lo..=a.hi).contains(v),
                    "{} = {v} outside [{}, {}]",
                    a.name,
                    a.lo,
                    a.hi
                );
            }
            assert_eq!(p[3].to_bits(), 1f64.to_bits(), "the category held");
        }
    }

    /// Why a search of the record is not the two-stage search the module
    /// docs specify, if it is not.
    fn stage_error(s: &ArmSearch, local_budget: usize) -> Option<String> {
        let global = s.candidates.get(..s.global)?;
        let g_best = best(global);
        let feasible = global[g_best].failure.is_none();
        match s.local_centre {
            None if feasible => Some("a feasible global stage without a local one".into()),
            None => {
                (s.candidates.len() != s.global).then(|| "local candidates without a centre".into())
            }
            Some(k) if k != g_best || !feasible => Some(format!(
                "centre {k}, but the global stage's best is {g_best}"
            )),
            Some(k) => {
                if s.candidates.len() - s.global != local_budget {
                    return Some(format!(
                        "{} local candidates",
                        s.candidates.len() - s.global
                    ));
                }
                let expected = local_design(&s.axes, &global[k].values, local_budget);
                let got: Vec<&Vec<f64>> =
                    s.candidates[s.global..].iter().map(|c| &c.values).collect();
                (got.iter().zip(&expected).any(|(a, b)| *a != b))
                    .then(|| "local candidates other than the local design".into())
                    .or_else(|| {
                        (s.best != best(&s.candidates))
                            .then(|| format!("best {} is not the lowest of both stages", s.best))
                    })
            }
        }
    }

    #[test]
    fn the_committed_searches_are_a_global_then_a_local_stage() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let record: ArmsRecord =
            serde_json::from_str(&std::fs::read_to_string(root.join(RECORD)).unwrap()).unwrap();
        assert_eq!(record.budget, DEFAULT_BUDGET);
        assert_eq!(record.local_budget, DEFAULT_LOCAL_BUDGET);
        for a in &record.arms {
            for s in &a.searches {
                assert_eq!(s.global, record.budget, "{} {}", a.arm, s.controller);
                let e = stage_error(s, record.local_budget);
                assert!(e.is_none(), "{} {}: {e:?}", a.arm, s.controller);
            }
        }
        // The check fails on a search whose local stage is not the design
        // around the global best, or is centred elsewhere.
        let mut s = record.arms[0].searches[0].clone();
        let last = s.candidates.len() - 1;
        s.candidates[last].values[1] *= 1.5;
        assert!(stage_error(&s, record.local_budget).is_some());
        let mut s = record.arms[0].searches[0].clone();
        s.local_centre = Some(0);
        assert!(stage_error(&s, record.local_budget).is_some());
    }

    /// Two joints over 10 s at 1 kHz: a slow sine (one 2.5 s move per
    /// period) of amplitude `scale`, plus on joint 2 a 50 Hz ripple of
    /// amplitude `ripple` over `[from, to)` s.
    fn two_joint_torque(scale: f64, ripple: f64, from: f64, to: f64) -> Vec<f64> {
        let tau = std::f64::consts::TAU;
        (0..=10_000)
            .flat_map(|k| {
                let t = k as f64 * 1e-3;
                let slow = scale * (tau * t / 2.5).sin();
                let fast = if (from..to).contains(&t) {
                    ripple * (tau * 50.0 * t).sin()
                } else {
                    0.0
                };
                [slow, 0.5 * slow + fast]
            })
            .collect()
    }

    #[test]
    fn the_fast_share_sees_ripple_not_size_and_skips_the_first_window() {
        let half = (FAST_AVERAGE / 2e-3).round() as usize;
        assert_eq!(half, 50);
        // Smooth: almost nothing is fast, whatever the amplitude.
        let (_, _, smooth) = fast_share(&two_joint_torque(1.0, 0.0, 0.0, 0.0), 2, half).unwrap();
        assert!(smooth < 0.01, "{smooth}");
        let (_, _, big) = fast_share(&two_joint_torque(10.0, 0.0, 0.0, 0.0), 2, half).unwrap();
        assert_relative_eq!(big, smooth, max_relative = 1e-6);
        // A ripple in the third window (5–7.5 s) on joint 2 dominates there:
        // its variation, 200 · 0.01 per second, against the sine's 0.8.
        let (j, w, share) = fast_share(&two_joint_torque(1.0, 0.01, 5.0, 7.5), 2, half).unwrap();
        assert_eq!((j, w), (1, 2));
        assert!(share > 0.6, "{share}");
        // The same ripple in the first window is the start-up's: not counted.
        let (_, _, first) = fast_share(&two_joint_torque(1.0, 0.01, 0.0, 2.4), 2, half).unwrap();
        assert!(first < 0.01, "{first}");
        // Too short for one centred average.
        assert!(fast_share(&[0.0; 2 * 101], 2, half).is_none());
    }

    #[test]
    fn the_lowest_feasible_sum_wins_and_the_earliest_breaks_ties() {
        let c = [
            cand(Some(vec![0.3, 0.3]), None),
            cand(
                Some(vec![0.1, 0.1]),
                Some("the torque limit clipped 3 samples"),
            ),
            cand(Some(vec![0.2, 0.1]), None),
            cand(Some(vec![0.1, 0.2]), None),
        ];
        assert_eq!(best(&c), 2);
        assert!(c[1].objective().is_infinite());
        assert_eq!(best(&[cand(None, Some("x")), cand(None, Some("y"))]), 0);
    }

    fn paper(duration: f64) -> Setup {
        let path = crate::project_root().join("crates/sim/scenarios/paper.toml");
        Setup::load_file(&path)
            .unwrap()
            .with_duration(duration)
            .unwrap()
    }

    /// The ideal torque's variation against an independent sum: the dense
    /// `M q̈_d + V q̇_d + G + F(q̇_d)` of the closed-form arm at every sample.
    #[test]
    fn the_ideal_variation_is_that_of_the_dense_inverse_dynamics() {
        use robot_dynamics::{Coriolis, Friction, Gravity, Inertia};
        let setup = paper(0.5);
        let spec = setup.scenario().spec();
        let arm = spec.plant.model.two_link().copied().unwrap();
        // 500 increments: window w holds increments 125 w + 1 ..= 125 (w + 1).
        let mut tv = [[0.0; 2]; CHATTER_WINDOWS];
        let mut prev: Option<[f64; 2]> = None;
        let (mut q, mut qd, mut qdd) = ([0.0; 2], [0.0; 2], [0.0; 2]);
        for k in 0..=500usize {
            let t = k as f64 * spec.sample_time;
            spec.reference
                .trajectory()
                .sample_into(t, &mut q, &mut qd, &mut qdd);
            let (m, v, g) = (
                arm.inertia(&q).unwrap(),
                arm.coriolis(&q, &qd).unwrap(),
                arm.gravity(&q).unwrap(),
            );
            let mut f = [0.0; 2];
            spec.plant.friction.friction_into(&qd, &mut f).unwrap();
            let tau: [f64; 2] = std::array::from_fn(|i| {
                (0..2)
                    .map(|j| m[(i, j)] * qdd[j] + v[(i, j)] * qd[j])
                    .sum::<f64>()
                    + g[i]
                    + f[i]
            });
            if let Some(p) = prev {
                let w = (k - 1) / 125;
                for j in 0..2 {
                    tv[w][j] += (tau[j] - p[j]).abs();
                }
            }
            prev = Some(tau);
        }
        let ours = ideal_torque_variation(&setup).unwrap();
        for w in 0..CHATTER_WINDOWS {
            for j in 0..2 {
                approx::assert_relative_eq!(ours[w][j], tv[w][j], max_relative = 1e-9);
            }
        }
        assert!(
            tv.iter().flatten().all(|v| *v > 0.01),
            "a moving reference: {tv:?}"
        );
    }

    /// Windows split the increments evenly and sum to the total variation.
    #[test]
    fn windows_split_the_increments_and_sum_to_the_whole() {
        // 9 samples of one joint, 8 increments of 1, 2, …, 8: two per window.
        let tau: Vec<f64> = (0..9).map(|k| (k * (k + 1) / 2) as f64).collect();
        let tv = windowed_variation(&tau, 1);
        assert_eq!(tv, [vec![3.0], vec![7.0], vec![11.0], vec![15.0]]);
        assert_eq!(whole_run(&tv), vec![36.0]);
        // Two joints, row-major; fewer increments than windows.
        let tv = windowed_variation(&[0.0, 0.0, 1.0, -2.0, 0.0, 0.0], 2);
        assert_eq!(whole_run(&tv), vec![2.0, 4.0]);
        assert_eq!(
            windowed_variation(&[], 3),
            std::array::from_fn(|_| vec![0.0; 3])
        );
    }

    /// What the windows are for: an oscillation that starts late is caught
    /// in its window, while the whole run's variation stays within the
    /// whole run's bound.
    #[test]
    fn a_late_oscillation_breaks_its_window_but_not_the_whole_run_bound() {
        let n = 10_001;
        let ideal: Vec<f64> = (0..n).map(|k| (k as f64 * 1e-3).sin()).collect();
        // The ideal torque plus a ±1.5 oscillation at 2 Hz from t = 8 s.
        let actual: Vec<f64> = (0..n)
            .map(|k| {
                let t = k as f64 * 1e-3;
                let late = if t >= 8.0 {
                    1.5 * (4.0 * std::f64::consts::PI * t).sin()
                } else {
                    0.0
                };
                ideal[k] + late
            })
            .collect();
        let (i, a) = (
            windowed_variation(&ideal, 1),
            windowed_variation(&actual, 1),
        );
        let bound = chatter_bound(&i);
        assert!(
            whole_run(&a)[0] <= bound.whole[0],
            "the whole-run bound admits it"
        );
        let broken: Vec<usize> = (0..CHATTER_WINDOWS)
            .filter(|&w| a[w][0] > bound.windows[w][0])
            .collect();
        assert_eq!(
            broken,
            vec![3],
            "only the last window: {a:?} against {bound:?}"
        );
    }

    /// The perturbed runs make a candidate infeasible, naming the run: PD on
    /// the Panda with `K_v` of joints 1 and 3 uncapped (`20 M_jj(q(0))`)
    /// oscillates at the torque limit with a 2 ms measurement delay; with
    /// the shipped, capped gains it passes every check.
    #[test]
    fn a_candidate_that_fails_a_perturbed_run_is_infeasible() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let base = Setup::load_file(&root.join(scenario("panda"))).unwrap();
        let checks =
            RobustChecks::new(&base, crate::arms_robust::set_of("panda").unwrap()).unwrap();
        assert_eq!(checks.failure(&base, "pd"), None);
        let uncapped = base
            .edited(|s| {
                let pd = s.controllers.iter_mut().find(|c| c.name == "pd").unwrap();
                pd.gains.kv[0] = 10.5;
                pd.gains.kv[2] = 19.6;
            })
            .unwrap();
        let f = checks.failure(&uncapped, "pd").expect("infeasible");
        assert!(f.starts_with("delay 2 ms: the torque of joint"), "{f}");
        // The search's candidate applies the checks after the nominal run.
        let open = ChatterBound {
            whole: vec![f64::INFINITY; 7],
            windows: vec![vec![f64::INFINITY; 7]; CHATTER_WINDOWS],
        };
        let c = candidate(Ok(uncapped), "pd", vec![], &open, &checks);
        assert!(c.rmse_q.is_some() && c.objective().is_infinite());
        assert!(
            c.failure
                .as_deref()
                .is_some_and(|f| f.starts_with("delay 2 ms"))
        );
    }

    /// The chatter bound makes a candidate infeasible, naming the joint; an
    /// unbounded one is feasible.
    #[test]
    fn a_torque_varying_beyond_the_bound_is_infeasible() {
        let setup = paper(0.05);
        let open = ChatterBound {
            whole: vec![f64::INFINITY; 2],
            windows: vec![vec![f64::INFINITY; 2]; CHATTER_WINDOWS],
        };
        let ok = nominal_candidate(Ok(&setup), "pd", vec![], &open);
        assert_eq!(ok.failure, None);
        let tv = ok.tau_variation.clone().unwrap();
        assert!(tv.iter().all(|v| *v > 0.0));
        let windows = ok.tau_variation_windows.clone().unwrap();
        for j in 0..2 {
            approx::assert_relative_eq!(whole_run(&windows)[j], tv[j], max_relative = 1e-12);
        }
        // A bound just below the run's variation: infeasible, named.
        let fails_with = |tight: &ChatterBound, words: [&str; 2]| {
            let bad = nominal_candidate(Ok(&setup), "pd", vec![], tight);
            assert!(
                bad.failure
                    .as_deref()
                    .is_some_and(|f| words.iter().all(|w| f.contains(w))),
                "{:?}",
                bad.failure
            );
            assert!(bad.objective().is_infinite());
        };
        let mut tight = open.clone();
        tight.windows[2][1] = windows[2][1] * 0.999;
        fails_with(&tight, ["joint 2 varies", "window 3"]);
        let mut tight = open.clone();
        tight.whole[0] = tv[0] * 0.999;
        fails_with(&tight, ["joint 1 varies", "in all"]);
        let mut nan = open.clone();
        nan.windows[1][0] = f64::NAN;
        let nan = nominal_candidate(Ok(&setup), "pd", vec![], &nan);
        assert!(nan.failure.is_some(), "a NaN bound admits nothing");
        let b = chatter_bound(&[vec![1.0, 2.0], vec![3.0, 0.5]]);
        assert_eq!(b.whole, vec![4.0 * CHATTER_FACTOR, 2.5 * CHATTER_FACTOR]);
        assert_eq!(
            b.windows,
            vec![
                vec![f64::INFINITY; 2],
                vec![3.0 * CHATTER_FACTOR, 0.5 * CHATTER_FACTOR]
            ]
        );
    }

    #[test]
    fn the_guard_fails_on_a_moved_missing_or_failed_prefix() {
        let result = ArmResult {
            controller: "tfcmac".into(),
            failure: None,
            rmse_q: vec![0.01, 0.02],
            peak_tau: vec![1.0, 2.0],
            rms_tau: vec![0.5, 0.5],
            limit_hits: vec![0, 0],
            tau_variation: vec![3.0, 4.0],
            tau_variation_windows: vec![],
            prefix_rmse_q: vec![1e-3, 2e-3],
        };
        let record = ArmsRecord {
            budget: 1,
            local_budget: 0,
            objective: String::new(),
            arms: vec![ArmRecord {
                arm: "ur5".into(),
                label: "UR5".into(),
                dof: 2,
                torque_limit: vec![],
                ideal_tau_variation: vec![1.0, 1.0],
                ideal_tau_variation_windows: vec![],
                searches: vec![],
                results: vec![result],
            }],
        };
        let run = |v: Result<Vec<f64>, String>| vec![("ur5".to_owned(), "tfcmac".to_owned(), v)];
        assert_eq!(regression(&record, &run(Ok(vec![1e-3, 2e-3]))), vec![]);
        let moved = regression(&record, &run(Ok(vec![1e-3, 2.1e-3])));
        assert!(
            matches!(&moved[..], [Failure::ArmsStale { detail, .. }] if detail.contains("q2")),
            "{moved:?}"
        );
        assert_eq!(regression(&record, &run(Ok(vec![f64::NAN, 2e-3]))).len(), 1);
        assert_eq!(regression(&record, &run(Err("diverged".into()))).len(), 1);
        assert_eq!(regression(&record, &[]).len(), 1);
    }

    #[test]
    fn arm_axes_search_the_input_with_the_arms_own_boxes() {
        use adaptive_control::InputVector;
        let root = crate::project_root();
        let base = Setup::load_file(&root.join(scenario("ur5"))).unwrap();
        let (axes, start, full, input) = arm_axes(&base, "tfcmac");
        let k = axes
            .iter()
            .position(|a| a.name == crate::setup::INPUT_AXIS)
            .expect("the input is searched");
        assert_eq!(input, None);
        assert_eq!(axes.len(), full.len());
        // The robust modifications are searched too.
        assert!(axes.iter().any(|a| a.name == crate::setup::ROBUST_AXIS));
        // The shipped point is the shipped scenario, ranges included.
        let same = with_values(&base, "tfcmac", &start, &full, input).unwrap();
        assert_eq!(
            same.scenario().controller("tfcmac").unwrap(),
            base.scenario().controller("tfcmac").unwrap()
        );
        // The other input: the box the scenario holds for it (the RBF's,
        // whose input is the state), 14 entries instead of 30.
        let shipped = base.scenario().controller("tfcmac").unwrap();
        assert_eq!(shipped.input.unwrap_or_default(), InputVector::Lewis);
        let state = crate::setup::INPUTS
            .iter()
            .position(|(x, _)| *x == InputVector::State)
            .unwrap() as f64;
        let mut other = start.clone();
        other[k] = state;
        let moved = with_values(&base, "tfcmac", &other, &full, input).unwrap();
        let c = moved.scenario().controller("tfcmac").unwrap();
        assert_eq!(c.input, Some(InputVector::State));
        let rbf = base.scenario().controller("rbf").unwrap();
        assert_eq!(rbf.input, Some(InputVector::State));
        assert_eq!(
            c.approximator.as_ref().unwrap().ranges(),
            rbf.approximator.as_ref().unwrap().ranges()
        );
        assert_eq!(c.approximator.as_ref().unwrap().ranges().len(), 2 * 6);
        // Another point changes the rates but keeps the box of its input.
        let low: Vec<f64> = axes
            .iter()
            .enumerate()
            .map(|(j, a)| if j == k { start[k] } else { a.lo })
            .collect();
        let moved = with_values(&base, "tfcmac", &low, &full, input).unwrap();
        let (a, b) = (moved.scenario().controller("tfcmac").unwrap(), shipped);
        assert_ne!(a, b);
        assert_eq!(
            a.approximator.as_ref().unwrap().ranges(),
            b.approximator.as_ref().unwrap().ranges()
        );
        // Without a box for some input, the input is not searched.
        let lewis_only = base
            .edited(|s| {
                s.controllers
                    .retain(|c| c.input.unwrap_or_default() == InputVector::Lewis)
            })
            .unwrap();
        let (axes, _, _, input) = arm_axes(&lewis_only, "tfcmac");
        assert!(axes.iter().all(|a| a.name != crate::setup::INPUT_AXIS));
        assert!(input.is_some());
    }
}
