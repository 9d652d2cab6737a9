//! Monte Carlo sweeps: many runs of a scenario with drawn parameters, in
//! parallel, reproducible from one seed, splittable into shards.
//!
//! # The `[sweep]` table
//!
//! ```toml
//! [sweep]
//! controllers = ["pd", "tfcmac"]     # optional; default: every controller
//! [[sweep.params]]
//! key = "plant.model.two_link.m2"    # dotted key path of a number in the scenario
//! dist = { uniform = [1.8, 2.8] }    # or { normal = [mean, std] }
//! [[sweep.params]]
//! key = "initial_state.q[0]"
//! dist = { normal = [0.09, 0.01] }
//! ```
//!
//! `params` must not be empty; `uniform = [lo, hi]` needs `lo < hi`,
//! `normal = [mean, std]` needs `std > 0`; every `key` must name an existing
//! floating-point value of the scenario (checked when the file is loaded).
//!
//! # Determinism
//!
//! Sample `i` draws its values from a [`SplitMix64`] seeded with
//! [`sample_seed`]`(seed, i)`, in the order of `params`; the same seed goes
//! into `faults.noise.seed` when noise is configured. A sample is therefore a
//! pure function of `(scenario, seed, i)`: neither the number of threads nor
//! the sharding changes any result, and the records are kept in
//! `(sample, controller)` order.
//!
//! # Failures
//!
//! Each `(sample, controller)` run goes through [`run_robust`]; a run that
//! stops early (non-finite state or torque, error bound, controller error) or
//! whose drawn scenario is invalid (a negative mass from a normal draw) is a
//! failed record with its reason, excluded from the statistics and counted.
//!
//! # Statistics
//!
//! Per controller, over the successful samples, of the joint-averaged RMSE
//! `rmse = sqrt( (1/n) Σ_j RMSE_j² )`: mean (summed in sample order), median
//! (mean of the two middle values for an even count), 95th percentile
//! (nearest rank: the `⌈0.95 m⌉`-th smallest of `m`) and worst (with its
//! sample index).

use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::SimError;
use crate::faults::{SplitMix64, run_robust};
use crate::scenario::Scenario;

/// The `[sweep]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// Controllers to run; empty means every controller of the scenario.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub controllers: Vec<String>,
    /// The drawn parameters.
    pub params: Vec<SweepParam>,
}

/// One drawn parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepParam {
    /// Dotted key path of a number in the scenario (`initial_state.q[0]`).
    pub key: String,
    /// Its distribution.
    pub dist: Distribution,
}

/// A distribution of one parameter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Distribution {
    /// Uniform on `[lo, hi)`.
    Uniform([f64; 2]),
    /// Normal with `[mean, std]`.
    Normal([f64; 2]),
}

impl Distribution {
    /// Draws one value.
    pub fn draw(&self, rng: &mut SplitMix64) -> f64 {
        match *self {
            Self::Uniform([lo, hi]) => lo + (hi - lo) * rng.uniform(),
            Self::Normal([m, s]) => m + s * rng.normal(),
        }
    }
}

/// The seed of sample `index` of a sweep with master seed `seed`.
pub fn sample_seed(seed: u64, index: usize) -> u64 {
    let mut a = SplitMix64::new(seed);
    let s = a.next_u64();
    SplitMix64::new(s ^ (index as u64).wrapping_mul(0xD1B5_4A32_D192_ED03)).next_u64()
}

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

    /// Parses `i/n` (0 ≤ i < n).
    pub fn parse(s: &str) -> Result<Self, SimError> {
        let bad = || {
            SimError::invalid(
                "--shard",
                format!("`{s}` must be `i/n` with 0 ≤ i < n (0-based shard index)"),
            )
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

/// Checks the `[sweep]` table against the scenario; errors name the key.
pub(crate) fn validate(sw: &SweepSpec, scn: &Scenario) -> Result<(), SimError> {
    if sw.params.is_empty() {
        return Err(SimError::invalid(
            "sweep.params",
            "is empty: give at least one parameter to draw",
        ));
    }
    for (i, c) in sw.controllers.iter().enumerate() {
        if scn.controller(c).is_err() {
            return Err(SimError::invalid(
                format!("sweep.controllers[{i}]"),
                format!(
                    "no controller named `{c}` (available: {})",
                    scn.controller_names().join(", ")
                ),
            ));
        }
    }
    let mut base = scn.clone();
    base.sweep = None;
    let mut value = toml::Value::try_from(&base)?;
    for (i, p) in sw.params.iter().enumerate() {
        let key = format!("sweep.params[{i}]");
        let finite = |which: &str, i: usize, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(SimError::invalid(
                    format!("{key}.dist.{which}[{i}]"),
                    format!("must be finite, got {v}"),
                ))
            }
        };
        match p.dist {
            Distribution::Uniform([lo, hi]) => {
                finite("uniform", 0, lo)?;
                finite("uniform", 1, hi)?;
                if lo >= hi {
                    return Err(SimError::invalid(
                        format!("{key}.dist.uniform"),
                        format!("needs lo < hi, got [{lo}, {hi}] (an empty range)"),
                    ));
                }
            }
            Distribution::Normal([m, s]) => {
                finite("normal", 0, m)?;
                if !(s.is_finite() && s > 0.0) {
                    return Err(SimError::invalid(
                        format!("{key}.dist.normal[1]"),
                        format!("needs a finite std > 0, got {s}"),
                    ));
                }
            }
        }
        set_path(&mut value, &p.key, 0.0)
            .map_err(|r| SimError::invalid(format!("{key}.key"), r))?;
    }
    Ok(())
}

/// Sets the float at dotted path `path` (`a.b[2].c`) of `v`.
fn set_path(v: &mut toml::Value, path: &str, x: f64) -> Result<(), String> {
    let mut cur = v;
    if path.is_empty() {
        return Err("is empty".to_owned());
    }
    for seg in path.split('.') {
        let (name, idx) = match seg.split_once('[') {
            Some((n, rest)) => {
                let i = rest
                    .strip_suffix(']')
                    .and_then(|s| s.parse::<usize>().ok())
                    .ok_or_else(|| format!("`{path}`: bad index in `{seg}`"))?;
                (n, Some(i))
            }
            None => (seg, None),
        };
        cur = cur
            .as_table_mut()
            .and_then(|t| t.get_mut(name))
            .ok_or_else(|| format!("`{path}`: the scenario has no key `{name}` here"))?;
        if let Some(i) = idx {
            cur = cur
                .as_array_mut()
                .and_then(|a| a.get_mut(i))
                .ok_or_else(|| format!("`{path}`: `{name}` has no entry [{i}]"))?;
        }
    }
    match cur {
        toml::Value::Float(f) => {
            *f = x;
            Ok(())
        }
        other => Err(format!(
            "`{path}` is a {}, not a floating-point number",
            other.type_str()
        )),
    }
}

/// The scenario of sample `index` and its drawn values.
pub fn draw_sample(
    scn: &Scenario,
    sw: &SweepSpec,
    seed: u64,
    index: usize,
) -> Result<(Result<Scenario, SimError>, Vec<f64>), SimError> {
    let s = sample_seed(seed, index);
    let mut rng = SplitMix64::new(s);
    let values: Vec<f64> = sw.params.iter().map(|p| p.dist.draw(&mut rng)).collect();
    let mut base = scn.clone();
    base.sweep = None;
    let mut v = toml::Value::try_from(&base)?;
    for (p, x) in sw.params.iter().zip(&values) {
        set_path(&mut v, &p.key, *x).map_err(|r| SimError::invalid("sweep.params.key", r))?;
    }
    let drawn = v
        .try_into::<Scenario>()
        .map_err(|e| SimError::invalid("sweep", e.to_string()))
        .map(|mut d: Scenario| {
            // After the TOML round trip: a u64 seed does not fit a TOML integer.
            if let Some(f) = &mut d.faults
                && let Some(n) = &mut f.noise
            {
                n.seed = s;
            }
            d
        })
        .and_then(|d| d.validate().map(|()| d));
    Ok((drawn, values))
}

fn rmse_of(r: &[f64]) -> f64 {
    (r.iter().map(|x| x * x).sum::<f64>() / r.len() as f64).sqrt()
}

/// Runs the samples of `opts.shard`, in parallel on the current rayon pool;
/// `tick()` is called after every `(sample, controller)` run. Records come
/// back in `(sample, controller)` order.
pub fn run_sweep(
    scn: &Scenario,
    opts: &SweepOptions,
    tick: &(dyn Fn() + Sync),
) -> Result<Vec<Record>, SimError> {
    let sw = scn
        .sweep
        .as_ref()
        .ok_or_else(|| SimError::invalid("sweep", "the scenario has no [sweep] table"))?;
    if opts.samples == 0 {
        return Err(SimError::invalid("--samples", "must be at least 1"));
    }
    let names = controllers(scn, sw);
    let range = opts.shard.range(opts.samples);
    let jobs: Vec<(usize, usize)> = range
        .flat_map(|s| (0..names.len()).map(move |c| (s, c)))
        .collect();
    jobs.par_iter()
        .map(|&(s, c)| {
            let (drawn, values) = draw_sample(scn, sw, opts.seed, s)?;
            let rec = match drawn.and_then(|d| run_robust(&d, &names[c])) {
                Err(e) => Record {
                    sample: s,
                    controller: names[c].clone(),
                    values,
                    rmse: f64::NAN,
                    rmse_q: Vec::new(),
                    rms_tau: Vec::new(),
                    failure: Some(one_field(&format!("invalid sample: {e}"))),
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
fn one_field(s: &str) -> String {
    s.replace([',', '\n', '\r'], ";")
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

/// Header line of the per-sample CSV: `# sim sweep seed=S samples=N shard=i/n`.
fn meta_line(seed: u64, opts_samples: usize, shard: Shard) -> String {
    format!(
        "# sim sweep seed={seed} samples={opts_samples} shard={}/{}",
        shard.index, shard.count
    )
}

/// Writes records as CSV (atomically): a `#` metadata line, a header
/// `sample,controller,status,rmse,<param keys>,rmse_q1..n,rms_tau1..n,failure`,
/// then one line per record; numbers in shortest round-trip form, so a merge
/// of shards reproduces the unsharded summary bit for bit.
pub fn write_records_csv(
    path: &Path,
    opts: &SweepOptions,
    params: &[String],
    dof: usize,
    records: &[Record],
) -> Result<(), SimError> {
    let mut text = meta_line(opts.seed, opts.samples, opts.shard);
    text.push('\n');
    text.push_str("sample,controller,status,rmse");
    for p in params {
        text.push(',');
        text.push_str(p);
    }
    for j in 1..=dof {
        text.push_str(&format!(",rmse_q{j}"));
    }
    for j in 1..=dof {
        text.push_str(&format!(",rms_tau{j}"));
    }
    text.push_str(",failure\n");
    for r in records {
        text.push_str(&format!(
            "{},{},{},{}",
            r.sample,
            r.controller,
            if r.failure.is_some() { "failed" } else { "ok" },
            r.rmse
        ));
        for v in &r.values {
            text.push_str(&format!(",{v}"));
        }
        for j in 0..dof {
            text.push_str(&format!(
                ",{}",
                r.rmse_q.get(j).copied().unwrap_or(f64::NAN)
            ));
        }
        for j in 0..dof {
            text.push_str(&format!(
                ",{}",
                r.rms_tau.get(j).copied().unwrap_or(f64::NAN)
            ));
        }
        let f = one_field(r.failure.as_deref().unwrap_or(""));
        text.push_str(&format!(",{f}\n"));
    }
    crate::write_atomic(path, |w| w.write_all(text.as_bytes()))
}

/// Per-sample CSV read back: `(seed, samples, params, records)`. A file
/// that is missing or unreadable is [`SimError::Input`]; a malformed one
/// [`SimError::TraceFormat`] with its line.
pub fn read_records_csv(path: &Path) -> Result<(u64, usize, Vec<String>, Vec<Record>), SimError> {
    let text = std::fs::read_to_string(path).map_err(|e| SimError::input(path, e))?;
    let bad = |line: usize, reason: String| SimError::TraceFormat {
        path: path.to_path_buf(),
        line,
        reason,
    };
    let mut lines = text.lines();
    let meta = lines.next().ok_or_else(|| bad(1, "empty file".into()))?;
    let field = |name: &str| -> Result<u64, SimError> {
        meta.split_whitespace()
            .find_map(|w| w.strip_prefix(name))
            .and_then(|v| v.parse().ok())
            .ok_or_else(|| bad(1, format!("missing `{name}` in the `# sim sweep` line")))
    };
    if !meta.starts_with("# sim sweep ") {
        return Err(bad(1, "not a `sim sweep` sample file".into()));
    }
    let seed = field("seed=")?;
    let samples = usize::try_from(field("samples=")?).map_err(|_| bad(1, "samples".into()))?;
    let header: Vec<&str> = lines
        .next()
        .ok_or_else(|| bad(2, "missing header".into()))?
        .split(',')
        .collect();
    let nq = header.iter().filter(|h| h.starts_with("rmse_q")).count();
    let nt = header.iter().filter(|h| h.starts_with("rms_tau")).count();
    if header.len() < 5 || header[..4] != ["sample", "controller", "status", "rmse"] || nq != nt {
        return Err(bad(2, "unexpected header".into()));
    }
    let np = header.len() - 5 - nq - nt;
    let params: Vec<String> = header[4..4 + np].iter().map(|s| (*s).to_owned()).collect();
    let mut records = Vec::new();
    for (i, l) in lines.enumerate() {
        let ln = i + 3;
        let cols: Vec<&str> = l.split(',').collect();
        if cols.len() != header.len() {
            return Err(bad(
                ln,
                format!("{} columns, header has {}", cols.len(), header.len()),
            ));
        }
        let num = |s: &str| {
            s.parse::<f64>()
                .map_err(|_| bad(ln, format!("`{s}` is not a number")))
        };
        let sample = cols[0]
            .parse()
            .map_err(|_| bad(ln, format!("`{}` is not a sample index", cols[0])))?;
        let failed = match cols[2] {
            "ok" => false,
            "failed" => true,
            s => return Err(bad(ln, format!("status `{s}`"))),
        };
        let values = cols[4..4 + np]
            .iter()
            .map(|s| num(s))
            .collect::<Result<_, _>>()?;
        let rq: Vec<f64> = cols[4 + np..4 + np + nq]
            .iter()
            .map(|s| num(s))
            .collect::<Result<_, _>>()?;
        let rt: Vec<f64> = cols[4 + np + nq..4 + np + 2 * nq]
            .iter()
            .map(|s| num(s))
            .collect::<Result<_, _>>()?;
        records.push(Record {
            sample,
            controller: cols[1].to_owned(),
            values,
            rmse: num(cols[3])?,
            rmse_q: if failed { Vec::new() } else { rq },
            rms_tau: if failed { Vec::new() } else { rt },
            failure: failed.then(|| cols[header.len() - 1].to_owned()),
        });
    }
    Ok((seed, samples, params, records))
}

/// Merges shard files into one summary; they must share seed, sample count
/// and parameters, contain no record twice and together cover every sample.
pub fn merge(paths: &[&Path]) -> Result<SweepSummary, SimError> {
    let mut all = Vec::new();
    let mut meta: Option<(u64, usize, Vec<String>)> = None;
    for p in paths {
        let (seed, samples, params, recs) = read_records_csv(p)?;
        match &meta {
            None => meta = Some((seed, samples, params)),
            Some(m) if *m == (seed, samples, params.clone()) => {}
            Some(_) => {
                return Err(SimError::invalid(
                    p.display().to_string(),
                    "seed, sample count or parameters differ from the first file",
                ));
            }
        }
        all.extend(recs);
    }
    let (seed, samples, params) =
        meta.ok_or_else(|| SimError::invalid("merge", "no files given"))?;
    let mut keys: Vec<(usize, &str)> = all
        .iter()
        .map(|r| (r.sample, r.controller.as_str()))
        .collect();
    keys.sort_unstable();
    if let Some(w) = keys.windows(2).find(|w| w[0] == w[1]) {
        return Err(SimError::invalid(
            "merge",
            format!("sample {} of `{}` appears twice", w[0].0, w[0].1),
        ));
    }
    let mut seen = vec![false; samples];
    for r in &all {
        if let Some(s) = seen.get_mut(r.sample) {
            *s = true;
        } else {
            return Err(SimError::invalid(
                "merge",
                format!("sample {} is outside 0..{samples}", r.sample),
            ));
        }
    }
    if let Some(m) = seen.iter().position(|s| !s) {
        return Err(SimError::invalid(
            "merge",
            format!("sample {m} is missing (a shard not given?)"),
        ));
    }
    Ok(summarize(seed, &params, &all))
}

/// Runs a sweep with a progress counter and writes `DIR/samples[-shard-i-of-n].csv`
/// and (for an unsharded sweep) `DIR/summary.json` and `DIR/boxplot.svg`;
/// returns the summary of the records run and the CSV path.
pub fn run_sweep_to_dir(
    scn: &Scenario,
    opts: &SweepOptions,
    dir: &Path,
    tick: &(dyn Fn() + Sync),
) -> Result<(SweepSummary, std::path::PathBuf), SimError> {
    std::fs::create_dir_all(dir).map_err(|e| SimError::io(dir, e))?;
    let records = run_sweep(scn, opts, tick)?;
    let sw = scn.sweep.as_ref().expect("checked by run_sweep");
    let params: Vec<String> = sw.params.iter().map(|p| p.key.clone()).collect();
    let name = if opts.shard.count == 1 {
        "samples.csv".to_owned()
    } else {
        format!(
            "samples-shard-{}-of-{}.csv",
            opts.shard.index, opts.shard.count
        )
    };
    let csv = dir.join(name);
    write_records_csv(&csv, opts, &params, scn.dof(), &records)?;
    let summary = summarize(opts.seed, &params, &records);
    if opts.shard.count == 1 {
        crate::write_json(&dir.join("summary.json"), &summary)?;
        crate::plot::boxplot::sweep_boxplot(
            &records,
            &format!(
                "RMSE over {} Monte Carlo samples (seed {})",
                opts.samples, opts.seed
            ),
            &dir.join("boxplot.svg"),
        )?;
    }
    Ok((summary, csv))
}

/// A shared counter for progress reporting from rayon workers.
#[derive(Debug, Default)]
pub struct Counter(AtomicUsize);

impl Counter {
    /// Adds one and returns the new count.
    pub fn bump(&self) -> usize {
        self.0.fetch_add(1, Ordering::Relaxed) + 1
    }
}

/// `sim sweep`: runs the sweep with a progress bar (drawn as `progress`
/// says; never with `quiet`) on `threads` threads (all cores when `None`)
/// and writes its files into `out`.
pub fn cli_sweep(
    scenario: &Path,
    opts: &SweepOptions,
    threads: Option<usize>,
    out: &Path,
    quiet: bool,
    progress: crate::cli::ProgressMode,
) -> Result<(), SimError> {
    let scn = Scenario::load(scenario)?;
    let sw = scn
        .sweep
        .as_ref()
        .ok_or_else(|| SimError::invalid("sweep", "the scenario has no [sweep] table"))?;
    let jobs = opts.shard.range(opts.samples).len() * controllers(&scn, sw).len();
    let mode = if quiet {
        crate::cli::ProgressMode::Never
    } else {
        progress
    };
    let bar = crate::cli::Progress::new(
        mode,
        jobs as u64,
        "sweep [{bar:40}] {pos}/{len} runs ({eta})",
    );
    let tick = || bar.inc();
    let work = || run_sweep_to_dir(&scn, opts, out, &tick);
    let (summary, csv) = match threads {
        Some(0) => return Err(SimError::invalid("--threads", "must be at least 1")),
        Some(t) => rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .map_err(|e| SimError::invalid("--threads", e.to_string()))?
            .install(work)?,
        None => work()?,
    };
    bar.finish();
    if !quiet {
        eprintln!("wrote {}", csv.display());
    }
    print_summary(&summary);
    Ok(())
}

/// `sim merge`: the summary of shard files, printed and written to
/// `out/summary.json` when `out` is given.
pub fn cli_merge(files: &[std::path::PathBuf], out: Option<&Path>) -> Result<(), SimError> {
    let paths: Vec<&Path> = files.iter().map(std::path::PathBuf::as_path).collect();
    let summary = merge(&paths)?;
    if let Some(dir) = out {
        std::fs::create_dir_all(dir).map_err(|e| SimError::io(dir, e))?;
        crate::write_json(&dir.join("summary.json"), &summary)?;
        let mut records = Vec::new();
        for p in &paths {
            records.extend(read_records_csv(p)?.3);
        }
        records.sort_by_key(|r| r.sample);
        crate::plot::boxplot::sweep_boxplot(
            &records,
            &format!(
                "RMSE over {} Monte Carlo samples (seed {})",
                summary.samples, summary.seed
            ),
            &dir.join("boxplot.svg"),
        )?;
    }
    print_summary(&summary);
    Ok(())
}

fn print_summary(s: &SweepSummary) {
    let f = |v: Option<f64>| v.map_or_else(|| "-".to_owned(), |x| format!("{x:.4e}"));
    println!(
        "{} samples, seed {}, {} failed runs",
        s.samples, s.seed, s.failure_count
    );
    println!(
        "{:<16} {:>6} {:>8} {:>11} {:>11} {:>11} {:>11}",
        "controller", "ok", "failed", "mean_rmse", "median", "p95", "worst"
    );
    for c in &s.controllers {
        println!(
            "{:<16} {:>6} {:>8} {:>11} {:>11} {:>11} {:>11}",
            c.controller,
            c.ok,
            c.failures,
            f(c.mean_rmse),
            f(c.median_rmse),
            f(c.p95_rmse),
            f(c.worst_rmse)
        );
    }
}
