//! The per-sample CSV of a sweep: written by `sim sweep`, read back and
//! merged by `sim merge`.

use std::path::{Path, PathBuf};

use crate::SimError;
use crate::atomic::write_atomic;
use crate::build::{Record, Shard, SweepOptions, SweepSummary, one_field, summarize};
use crate::spec::Scenario;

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
    write_atomic(path, |w| w.write_all(text.as_bytes()))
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
                return Err(SimError::InvalidOption {
                    option: "files",
                    reason: format!(
                        "`{}`: seed, sample count or parameters differ from the first file",
                        p.display()
                    ),
                });
            }
        }
        all.extend(recs);
    }
    let (seed, samples, params) = meta.ok_or_else(|| SimError::InvalidOption {
        option: "files",
        reason: "no files to merge".to_owned(),
    })?;
    let mut keys: Vec<(usize, &str)> = all
        .iter()
        .map(|r| (r.sample, r.controller.as_str()))
        .collect();
    keys.sort_unstable();
    if let Some(w) = keys.windows(2).find(|w| w[0] == w[1]) {
        return Err(SimError::InvalidOption {
            option: "files",
            reason: format!("sample {} of `{}` appears twice", w[0].0, w[0].1),
        });
    }
    let mut seen = vec![false; samples];
    for r in &all {
        if let Some(s) = seen.get_mut(r.sample) {
            *s = true;
        } else {
            return Err(SimError::InvalidOption {
                option: "files",
                reason: format!("sample {} is outside 0..{samples}", r.sample),
            });
        }
    }
    if let Some(m) = seen.iter().position(|s| !s) {
        return Err(SimError::InvalidOption {
            option: "files",
            reason: format!("sample {m} is missing (a shard not given?)"),
        });
    }
    Ok(summarize(seed, &params, &all))
}

/// Writes the files of a sweep (or of one shard) of `scn` into `dir`:
/// `samples.csv` (`samples-shard-I-of-N.csv` for a shard) and, for a whole
/// sweep, `summary.json` and `boxplot.svg`. Returns the summary of
/// `records` and the CSV path.
pub fn write_sweep_files(
    scn: &Scenario,
    opts: &SweepOptions,
    records: &[Record],
    dir: &Path,
) -> Result<(SweepSummary, PathBuf), SimError> {
    super::create_dir(dir)?;
    let params = scn.sweep.as_ref().map_or_else(Vec::new, |sw| {
        sw.params.iter().map(|p| p.key.clone()).collect()
    });
    let name = if opts.shard.count == 1 {
        "samples.csv".to_owned()
    } else {
        format!(
            "samples-shard-{}-of-{}.csv",
            opts.shard.index, opts.shard.count
        )
    };
    let csv = dir.join(name);
    write_records_csv(&csv, opts, &params, scn.dof(), records)?;
    let summary = summarize(opts.seed, &params, records);
    if opts.shard.count == 1 {
        write_summary_files(&summary, records, opts.samples, dir)?;
    }
    Ok((summary, csv))
}

/// Writes `dir/summary.json` and `dir/boxplot.svg` (titled with `samples`)
/// of a sweep summary and its records.
pub fn write_summary_files(
    summary: &SweepSummary,
    records: &[Record],
    samples: usize,
    dir: &Path,
) -> Result<(), SimError> {
    super::write_json(&dir.join("summary.json"), summary)?;
    crate::plot::boxplot::sweep_boxplot(
        records,
        &format!(
            "RMSE over {} Monte Carlo samples (seed {})",
            samples, summary.seed
        ),
        &dir.join("boxplot.svg"),
    )
}
