//! `sim sweep` and `sim merge`.

use std::path::{Path, PathBuf};

use sim::build::{Record, SweepOptions, SweepSummary, job_count};
use sim::io::{create_dir, merge, read_records_csv, write_summary_files, write_sweep_files};
use sim::{Scenario, SimError};

use crate::CliError;
use crate::progress::{Progress, ProgressMode};

fn run_sweep_to_dir(
    scn: &Scenario,
    opts: &SweepOptions,
    dir: &Path,
    tick: &(dyn Fn() + Sync),
) -> Result<(SweepSummary, PathBuf), SimError> {
    create_dir(dir)?;
    let records = sim::sweep(scn, opts, tick)?;
    write_sweep_files(scn, opts, &records, dir)
}

/// `sim sweep`: runs the sweep with a progress bar (drawn as `progress`
/// says; never with `quiet`) on `threads` threads (all cores when `None`)
/// and writes its files into `out`.
pub(crate) fn cli_sweep(
    scenario: &Path,
    opts: &SweepOptions,
    threads: Option<usize>,
    out: &Path,
    quiet: bool,
    progress: ProgressMode,
) -> Result<(), CliError> {
    let scn = Scenario::load(scenario)?;
    let jobs = job_count(&scn, opts)?;
    let mode = if quiet { ProgressMode::Never } else { progress };
    let bar = Progress::new(
        mode,
        jobs as u64,
        "sweep [{bar:40}] {pos}/{len} runs ({eta})",
    );
    let tick = || bar.inc();
    let work = || run_sweep_to_dir(&scn, opts, out, &tick);
    let (summary, csv) = match threads {
        Some(0) => {
            return Err(CliError::Usage {
                option: "--threads",
                reason: "must be at least 1".to_owned(),
            });
        }
        Some(t) => rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .map_err(|e| CliError::Usage {
                option: "--threads",
                reason: e.to_string(),
            })?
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
pub(crate) fn cli_merge(files: &[PathBuf], out: Option<&Path>) -> Result<(), CliError> {
    let paths: Vec<&Path> = files.iter().map(PathBuf::as_path).collect();
    let summary = merge(&paths)?;
    if let Some(dir) = out {
        create_dir(dir)?;
        let mut records: Vec<Record> = Vec::new();
        for p in &paths {
            records.extend(read_records_csv(p)?.3);
        }
        records.sort_by_key(|r| r.sample);
        write_summary_files(&summary, &records, summary.samples, dir)?;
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
