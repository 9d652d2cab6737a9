//! `cargo xtask tune --objective robust`: the equal-budget search of
//! `tune_cmd`, scoring each candidate on a fixed set of perturbed,
//! effort-bounded runs instead of the nominal run alone.
//!
//! # The robust set
//!
//! Every candidate runs on [`SAMPLES`]` + 3` scenarios, all built from
//! `crates/sim/scenarios/tune-robust.toml` (which extends `paper.toml` and
//! adds the actuator limit, the error bound and the perturbation
//! distributions):
//!
//! - **nominal**: the paper run, with the torque limit and the error bound;
//! - **sample 0 … 15**: draws of its `[sweep]` (masses ±20 %, disturbance
//!   amplitude 0–0.6 N·m, `q(0)` uniform within ±0.2 rad of `q_d(0)`), the
//!   samples of `sim sweep` with seed [`SEED`];
//! - **delay**: the nominal run with the measurement delay of
//!   `faults-delay.toml`;
//! - **noise**: the nominal run with the measurement noise of
//!   `faults-noise.toml`.
//!
//! # Score and feasibility
//!
//! A candidate is infeasible when any run fails (leaves `|e| ≤ 1 rad`,
//! non-finite state or torque) or when the nominal run's commanded torque
//! reaches the actuator limit (the actuator is sized for the nominal task;
//! perturbed runs may saturate, and are clipped, but must survive).
//!
//! A feasible candidate scores the **worst ratio** over the 19 runs of its
//! `RMSE(q₁) + RMSE(q₂)` to that of the exact-model computed torque on the
//! same run (computed once per set). The runs differ in difficulty by an
//! order of magnitude (a start 0.2 rad off the reference costs far more
//! RMSE than the nominal 0.09), so a worst case of the plain RMSE is the
//! hardest run's transient alone, which every candidate shares and the
//! saturated `K_v α` dominates; the ratio to what the exact model achieves
//! on the same run scores every run on the same scale. The worst case
//! rather than a percentile: with 19 runs any high percentile is within one
//! run of the worst (the nearest-rank 95th percentile of 19 is the 19th),
//! and it is what failed before (a handful of starting points sent CMAC and
//! TFCMAC off while their median was good).
//!
//! # Determinism and shards
//!
//! A job is one `(scheme, candidate)` pair; its result depends only on the
//! design point and the robust set, so the jobs run in any order and on any
//! machine. `--shard i/n` runs jobs `[i·J/n, (i+1)·J/n)` of the `J` jobs and
//! writes them to a shard file; `--merge FILE…` checks that the shards are
//! one complete, non-overlapping set of the same design and finishes as an
//! unsharded run would (same bytes).

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::Error;
use crate::files;
use crate::paper;
use crate::setup::Setup;
use crate::tune::{self, Axis, Candidate, RobustScore, Search, TuningRecord};

/// The scenario of the robust set, relative to the workspace root.
pub(crate) const ROBUST_SET: &str = "crates/sim/scenarios/tune-robust.toml";
/// The robust-tuned scenario written by the command.
pub(crate) const ROBUST_SCENARIO: &str = "crates/sim/scenarios/paper-robust.toml";
/// The record of the robust search.
pub(crate) const ROBUST_RECORD: &str = "xtask/tuning-record-robust.json";
/// Perturbed samples in the set.
pub(crate) const SAMPLES: usize = 16;
/// The seed of the perturbed samples.
pub(crate) const SEED: u64 = 2018;
/// Candidates per scheme unless `--budget` says otherwise: more than the
/// nominal search's 48, because the robust search has five more axes.
pub(crate) const DEFAULT_BUDGET: usize = 64;

/// The scenarios every candidate runs on, with their labels.
pub(crate) struct RobustSet {
    runs: Vec<(String, Setup)>,
    /// `RMSE(q₁) + RMSE(q₂)` of the exact-model computed torque on each run.
    reference: Vec<f64>,
}

/// The controller whose RMSE on each run is the scale of the score.
const REFERENCE: &str = "computed-torque";

impl RobustSet {
    /// Builds the set from the shipped scenarios (module docs).
    pub(crate) fn load(root: &Path) -> Result<Self, Error> {
        let set = Setup::load_file(&root.join(ROBUST_SET))?;
        let sweep = set
            .scenario()
            .sweep
            .clone()
            .ok_or_else(|| Error::Invalid(format!("{ROBUST_SET} has no [sweep] table")))?;
        let nominal = set.edited(|s| s.sweep = None)?;
        let fault_of = |file: &str| -> Result<sim::spec::FaultSpec, Error> {
            let s = Setup::load_file(&root.join("crates/sim/scenarios").join(file))?;
            s.scenario()
                .faults
                .clone()
                .ok_or_else(|| Error::Invalid(format!("{file} has no [faults] table")))
        };
        let delay = fault_of("faults-delay.toml")?.delay_samples;
        let noise = fault_of("faults-noise.toml")?.noise;
        let mut runs = vec![("nominal".to_owned(), nominal.clone())];
        for i in 0..SAMPLES {
            let (drawn, _) = sim::spec::sweep::draw_sample(set.scenario(), &sweep, SEED, i)?;
            runs.push((format!("sample {i}"), Setup::of(drawn)));
        }
        let with_faults = |change: &dyn Fn(&mut sim::spec::FaultSpec)| {
            nominal.edited(|s| {
                if let Some(f) = &mut s.faults {
                    change(f);
                }
            })
        };
        runs.push((
            format!("delay {delay} samples"),
            with_faults(&|f| f.delay_samples = delay)?,
        ));
        runs.push((
            "noise".to_owned(),
            with_faults(&|f| f.noise.clone_from(&noise))?,
        ));
        let reference = runs
            .par_iter()
            .map(|(label, s)| {
                s.trial(REFERENCE).map(|t| t.rmse).map_err(|why| {
                    Error::Invalid(format!(
                        "the robust set's reference `{REFERENCE}` fails on run {label}: {why}"
                    ))
                })
            })
            .collect::<Result<Vec<f64>, Error>>()?;
        Ok(Self { runs, reference })
    }

    /// The nominal run's setup (the paper with the actuator limit).
    pub(crate) fn nominal(&self) -> &Setup {
        &self.runs[0].1
    }

    /// Number of runs per candidate.
    pub(crate) fn len(&self) -> usize {
        self.runs.len()
    }

    /// Scores `controller` with free values `values` on every run (module
    /// docs); stops at the first failed run.
    pub(crate) fn score(&self, controller: &str, values: &[f64]) -> Candidate {
        let infeasible = |why: String| Candidate {
            values: values.to_vec(),
            rmse_q: None,
            failure: Some(why),
            robust: None,
            peak_tau: None,
        };
        let mut rmse = Vec::with_capacity(self.runs.len());
        let mut nominal = None;
        let mut saturated = 0;
        for ((label, setup), scale) in self.runs.iter().zip(&self.reference) {
            let trial = setup
                .with_free_parameters_for(controller, values, true)
                .map_err(|e| e.to_string())
                .and_then(|s| s.trial(controller));
            let trial = match trial {
                Ok(t) => t,
                Err(why) => return infeasible(format!("{label}: {why}")),
            };
            if nominal.is_none() {
                if trial.saturated > 0 {
                    return infeasible(format!(
                        "nominal: the commanded torque reached the actuator limit at {} samples",
                        trial.saturated
                    ));
                }
                nominal = Some(trial.clone());
            }
            saturated += trial.saturated;
            rmse.push((trial.rmse / scale, label));
        }
        let nominal = nominal.expect("the set starts with the nominal run");
        let (worst, worst_run) =
            rmse.iter()
                .fold((f64::NEG_INFINITY, ""), |(w, l), &(r, label)| {
                    if r > w { (r, label.as_str()) } else { (w, l) }
                });
        let mut sorted: Vec<f64> = rmse.iter().map(|r| r.0).collect();
        sorted.sort_by(f64::total_cmp);
        let m = sorted.len();
        let median = if m % 2 == 1 {
            sorted[m / 2]
        } else {
            0.5 * (sorted[m / 2 - 1] + sorted[m / 2])
        };
        Candidate {
            values: values.to_vec(),
            rmse_q: Some(nominal.rmse_q),
            failure: None,
            robust: Some(RobustScore {
                worst,
                worst_run: worst_run.to_owned(),
                median,
                peak_tau: nominal.peak_tau,
                saturated,
            }),
            peak_tau: None,
        }
    }
}

/// One evaluated job of a (possibly sharded) run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct Job {
    /// Controller name.
    pub(crate) controller: String,
    /// Index of the candidate in the scheme's design.
    pub(crate) index: usize,
    /// The evaluated candidate.
    pub(crate) candidate: Candidate,
}

/// A shard file: the jobs of shard `index` of `count`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct ShardFile {
    /// Candidates per scheme.
    pub(crate) budget: usize,
    /// 0-based shard index.
    pub(crate) index: usize,
    /// Number of shards.
    pub(crate) count: usize,
    /// Total jobs of the whole run.
    pub(crate) total_jobs: usize,
    /// The jobs of this shard.
    pub(crate) jobs: Vec<Job>,
}

/// One scheme's design: controller, axes and candidate points.
type Design = (String, Vec<Axis>, Vec<Vec<f64>>);

/// The design of every scheme.
fn designs(set: &RobustSet, budget: usize) -> Vec<Design> {
    paper::SCHEMES
        .iter()
        .map(|(name, _)| {
            let (axes, start) = set.nominal().free_parameters_for(name, true);
            let points = tune::design(&axes, &start, budget);
            ((*name).to_owned(), axes, points)
        })
        .collect()
}

/// Evaluates the jobs in `range` of the whole list (scheme-major), in
/// parallel, with a progress line on stderr.
fn evaluate(set: &RobustSet, designs: &[Design], range: std::ops::Range<usize>) -> Vec<Job> {
    let all: Vec<(usize, usize)> = designs
        .iter()
        .enumerate()
        .flat_map(|(s, (_, _, pts))| (0..pts.len()).map(move |c| (s, c)))
        .collect();
    let jobs = &all[range];
    let done = AtomicUsize::new(0);
    let start = Instant::now();
    let total = jobs.len();
    let out = jobs
        .par_iter()
        .map(|&(s, c)| {
            let (name, _, pts) = &designs[s];
            let candidate = set.score(name, &pts[c]);
            let k = done.fetch_add(1, Ordering::Relaxed) + 1;
            // One line per percent, not per job.
            if (k * 100 / total) != ((k - 1) * 100 / total) || k == total {
                let el = start.elapsed().as_secs_f64();
                let left = el / k as f64 * (total - k) as f64;
                eprint!(
                    "\rtune --objective robust: {k}/{total} candidates ({} runs each), {el:.0} s, about {left:.0} s left   ",
                    set.len()
                );
            }
            Job {
                controller: name.clone(),
                index: c,
                candidate,
            }
        })
        .collect();
    eprintln!();
    out
}

/// What the command was asked to do.
pub(crate) enum Mode {
    /// Evaluate every job here and finish.
    All,
    /// Evaluate one shard and write it to the file.
    Shard {
        /// 0-based index.
        index: usize,
        /// Number of shards.
        count: usize,
        /// Where to write the shard.
        out: PathBuf,
    },
    /// Merge shard files and finish.
    Merge(Vec<PathBuf>),
}

/// Runs the robust search (module docs); `dry_run` writes nothing.
pub(crate) fn tune(root: &Path, budget: usize, mode: Mode, dry_run: bool) -> Result<bool, Error> {
    let set = RobustSet::load(root)?;
    let designs = designs(&set, budget);
    let total: usize = designs.iter().map(|d| d.2.len()).sum();
    println!(
        "robust set: {} runs per candidate ({}), {} candidates per scheme, {total} jobs",
        set.len(),
        set.runs
            .iter()
            .map(|r| r.0.as_str())
            .filter(|l| !l.starts_with("sample "))
            .chain([&*format!("{SAMPLES} samples")])
            .collect::<Vec<_>>()
            .join(", "),
        budget
    );
    let jobs = match mode {
        Mode::All => evaluate(&set, &designs, 0..total),
        Mode::Shard { index, count, out } => {
            let range = index * total / count..(index + 1) * total / count;
            let jobs = evaluate(&set, &designs, range);
            let file = ShardFile {
                budget,
                index,
                count,
                total_jobs: total,
                jobs,
            };
            if dry_run {
                println!("--dry-run: nothing written");
            } else {
                files::write_json(&out, &file)?;
                println!(
                    "wrote shard {index}/{count} to {}; finish with `cargo xtask tune --objective robust --merge FILE…`",
                    out.display()
                );
            }
            return Ok(true);
        }
        Mode::Merge(paths) => merge(&paths, budget, total)?,
    };
    let searches = assemble(&designs, jobs)?;
    finish(root, &set, searches, budget, dry_run)
}

/// Reads shard files and checks that they are the complete set of jobs of
/// this design.
fn merge(paths: &[PathBuf], budget: usize, total: usize) -> Result<Vec<Job>, Error> {
    let mut jobs = Vec::new();
    let mut seen = Vec::new();
    for p in paths {
        let text = files::read(p)?;
        let f: ShardFile = serde_json::from_str(&text).map_err(|source| Error::Json {
            path: p.clone(),
            source,
        })?;
        if f.budget != budget || f.total_jobs != total {
            return Err(Error::Invalid(format!(
                "{}: a shard of budget {} ({} jobs), not of budget {budget} ({total} jobs); pass the same --budget",
                p.display(),
                f.budget,
                f.total_jobs
            )));
        }
        if seen.contains(&(f.index, f.count)) {
            return Err(Error::Invalid(format!(
                "{}: shard {}/{} given twice",
                p.display(),
                f.index,
                f.count
            )));
        }
        seen.push((f.index, f.count));
        jobs.extend(f.jobs);
    }
    Ok(jobs)
}

/// The searches from evaluated jobs, refusing a missing, duplicated or
/// foreign job.
fn assemble(designs: &[Design], jobs: Vec<Job>) -> Result<Vec<Search>, Error> {
    let mut slots: Vec<Vec<Option<Candidate>>> =
        designs.iter().map(|d| vec![None; d.2.len()]).collect();
    for j in jobs {
        let Some(s) = designs.iter().position(|d| d.0 == j.controller) else {
            return Err(Error::Invalid(format!(
                "a job of unknown scheme `{}`",
                j.controller
            )));
        };
        let point = designs[s].2.get(j.index);
        if point.map(|p| bits(p) != bits(&j.candidate.values)) != Some(false) {
            return Err(Error::Invalid(format!(
                "job {} of `{}` is not a point of this design (another scenario or budget?)",
                j.index, j.controller
            )));
        }
        if slots[s][j.index].replace(j.candidate).is_some() {
            return Err(Error::Invalid(format!(
                "job {} of `{}` appears twice (overlapping shards)",
                j.index, j.controller
            )));
        }
    }
    designs
        .iter()
        .zip(slots)
        .map(|((name, axes, _), slot)| {
            let missing = slot.iter().filter(|c| c.is_none()).count();
            if missing > 0 {
                return Err(Error::Invalid(format!(
                    "{missing} jobs of `{name}` are missing (a shard not given?)"
                )));
            }
            Ok(tune::from_candidates(
                name,
                axes.clone(),
                slot.into_iter().flatten().collect(),
            ))
        })
        .collect()
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Prints the choices and writes the robust-tuned scenario and the record.
fn finish(
    root: &Path,
    set: &RobustSet,
    searches: Vec<Search>,
    budget: usize,
    dry_run: bool,
) -> Result<bool, Error> {
    let paper_setup = Setup::load(root)?;
    let mut tuned = paper_setup.clone();
    for s in &searches {
        let c = s.chosen();
        let label = paper::label(&s.controller);
        match (&c.failure, &c.robust) {
            (None, Some(r)) => println!(
                "{label}: chose candidate {} of {}: worst RMSE ratio to computed torque {:.3} ({}), median {:.3}, nominal peak |τ| {} N·m; {}",
                s.best,
                s.candidates.len(),
                r.worst,
                r.worst_run,
                r.median,
                r.peak_tau
                    .iter()
                    .map(|t| format!("{t:.1}"))
                    .collect::<Vec<_>>()
                    .join(" / "),
                s.axes
                    .iter()
                    .zip(&c.values)
                    .map(|(a, v)| format!("{} = {}", a.name, a.display(*v)))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            _ => println!(
                "{label}: no feasible candidate in {} (first reason: {}); keeping candidate 0",
                s.candidates.len(),
                c.failure.as_deref().unwrap_or("?")
            ),
        }
        let feasible = s.candidates.iter().filter(|c| c.failure.is_none()).count();
        println!("  {feasible} of {} candidates feasible", s.candidates.len());
        tuned = tuned.with_free_parameters_for(&s.controller, &c.values, true)?;
    }
    let record = TuningRecord {
        budget,
        objective: format!(
            "the worst ratio of RMSE(q₁) + RMSE(q₂) to that of the exact-model computed torque \
             on the same run, over {} runs: nominal, {SAMPLES} draws of \
             tune-robust.toml's [sweep] (seed {SEED}), the delay of faults-delay.toml and the \
             noise of faults-noise.toml, every run with tune-robust.toml's torque limit and error \
             bound; infeasible if any run fails or the nominal run reaches the torque limit",
            set.len()
        ),
        design: "the nominal tuning's values (paper.toml) with the paper's sign robust term, no \
                 leakage and no projection, the same with each other categorical choice, then \
                 Halton points over the nominal search's box plus the robust modifications \
                 (robust term sign | boundary layer φ, leakage none | σ | e-modification with \
                 its gain, projection bound; the top of the bound's range is no projection), \
                 the same box for every scheme; no randomness"
            .to_owned(),
        searches,
    };
    if dry_run {
        println!("--dry-run: nothing written");
        return Ok(true);
    }
    let names: Vec<&str> = record
        .searches
        .iter()
        .map(|s| s.controller.as_str())
        .collect();
    let text = scenario_text(ROBUST_HEADER, &paper_setup, &tuned, &names)?;
    let path = root.join(ROBUST_SCENARIO);
    let tmp = path.with_extension("toml.tmp");
    files::write(&tmp, &text)?;
    let back = Setup::load_file(&tmp);
    let same = back
        .as_ref()
        .map(|b| b.scenario().controllers == tuned.scenario().controllers);
    if same.as_ref().ok() != Some(&true) {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::Invalid(format!(
            "the written {ROBUST_SCENARIO} does not load back to the tuned controllers ({})",
            back.err()
                .map_or("different values".to_owned(), |e| e.to_string())
        )));
    }
    std::fs::rename(&tmp, &path).map_err(|source| Error::Io {
        path: path.clone(),
        source,
    })?;
    files::write_json(&root.join(ROBUST_RECORD), &record)?;
    println!(
        "wrote {ROBUST_SCENARIO} and {ROBUST_RECORD}; refresh the regression baseline with \
         `cargo xtask reproduce-paper --bless`"
    );
    Ok(true)
}

/// The head of `paper-robust.toml`.
const ROBUST_HEADER: &str = "# The paper scenario with the robust-tuned controllers: written by\n\
     # `cargo xtask tune --objective robust` (the search and its objective are in\n\
     # xtask/tuning-record-robust.json and the `tune_robust` module docs). Each\n\
     # controller block holds only the values that differ from paper.toml; rerun the\n\
     # command to retune.\n\n\
     extends = \"paper.toml\"\n\
     description = \"paper scenario, controllers tuned for the robust objective\"\n";

/// A scenario file that starts with `header` (comments, `extends` and a
/// description) and holds, for each controller of `names`, only the values of
/// `tuned` that differ from `base` (`paper-robust.toml`, the arms' tuned
/// scenarios).
pub(crate) fn scenario_text(
    header: &str,
    base: &Setup,
    tuned: &Setup,
    names: &[&str],
) -> Result<String, Error> {
    let mut out = header.to_owned();
    let value = |s: &Setup| {
        toml::Value::try_from(s.scenario().spec()).map_err(|e| Error::Invalid(e.to_string()))
    };
    let (base, new) = (value(base)?, value(tuned)?);
    let controllers = |v: &toml::Value| {
        v.get("controllers")
            .and_then(|c| c.as_array())
            .cloned()
            .unwrap_or_default()
    };
    let (base, new) = (controllers(&base), controllers(&new));
    for name in names {
        let find = |list: &[toml::Value]| {
            list.iter()
                .find(|c| c.get("name").and_then(|n| n.as_str()) == Some(*name))
                .cloned()
        };
        let (Some(b), Some(n)) = (find(&base), find(&new)) else {
            continue;
        };
        let mut lines = Vec::new();
        diff("", &b, &n, &mut lines)?;
        if lines.is_empty() {
            continue;
        }
        out.push_str(&format!("\n[[controllers]]\nname = \"{name}\"\n"));
        for l in lines {
            out.push_str(&l);
            out.push('\n');
        }
    }
    Ok(out)
}

/// Dotted `key = value` lines for every leaf of `new` that differs from
/// `base` (a table present in both is compared key by key; anything else is
/// written whole).
fn diff(
    prefix: &str,
    base: &toml::Value,
    new: &toml::Value,
    out: &mut Vec<String>,
) -> Result<(), Error> {
    match (base, new) {
        (toml::Value::Table(b), toml::Value::Table(n)) => {
            if let Some(k) = b.keys().find(|k| !n.contains_key(*k)) {
                return Err(Error::Invalid(format!(
                    "the tuned controller drops `{prefix}{k}`, which an extending file cannot express"
                )));
            }
            for (k, v) in n {
                let key = format!("{prefix}{k}");
                match b.get(k) {
                    Some(bv) if bv == v => {}
                    Some(bv) => diff(&format!("{key}."), bv, v, out)?,
                    None => out.push(format!("{key} = {}", inline(v))),
                }
            }
            Ok(())
        }
        _ => {
            out.push(format!(
                "{} = {}",
                prefix.trim_end_matches('.'),
                inline(new)
            ));
            Ok(())
        }
    }
}

/// A TOML value on one line (floats in Rust's shortest round-trip form).
fn inline(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(f) => format!("{f:?}"),
        toml::Value::Array(a) => {
            format!("[{}]", a.iter().map(inline).collect::<Vec<_>>().join(", "))
        }
        toml::Value::Table(t) => format!(
            "{{ {} }}",
            t.iter()
                .map(|(k, v)| format!("{k} = {}", inline(v)))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        other => other.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_diff_writes_changed_leaves_and_whole_variants() {
        let base: toml::Value = toml::from_str(
            "name = \"c\"\nrates = { consequents = 1.0, means = 0.5 }\noptions = { width_floor = 0.01 }",
        )
        .unwrap();
        let new: toml::Value = toml::from_str(
            "name = \"c\"\nrates = { consequents = 2.5, means = 0.5 }\noptions = { width_floor = 0.01, robust = { boundary_layer = { phi = 0.02 } } }",
        )
        .unwrap();
        let mut out = Vec::new();
        diff("", &base, &new, &mut out).unwrap();
        assert_eq!(
            out,
            [
                "options.robust = { boundary_layer = { phi = 0.02 } }",
                "rates.consequents = 2.5"
            ]
        );
        // A key the tuned value drops cannot be written as an override.
        let mut out = Vec::new();
        assert!(diff("", &new, &base, &mut out).is_err());
    }

    #[test]
    fn shards_merge_into_the_unsharded_searches() {
        let set = RobustSet::load(&crate::project_root()).unwrap();
        assert_eq!(set.len(), SAMPLES + 3);
        let designs = designs(&set, 1);
        let whole = assemble(&designs, evaluate(&set, &designs, 0..4)).unwrap();
        let mut parts = evaluate(&set, &designs, 1..4);
        parts.extend(evaluate(&set, &designs, 0..1));
        assert_eq!(assemble(&designs, parts).unwrap(), whole);
        // Candidate 0 of each scheme is the nominal tuning's point, and a
        // scored candidate carries the robust score.
        for s in &whole {
            assert_eq!(
                s.candidates[0].values,
                set.nominal().free_parameters_for(&s.controller, true).1
            );
            for c in &s.candidates {
                assert_eq!(c.failure.is_none(), c.robust.is_some(), "{c:?}");
            }
        }
    }

    #[test]
    fn merging_refuses_missing_duplicated_and_foreign_jobs() {
        let axes = vec![Axis::log("a", 1.0, 10.0)];
        let designs = vec![("x".to_owned(), axes, vec![vec![1.0], vec![2.0]])];
        let job = |index: usize, v: f64| Job {
            controller: "x".into(),
            index,
            candidate: Candidate {
                values: vec![v],
                rmse_q: Some([0.1, 0.1]),
                failure: None,
                robust: None,
                peak_tau: None,
            },
        };
        assert!(assemble(&designs, vec![job(0, 1.0), job(1, 2.0)]).is_ok());
        let err = |jobs| assemble(&designs, jobs).unwrap_err().to_string();
        assert!(err(vec![job(0, 1.0)]).contains("missing"));
        assert!(err(vec![job(0, 1.0), job(0, 1.0), job(1, 2.0)]).contains("twice"));
        assert!(err(vec![job(0, 1.0), job(1, 3.0)]).contains("not a point"));
    }
}
