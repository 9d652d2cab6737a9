//! Monte Carlo sweeps: many runs of a scenario with drawn parameters, in
//! parallel, reproducible from one seed, splittable into shards.
//!
//! The `[sweep]` table and the drawing of one sample are in
//! [`crate::spec::sweep`]; writing and merging the per-sample files in the
//! `io` layer.
//!
//! # Determinism
//!
//! Sample `i` draws its values from a `SplitMix64` seeded with
//! [`crate::spec::sweep::sample_seed`]`(seed, i)`, in the order of `params`; the same seed goes
//! into `faults.noise.seed` when noise is configured. A sample is therefore a
//! pure function of `(scenario, seed, i)`: neither the number of threads nor
//! the sharding changes any result, and the records are kept in
//! `(sample, controller)` order.
//!
//! # Failures
//!
//! Each `(sample, controller)` run goes through [`Experiment::run`]; a run that
//! stops early (non-finite state or torque, error bound, controller error) is
//! a failed record with its reason, excluded from the statistics and counted.
//! A drawn value the scenario refuses is not a controller failure: loading
//! refuses a `[sweep]` whose distributions can draw one
//! ([`crate::spec::sweep`]), and should one get through, the sweep stops
//! with that error.
//!
//! # Statistics
//!
//! Per controller, over the successful samples, of the joint-averaged RMSE
//! `rmse = sqrt( (1/n) Σ_j RMSE_j² )`: mean (summed in sample order), median
//! (mean of the two middle values for an even count), 95th percentile
//! (nearest rank: the `⌈0.95 m⌉`-th smallest of `m`) and worst (with its
//! sample index).

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::SimError;
use crate::build::{Experiment, RunOptions};
use crate::spec::sweep::draw_sample;
use crate::spec::{Scenario, SweepSpec};

/// Which part of the samples to run: shard `index` of `count` runs samples
/// `[index·N/count, (index+1)·N/count)`, 0-based.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// 0-based shard index.
    pub index: usize,
    /// Number of shards (≥ 1).
    pub count: usize,
}

impl Shard {
    /// The whole sweep.
    pub const ALL: Self = Self { index: 0, count: 1 };

    /// Parses `i/n` (0 ≤ i < n); the same as `s.parse::<Shard>()`.
    ///
    /// ```
    /// use sim::build::Shard;
    /// assert_eq!(Shard::parse("1/4").unwrap().range(100), 25..50);
    /// assert!("4/4".parse::<Shard>().is_err());
    /// ```
    pub fn parse(s: &str) -> Result<Self, SimError> {
        let bad = || SimError::InvalidOption {
            option: "shard",
            reason: format!("`{s}` must be `i/n` with 0 ≤ i < n (0-based shard index)"),
        };
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Self { index, count })
    }

    /// The sample indices of this shard.
    pub fn range(&self, samples: usize) -> std::ops::Range<usize> {
        (self.index * samples / self.count)..((self.index + 1) * samples / self.count)
    }
}

impl std::str::FromStr for Shard {
    type Err = SimError;
    fn from_str(s: &str) -> Result<Self, SimError> {
        Self::parse(s)
    }
}

/// Parameters of a sweep run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SweepOptions {
    /// Total number of samples `N` (≥ 1) of the whole sweep.
    pub samples: usize,
    /// Master seed.
    pub seed: u64,
    /// The part to run.
    pub shard: Shard,
}

/// The outcome of one `(sample, controller)` run.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// Sample index.
    pub sample: usize,
    /// Controller name.
    pub controller: String,
    /// The drawn values, in the order of `sweep.params`.
    pub values: Vec<f64>,
    /// Joint-averaged RMSE `sqrt((1/n) Σ_j RMSE_j²)` (NaN when failed).
    pub rmse: f64,
    /// Per-joint position RMSE (empty when failed).
    pub rmse_q: Vec<f64>,
    /// Per-joint RMS torque (empty when failed).
    pub rms_tau: Vec<f64>,
    /// Why the run failed; `None` when it completed.
    pub failure: Option<String>,
}

fn rmse_of(r: &[f64]) -> f64 {
    (r.iter().map(|x| x * x).sum::<f64>() / r.len() as f64).sqrt()
}

/// Runs the samples of `opts.shard`, in parallel on the current rayon pool;
/// `tick()` is called after every `(sample, controller)` run. Records come
/// back in `(sample, controller)` order.
pub fn sweep(
    scn: &Scenario,
    opts: &SweepOptions,
    tick: &(dyn Fn() + Sync),
) -> Result<Vec<Record>, SimError> {
    let sw = scn
        .sweep
        .as_ref()
        .ok_or_else(|| SimError::invalid("sweep", "the scenario has no [sweep] table"))?;
    if opts.samples == 0 {
        return Err(SimError::InvalidOption {
            option: "samples",
            reason: "must be at least 1".to_owned(),
        });
    }
    let names = controllers(scn, sw);
    let range = opts.shard.range(opts.samples);
    let jobs: Vec<(usize, usize)> = range
        .flat_map(|s| (0..names.len()).map(move |c| (s, c)))
        .collect();
    jobs.par_iter()
        .map(|&(s, c)| {
            let (drawn, values) = draw_sample(scn, sw, opts.seed, s)?;
            let run = Experiment::new(&drawn).run(&names[c], RunOptions::new());
            let rec = match run {
                Err(e) => Record {
                    sample: s,
                    controller: names[c].clone(),
                    values,
                    rmse: f64::NAN,
                    rmse_q: Vec::new(),
                    rms_tau: Vec::new(),
                    failure: Some(one_field(&format!("run refused: {e}"))),
                },
                Ok(run) => match (&run.failure, &run.metrics) {
                    (None, Some(m)) => Record {
                        sample: s,
                        controller: names[c].clone(),
                        values,
                        rmse: rmse_of(&m.rmse_q),
                        rmse_q: m.rmse_q.clone(),
                        rms_tau: m.rms_tau.clone(),
                        failure: None,
                    },
                    (f, _) => Record {
                        sample: s,
                        controller: names[c].clone(),
                        values,
                        rmse: f64::NAN,
                        rmse_q: Vec::new(),
                        rms_tau: Vec::new(),
                        failure: Some(one_field(
                            &f.as_ref()
                                .map_or_else(|| "too short".to_owned(), ToString::to_string),
                        )),
                    },
                },
            };
            tick();
            Ok(rec)
        })
        .collect()
}

/// A diagnosis as one CSV field (`,` and line breaks become `;`), so that
/// a record read back from the per-sample file equals the one in memory.
pub(crate) fn one_field(s: &str) -> String {
    s.replace([',', '\n', '\r'], ";")
}

/// The number of `(sample, controller)` runs of `opts` on `scn`, the
/// length of a progress bar; [`SimError::InvalidScenario`] at `sweep` when
/// the scenario has no `[sweep]` table.
pub fn job_count(scn: &Scenario, opts: &SweepOptions) -> Result<usize, SimError> {
    let sw = scn
        .sweep
        .as_ref()
        .ok_or_else(|| SimError::invalid("sweep", "the scenario has no [sweep] table"))?;
    Ok(opts.shard.range(opts.samples).len() * controllers(scn, sw).len())
}

/// The controllers a sweep runs.
pub fn controllers(scn: &Scenario, sw: &SweepSpec) -> Vec<String> {
    if sw.controllers.is_empty() {
        scn.controller_names()
    } else {
        sw.controllers.clone()
    }
}

/// Statistics of one controller over a sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerStats {
    /// Controller name.
    pub controller: String,
    /// Successful samples.
    pub ok: usize,
    /// Failed samples.
    pub failures: usize,
    /// Mean RMSE (rad); `None` without successful samples.
    pub mean_rmse: Option<f64>,
    /// Median RMSE (rad).
    pub median_rmse: Option<f64>,
    /// 95th percentile RMSE, nearest rank (rad).
    pub p95_rmse: Option<f64>,
    /// Worst RMSE (rad).
    pub worst_rmse: Option<f64>,
    /// Sample index of the worst RMSE.
    pub worst_sample: Option<usize>,
}

/// One failed record in the summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FailedSample {
    /// Sample index.
    pub sample: usize,
    /// Controller name.
    pub controller: String,
    /// Diagnosis.
    pub reason: String,
}

/// The summary of a sweep (or of merged shards).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSummary {
    /// Master seed.
    pub seed: u64,
    /// Number of samples covered.
    pub samples: usize,
    /// Keys of the drawn parameters.
    pub params: Vec<String>,
    /// Per controller, in scenario order.
    pub controllers: Vec<ControllerStats>,
    /// Total failed `(sample, controller)` runs.
    pub failure_count: usize,
    /// Every failed run.
    pub failed: Vec<FailedSample>,
}

/// Summarises records (in any order; they are sorted by sample first).
pub fn summarize(seed: u64, params: &[String], records: &[Record]) -> SweepSummary {
    let mut recs: Vec<&Record> = records.iter().collect();
    recs.sort_by_key(|r| r.sample);
    let mut names: Vec<&str> = Vec::new();
    for r in &recs {
        if !names.contains(&r.controller.as_str()) {
            names.push(&r.controller);
        }
    }
    let mut samples: Vec<usize> = recs.iter().map(|r| r.sample).collect();
    samples.dedup();
    let controllers = names
        .iter()
        .map(|name| {
            let mine: Vec<&&Record> = recs.iter().filter(|r| r.controller == *name).collect();
            let ok: Vec<(usize, f64)> = mine
                .iter()
                .filter(|r| r.failure.is_none())
                .map(|r| (r.sample, r.rmse))
                .collect();
            let failures = mine.len() - ok.len();
            let m = ok.len();
            let (mean, median, p95, worst, worst_sample) = if m == 0 {
                (None, None, None, None, None)
            } else {
                let mean = ok.iter().map(|x| x.1).sum::<f64>() / m as f64;
                let mut v: Vec<f64> = ok.iter().map(|x| x.1).collect();
                v.sort_by(f64::total_cmp);
                let median = if m % 2 == 1 {
                    v[m / 2]
                } else {
                    0.5 * (v[m / 2 - 1] + v[m / 2])
                };
                let rank = (0.95 * m as f64).ceil() as usize;
                let p95 = v[rank.clamp(1, m) - 1];
                let (ws, w) = ok
                    .iter()
                    .copied()
                    .fold((0, f64::NEG_INFINITY), |a, b| if b.1 > a.1 { b } else { a });
                (Some(mean), Some(median), Some(p95), Some(w), Some(ws))
            };
            ControllerStats {
                controller: (*name).to_owned(),
                ok: m,
                failures,
                mean_rmse: mean,
                median_rmse: median,
                p95_rmse: p95,
                worst_rmse: worst,
                worst_sample,
            }
        })
        .collect();
    let failed: Vec<FailedSample> = recs
        .iter()
        .filter_map(|r| {
            r.failure.as_ref().map(|f| FailedSample {
                sample: r.sample,
                controller: r.controller.clone(),
                reason: f.clone(),
            })
        })
        .collect();
    SweepSummary {
        seed,
        samples: samples.len(),
        params: params.to_vec(),
        controllers,
        failure_count: failed.len(),
        failed,
    }
}
