//! The `sim` command line, as a library function so that tests can drive it
//! in-process; `src/bin/sim.rs` is a thin wrapper.
//!
//! Exit codes: `0` success, `2` bad input (command line, scenario file,
//! trace file), `3` a run failed (divergence, integrator or controller
//! error), `1` other i/o.

use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use crate::{RunOutput, Scenario, SimError};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// Closed-loop simulation of manipulator controllers (Guan, Lin et al. 2018).
///
/// Exit codes: 0 success, 2 bad input (command line, scenario, trace file),
/// 3 a run failed (divergence, integrator or controller error), 1 other i/o.
#[derive(Debug, Parser)]
#[command(name = "sim", version, propagate_version = true)]
struct Cli {
    /// No progress bars and no informational output on stderr.
    #[arg(long, short, global = true)]
    quiet: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run one controller (or every controller) of a scenario and write its
    /// trace (`NAME.csv`) and metrics summary (`NAME.json`).
    Run {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Controller to run; every controller of the file when left out.
        #[arg(long, short)]
        controller: Option<String>,
        /// Output directory (created if missing).
        #[arg(long, short, default_value = "sim-out")]
        out: PathBuf,
    },
    /// Run every controller of a scenario and print one table of metrics.
    Compare {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Also write every trace and summary, and `compare.json`, here.
        #[arg(long, short)]
        out: Option<PathBuf>,
    },
    /// Draw the figures of a trace CSV written by `sim run`.
    Plot {
        /// Trace file (CSV) written by `sim run`.
        trace: PathBuf,
        /// Output directory for the figures (created if missing).
        #[arg(long, short, default_value = "sim-figures")]
        out: PathBuf,
    },
    /// Monte Carlo sweep: draw plant parameters, disturbances and initial
    /// states from the scenario's `[sweep]` table and run every sample in
    /// parallel; writes `samples.csv` (per-sample metrics) and `summary.json`.
    Sweep {
        /// Scenario file (TOML) with a `[sweep]` table.
        scenario: PathBuf,
        /// Number of samples of the whole sweep.
        #[arg(long, short = 'n')]
        samples: usize,
        /// Master seed.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Run only shard `i/n` (0-based; merge the shards with `sim merge`).
        #[arg(long)]
        shard: Option<String>,
        /// Worker threads (default: every core).
        #[arg(long, short = 'j')]
        threads: Option<usize>,
        /// Output directory (created if missing).
        #[arg(long, short, default_value = "sim-sweep")]
        out: PathBuf,
    },
    /// Merge the per-sample files of sweep shards into one summary.
    Merge {
        /// `samples*.csv` files written by `sim sweep --shard`.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Write `summary.json` here.
        #[arg(long, short)]
        out: Option<PathBuf>,
    },
    /// Validate a scenario file without running it.
    Check {
        /// Scenario file (TOML).
        scenario: PathBuf,
    },
}

/// Runs the `sim` command with `args` (the first item is the program name)
/// and returns its exit code; output goes to stdout and stderr.
pub fn main_with_args<I, T>(args: I) -> u8
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(c) => c,
        Err(e) => {
            // Help and version go to stdout with 0; usage errors exit with 2.
            let _ = e.print();
            return if e.use_stderr() { 2 } else { 0 };
        }
    };
    match execute(&cli) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("sim: error: {e}");
            e.exit_code()
        }
    }
}

/// A progress bar shown only once the work has taken more than a second,
/// and never with `--quiet`.
struct Progress {
    bar: ProgressBar,
    start: Instant,
    quiet: bool,
    shown: bool,
}

impl Progress {
    fn new(quiet: bool, total: u64, label: &str) -> Self {
        let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::hidden());
        bar.set_style(
            ProgressStyle::with_template("{prefix:>16} [{bar:40}] {pos}/{len} samples ({eta})")
                .expect("static template")
                .progress_chars("=> "),
        );
        bar.set_prefix(label.to_owned());
        Self {
            bar,
            start: Instant::now(),
            quiet,
            shown: false,
        }
    }

    fn set(&mut self, pos: u64) {
        if !self.quiet && !self.shown && self.start.elapsed() > Duration::from_secs(1) {
            self.bar.set_draw_target(ProgressDrawTarget::stderr());
            self.shown = true;
        }
        self.bar.set_position(pos);
    }

    fn finish(self) {
        self.bar.finish_and_clear();
    }
}

fn samples(s: &Scenario) -> u64 {
    (s.duration / s.sample_time).round() as u64 + 1
}

fn run_all(
    scn: &Scenario,
    names: &[String],
    quiet: bool,
    partial_dir: Option<&Path>,
) -> Result<Vec<RunOutput>, SimError> {
    let per = samples(scn);
    let total = per * names.len() as u64;
    let progress = RefCell::new(Progress::new(quiet, total, "simulating"));
    let mut out = Vec::with_capacity(names.len());
    for (i, name) in names.iter().enumerate() {
        progress.borrow().bar.set_prefix(name.clone());
        let base = per * i as u64;
        // Fail-safe: a run that stops early keeps its partial trace.
        out.push(crate::faults::run_checked(
            scn,
            name,
            partial_dir,
            &mut |k, _| {
                progress.borrow_mut().set(base + k as u64);
            },
        )?);
    }
    progress.into_inner().finish();
    Ok(out)
}

fn create_dir(dir: &Path) -> Result<(), SimError> {
    std::fs::create_dir_all(dir).map_err(|source| SimError::Io {
        path: dir.to_path_buf(),
        source,
    })
}

fn write_outputs(outputs: &[RunOutput], dir: &Path, quiet: bool) -> Result<(), SimError> {
    create_dir(dir)?;
    for o in outputs {
        let (csv, json) = o.write_files(dir)?;
        if !quiet {
            eprintln!("wrote {} and {}", csv.display(), json.display());
        }
    }
    Ok(())
}

fn fmt_opt(v: Option<f64>) -> String {
    v.map_or_else(|| "never".to_owned(), |x| format!("{x:.3}"))
}

fn print_table(outputs: &[RunOutput]) {
    let n = outputs.first().map_or(0, |o| o.metrics.rmse_q.len());
    let mut header = format!("{:<16}", "controller");
    for j in 1..=n {
        header += &format!(" {:>11}", format!("rmse_q{j}"));
    }
    for j in 1..=n {
        header += &format!(" {:>11}", format!("rmse_qd{j}"));
    }
    for j in 1..=n {
        header += &format!(" {:>11}", format!("max_e{j}"));
    }
    for j in 1..=n {
        header += &format!(" {:>10}", format!("rms_tau{j}"));
    }
    for j in 1..=n {
        header += &format!(" {:>10}", format!("tv_tau{j}"));
    }
    header += &format!(" {:>8}", "t_conv");
    println!("{header}");
    for o in outputs {
        let m = &o.metrics;
        let mut line = format!("{:<16}", o.controller);
        for v in &m.rmse_q {
            line += &format!(" {v:>11.3e}");
        }
        for v in &m.rmse_qd {
            line += &format!(" {v:>11.3e}");
        }
        for v in &m.max_error_after_settling {
            line += &format!(" {v:>11.3e}");
        }
        for v in &m.rms_tau {
            line += &format!(" {v:>10.3}");
        }
        for v in &m.tau_total_variation {
            line += &format!(" {v:>10.3}");
        }
        line += &format!(" {:>8}", fmt_opt(m.convergence_time));
        println!("{line}");
    }
}

fn execute(cli: &Cli) -> Result<(), SimError> {
    match &cli.command {
        Command::Check { scenario } => {
            let scn = Scenario::load(scenario)?;
            if !cli.quiet {
                println!(
                    "{}: ok ({} joints, {} samples, controllers: {})",
                    scenario.display(),
                    scn.dof(),
                    samples(&scn),
                    scn.controller_names().join(", ")
                );
            }
            Ok(())
        }
        Command::Run {
            scenario,
            controller,
            out,
        } => {
            let scn = Scenario::load(scenario)?;
            let names = match controller {
                Some(name) => vec![scn.controller(name)?.name.clone()],
                None => scn.controller_names(),
            };
            let outputs = run_all(&scn, &names, cli.quiet, Some(out))?;
            write_outputs(&outputs, out, cli.quiet)
        }
        Command::Compare { scenario, out } => {
            let scn = Scenario::load(scenario)?;
            let outputs = run_all(&scn, &scn.controller_names(), cli.quiet, out.as_deref())?;
            print_table(&outputs);
            if let Some(dir) = out {
                write_outputs(&outputs, dir, cli.quiet)?;
                let summary: Vec<_> = outputs.iter().map(crate::Summary::from).collect();
                let path = dir.join("compare.json");
                crate::write_json(&path, &summary)?;
                if !cli.quiet {
                    eprintln!("wrote {}", path.display());
                }
            }
            Ok(())
        }
        Command::Sweep {
            scenario,
            samples,
            seed,
            shard,
            threads,
            out,
        } => {
            let shard = match shard {
                Some(s) => crate::sweep::Shard::parse(s)?,
                None => crate::sweep::Shard::ALL,
            };
            let opts = crate::sweep::SweepOptions {
                samples: *samples,
                seed: *seed,
                shard,
            };
            crate::sweep::cli_sweep(scenario, &opts, *threads, out, cli.quiet)
        }
        Command::Merge { files, out } => crate::sweep::cli_merge(files, out.as_deref()),
        Command::Plot { trace, out } => {
            create_dir(out)?;
            let files = crate::plot::plot_trace_file(trace, out)?;
            if !cli.quiet {
                for f in files {
                    eprintln!("wrote {}", f.display());
                }
            }
            Ok(())
        }
    }
}
