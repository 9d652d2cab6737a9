//! The `sim` command line, as a library function so that tests can drive it
//! in-process; `src/main.rs` is a thin wrapper. This crate is the only one
//! with a terminal: argument parsing, progress bars, printed tables, exit
//! codes. Everything it runs is the `sim` library.
//!
//! Exit codes:
//!
//! | code | meaning |
//! |---|---|
//! | `0` | success |
//! | `2` | bad input: a command-line error, or an input file (scenario, trace CSV, sweep shard) that is missing, unreadable or malformed |
//! | `3` | a run failed (divergence, integrator or controller error); `sim run` and `sim compare` run every controller and exit `3` if any failed |
//! | `1` | an output could not be written (an `--out` directory that cannot be created, a full disk), or another i/o error |
//!
//! Progress bars (`--progress auto|always|never`): `auto` draws on a
//! terminal once the work has taken more than a second; `always` draws from
//! the start, in place on a terminal and otherwise as one plain line per
//! second (for logs and tests); `--quiet` implies `never`.

mod progress;
mod sweep;

use std::path::{Path, PathBuf};

use clap::{Parser, Subcommand};
use sim::io::create_dir;
use sim::{ErrorKind, Experiment, RunOptions, RunOutput, Scenario, SimError};

use progress::Progress;
pub use progress::ProgressMode;

/// The one default output directory of every command that writes files
/// (`run`, `plot`, `sweep`): their file names do not collide, so that
/// `sim run S` then `sim plot sim-out/NAME.csv` leaves the figures beside
/// the trace.
pub const DEFAULT_OUT: &str = "sim-out";

/// The outcome of one controller's run among several: its name, and its
/// output or why it failed.
type Outcome = (String, Result<RunOutput, SimError>);

/// Why the `sim` command failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CliError {
    /// Loading, running or writing failed.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// A command-line value is unusable.
    #[error("option `{option}`: {reason}")]
    Usage {
        /// The option.
        option: &'static str,
        /// Why.
        reason: String,
    },
    /// Some of several runs failed (`sim run`, `sim compare`); each failure
    /// was reported with its run, and the other runs completed.
    #[error("{} of {total} runs failed: {}", failed.len(), failed.join(", "))]
    RunsFailed {
        /// The names of the failed runs, in scenario order.
        failed: Vec<String>,
        /// How many runs there were.
        total: usize,
    },
}

impl CliError {
    /// The exit code: `2` bad input (command line, or an input file that is
    /// missing, unreadable or malformed), `3` a failed run, `1` an output
    /// that could not be written.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Usage { .. } => 2,
            Self::RunsFailed { .. } => 3,
            Self::Sim(e) => exit_code(e),
        }
    }
}

/// The exit code for a library error ([`CliError::exit_code`]).
pub fn exit_code(e: &SimError) -> u8 {
    match e.kind() {
        ErrorKind::BadInput => 2,
        ErrorKind::RunFailed => 3,
        _ => 1,
    }
}

/// Closed-loop simulation of manipulator controllers (Guan, Lin et al. 2018).
///
/// Exit codes: 0 success; 2 bad input (command line, or a scenario, trace or
/// shard file that is missing, unreadable or malformed); 3 a run failed
/// (divergence, integrator or controller error; `run` and `compare` run every
/// controller and exit 3 if any failed); 1 an output could not be written
/// (e.g. an --out directory that cannot be created) or other i/o.
#[derive(Debug, Parser)]
#[command(name = "sim", version, propagate_version = true)]
struct Cli {
    /// No progress bars and no informational output on stderr.
    #[arg(long, short, global = true)]
    quiet: bool,
    /// When to draw progress bars on stderr: `auto` (on a terminal, for work
    /// taking over a second), `always` (from the start; plain lines when
    /// stderr is not a terminal), `never`.
    #[arg(long, global = true, value_name = "WHEN", conflicts_with = "quiet")]
    progress: Option<ProgressMode>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run one controller (or every controller) of a scenario and write its
    /// trace (`NAME.csv`) and metrics summary (`NAME.json`); a run that fails
    /// keeps `NAME.partial.csv`, the others still run (exit 3 if any failed).
    Run {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Controller to run; every controller of the file when left out.
        #[arg(long, short)]
        controller: Option<String>,
        /// Output directory (created if missing; the same default as every
        /// command's).
        #[arg(long, short, default_value = DEFAULT_OUT)]
        out: PathBuf,
    },
    /// Run every controller of a scenario and print one table of metrics; a
    /// controller that fails gets a `FAILED: reason` row, the others still
    /// run (exit 3 if any failed).
    Compare {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Also write every trace and summary (the partial trace of a failed
        /// run), and `compare.json` (an entry per controller), here.
        #[arg(long, short)]
        out: Option<PathBuf>,
    },
    /// Draw the figures of trace CSVs written by `sim run`. One trace gets its
    /// own figures (`STEM-tracking`, `-torque`, `-lyapunov`,
    /// `-approximation`); several are overlaid on common axes
    /// (`compare-errors`, `compare-torque`, `compare-lyapunov`), with legends
    /// from the file stems. A failed run's `NAME.partial.csv` is drawn up to
    /// its last finite sample, with a warning on stderr (also with
    /// `--quiet`); a non-finite value in any other trace is bad input (exit 2).
    Plot {
        /// Trace files (CSV) written by `sim run`.
        #[arg(required = true, value_name = "TRACE")]
        traces: Vec<PathBuf>,
        /// Output directory for the figures (created if missing; the same
        /// default as every command's).
        #[arg(long, short, default_value = DEFAULT_OUT)]
        out: PathBuf,
    },
    /// Monte Carlo sweep: draw plant parameters, disturbances and initial
    /// states from the scenario's `[sweep]` table and run every sample in
    /// parallel; writes `samples.csv` (per-sample metrics) and `summary.json`.
    Sweep {
        /// Scenario file (TOML) with a `[sweep]` table.
        scenario: PathBuf,
        /// Number of samples of the whole sweep (at least 1).
        #[arg(long, short = 'n', value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..))]
        samples: usize,
        /// Master seed.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Run only shard `i/n` (0-based; merge the shards with `sim merge`).
        #[arg(long, value_name = "I/N")]
        shard: Option<sim::build::Shard>,
        /// Worker threads (default: every core).
        #[arg(long, short = 'j')]
        threads: Option<usize>,
        /// Output directory (created if missing; the same default as every
        /// command's).
        #[arg(long, short, default_value = DEFAULT_OUT)]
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
    /// Write a scenario for a URDF arm: a minimum-jerk reference inside the
    /// URDF's limits and every controller, with the gains, learning rates
    /// and input ranges derived by the rules of the shipped arm scenarios
    /// (`sim::spec::arm`); `sim compare FILE` then runs it.
    Init {
        /// The URDF file.
        urdf: PathBuf,
        /// The link fixed to the ground (default: the single root link).
        #[arg(long)]
        base: Option<String>,
        /// The last link of the chain (default: the end of the chain, when
        /// the tree below the base has one).
        #[arg(long)]
        tip: Option<String>,
        /// Hold a joint at a position, `JOINT=POSITION` (rad or m; repeat
        /// for more); joints off the base-to-tip path are locked at 0 unless
        /// given.
        #[arg(long = "lock", value_name = "JOINT=POSITION")]
        locked: Vec<String>,
        /// The scenario file to write (the URDF's path in it is relative to
        /// this file).
        #[arg(long, short)]
        out: PathBuf,
        /// Overwrite the file if it exists.
        #[arg(long)]
        force: bool,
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
    main_with_args_to(args, &mut std::io::stdout(), &mut std::io::stderr())
}

/// [`main_with_args`] with the argument parser's text (help, version, usage
/// errors) written to `out` (help, version) and `err` (usage errors, and the
/// final `sim: error: …` line) instead of the process's streams, for callers
/// that capture it (tests, embedding programs). The commands' own output
/// still goes through `println!`/`eprintln!`.
///
/// ```
/// let (mut out, mut err) = (Vec::new(), Vec::new());
/// assert_eq!(sim_cli::main_with_args_to(["sim", "frobnicate"], &mut out, &mut err), 2);
/// assert!(String::from_utf8(err).unwrap().contains("frobnicate"));
/// ```
pub fn main_with_args_to<I, T>(
    args: I,
    out: &mut dyn std::io::Write,
    err: &mut dyn std::io::Write,
) -> u8
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(c) => c,
        Err(e) => {
            // Help and version go to `out` with 0; usage errors to `err`
            // with 2.
            let text = e.render().to_string();
            return if e.use_stderr() {
                let _ = write!(err, "{text}");
                2
            } else {
                let _ = write!(out, "{text}");
                0
            };
        }
    };
    match execute(&cli) {
        Ok(()) => 0,
        Err(e) => {
            let _ = writeln!(err, "sim: error: {e}");
            e.exit_code()
        }
    }
}

/// `sim init`: derives the arm's scenario, writes it to `out` and reads it
/// back.
fn init(
    urdf: &Path,
    base: &Option<String>,
    tip: &Option<String>,
    locked: &[String],
    out: &Path,
    force: bool,
    quiet: bool,
) -> Result<(), CliError> {
    let mut options = robot_dynamics::UrdfOptions {
        base: base.clone(),
        tip: tip.clone(),
        ..Default::default()
    };
    for l in locked {
        let (joint, value) = l.split_once('=').ok_or_else(|| CliError::Usage {
            option: "--lock",
            reason: format!("`{l}` is not JOINT=POSITION"),
        })?;
        let position: f64 = value
            .trim()
            .parse()
            .ok()
            .filter(|p: &f64| p.is_finite())
            .ok_or_else(|| CliError::Usage {
                option: "--lock",
                reason: format!("`{value}` (joint `{joint}`) is not a finite number"),
            })?;
        options.locked.insert(joint.trim().to_owned(), position);
    }
    if out.exists() && !force {
        return Err(CliError::Usage {
            option: "--out",
            reason: format!("`{}` exists (pass --force to overwrite it)", out.display()),
        });
    }
    let arm = sim::spec::arm::ArmScenario::from_urdf_file(urdf, options)?;
    let back = sim::io::write_arm_scenario(&arm, out, force)?;
    if !quiet {
        println!(
            "wrote {} ({} joints, `{}` -> `{}`, controllers: {}); run `sim compare {}`",
            out.display(),
            back.dof(),
            back.plant
                .model
                .urdf()
                .map_or("?", |u| u.chain().base.as_str()),
            back.plant
                .model
                .urdf()
                .map_or("?", |u| u.chain().tip.as_str()),
            back.controller_names().join(", "),
            out.display()
        );
    }
    Ok(())
}

fn samples(s: &Scenario) -> u64 {
    s.intervals() as u64 + 1
}

/// Runs `names` one after the other with one progress bar over all of them.
/// Every controller is run, also after one has failed; a run that stops
/// early keeps its partial trace in `partial_dir`.
fn run_all(
    scn: &Scenario,
    names: &[String],
    mode: ProgressMode,
    partial_dir: Option<&Path>,
    quiet: bool,
) -> Vec<Outcome> {
    let per = samples(scn);
    let total = per * names.len() as u64;
    let progress = Progress::new(
        mode,
        total,
        "{prefix:>16} [{bar:40}] {pos}/{len} samples ({eta})",
    );
    let mut out = Vec::with_capacity(names.len());
    for (i, name) in names.iter().enumerate() {
        progress.set_prefix(name);
        let base = per * i as u64;
        let mut tick = |k: usize, _: usize| progress.set_position(base + k as u64);
        let r = Experiment::new(scn)
            .run(name, RunOptions::new().progress(&mut tick))
            .and_then(|run| keep_files(scn, run, partial_dir, quiet, &progress));
        out.push((name.clone(), r));
    }
    progress.finish();
    out
}

/// Writes what a run leaves beside its outputs in `dir` (the saturation
/// count under `faults.torque_limit`, the partial trace of a run that
/// stopped early) and returns the completed run or why it stopped.
fn keep_files(
    scn: &Scenario,
    run: sim::Run,
    dir: Option<&Path>,
    quiet: bool,
    progress: &Progress,
) -> Result<RunOutput, SimError> {
    let Some(dir) = dir else {
        return run.completed();
    };
    if let Some(limit) = scn.faults.as_ref().and_then(|f| f.torque_limit.as_ref()) {
        run.write_saturation(dir, limit)?;
    }
    if let Some(path) = run.write_partial(dir)?
        && !quiet
    {
        progress.suspend(|| {
            eprintln!("wrote the trace up to the failure to {}", path.display());
        });
    }
    run.completed()
}

/// The error to exit with after `outcomes`: `None` when every run
/// succeeded; an error that is not a failed run (an output that could not
/// be written) first; otherwise [`SimError::RunsFailed`] (exit code 3).
fn outcome_error(outcomes: Vec<Outcome>) -> Option<CliError> {
    let total = outcomes.len();
    let mut failed = Vec::new();
    let mut other = None;
    for (name, r) in outcomes {
        if let Err(e) = r {
            if e.kind() != ErrorKind::RunFailed && other.is_none() {
                other = Some(CliError::Sim(e));
            }
            failed.push(name);
        }
    }
    other.or_else(|| (!failed.is_empty()).then_some(CliError::RunsFailed { failed, total }))
}

/// Writes the trace and summary of every successful run into `dir`.
fn write_outputs(outcomes: &[Outcome], dir: &Path, quiet: bool) -> Result<(), SimError> {
    create_dir(dir)?;
    for o in outcomes.iter().filter_map(|(_, r)| r.as_ref().ok()) {
        let (csv, json) = o.write_files(dir)?;
        if !quiet {
            eprintln!("wrote {} and {}", csv.display(), json.display());
        }
    }
    Ok(())
}

/// One entry of `compare.json`: the [`sim::Summary`] of a run, or the
/// reason it failed.
#[derive(Debug, serde::Serialize)]
struct CompareEntry<'a> {
    controller: &'a str,
    #[serde(skip_serializing_if = "Option::is_none")]
    metrics: Option<&'a sim::Metrics>,
    #[serde(skip_serializing_if = "Option::is_none")]
    failure: Option<String>,
}

fn fmt_opt(v: Option<f64>) -> String {
    v.map_or_else(|| "never".to_owned(), |x| format!("{x:.3}"))
}

/// The comparison table on stdout: a row of metrics per successful run and
/// `FAILED: reason` for each failed one, in scenario order.
fn print_table(outcomes: &[Outcome]) {
    let n = outcomes
        .iter()
        .find_map(|(_, r)| r.as_ref().ok())
        .map_or(0, |o| o.metrics.rmse_q.len());
    let mut header = format!("{:<16}", "controller");
    for j in 1..=n {
        header += &format!(" {:>11}", format!("rmse_q{j}"));
    }
    for j in 1..=n {
        header += &format!(" {:>11}", format!("rmse_dq{j}"));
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
    for (name, r) in outcomes {
        let o = match r {
            Ok(o) => o,
            Err(e) => {
                println!("{name:<16} FAILED: {e}");
                continue;
            }
        };
        let m = &o.metrics;
        let mut line = format!("{:<16}", o.controller);
        for v in &m.rmse_q {
            line += &format!(" {v:>11.3e}");
        }
        for v in &m.rmse_dq {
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

fn execute(cli: &Cli) -> Result<(), CliError> {
    // clap misses the conflict when `--quiet` comes before the subcommand
    // and `--progress` after it.
    if cli.quiet && cli.progress.is_some() {
        return Err(CliError::Usage {
            option: "--progress",
            reason: "cannot be combined with --quiet".to_owned(),
        });
    }
    let mode = if cli.quiet {
        ProgressMode::Never
    } else {
        cli.progress.unwrap_or_default()
    };
    match &cli.command {
        Command::Init {
            urdf,
            base,
            tip,
            locked,
            out,
            force,
        } => init(urdf, base, tip, locked, out, *force, cli.quiet),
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
            // Fail fast on an unusable output directory, before any run.
            create_dir(out)?;
            let outcomes = run_all(&scn, &names, mode, Some(out), cli.quiet);
            for (name, r) in &outcomes {
                if let Err(e) = r {
                    eprintln!("sim: {name}: {e}");
                }
            }
            write_outputs(&outcomes, out, cli.quiet)?;
            outcome_error(outcomes).map_or(Ok(()), Err)
        }
        Command::Compare { scenario, out } => {
            let scn = Scenario::load(scenario)?;
            if let Some(dir) = out {
                create_dir(dir)?;
            }
            let outcomes = run_all(
                &scn,
                &scn.controller_names(),
                mode,
                out.as_deref(),
                cli.quiet,
            );
            print_table(&outcomes);
            if let Some(dir) = out {
                write_outputs(&outcomes, dir, cli.quiet)?;
                let entries: Vec<CompareEntry<'_>> = outcomes
                    .iter()
                    .map(|(name, r)| CompareEntry {
                        controller: name,
                        metrics: r.as_ref().ok().map(|o| &o.metrics),
                        failure: r.as_ref().err().map(ToString::to_string),
                    })
                    .collect();
                let path = dir.join("compare.json");
                sim::write_json(&path, &entries)?;
                if !cli.quiet {
                    eprintln!("wrote {}", path.display());
                }
            }
            outcome_error(outcomes).map_or(Ok(()), Err)
        }
        Command::Sweep {
            scenario,
            samples,
            seed,
            shard,
            threads,
            out,
        } => {
            let shard = shard.unwrap_or(sim::build::Shard::ALL);
            let opts = sim::build::SweepOptions {
                samples: *samples,
                seed: *seed,
                shard,
            };
            sweep::cli_sweep(scenario, &opts, *threads, out, cli.quiet, mode)
        }
        Command::Merge { files, out } => sweep::cli_merge(files, out.as_deref()),
        Command::Plot { traces, out } => {
            // Read every input first: a missing or bad trace is bad input
            // and creates no output directory.
            let files = traces
                .iter()
                .map(|p| sim::plot::read_trace_file(p))
                .collect::<Result<Vec<_>, _>>()?;
            for f in &files {
                if let Some((bad, total)) = &f.truncated {
                    eprintln!(
                        "sim: warning: {}: drawn up to its last finite sample, t = {} s \
                         ({} of {total} samples; column `{}` is not finite at line {})",
                        f.path.display(),
                        f.trace.t[f.trace.len() - 1],
                        f.trace.len(),
                        bad.column,
                        bad.line()
                    );
                }
            }
            if let Some(f) = files.iter().find(|f| f.trace.dof != files[0].trace.dof) {
                return Err(SimError::TraceFormat {
                    path: f.path.clone(),
                    line: 1,
                    reason: format!(
                        "{} joints, but `{}` has {}: overlaid traces need the same joints",
                        f.trace.dof,
                        files[0].path.display(),
                        files[0].trace.dof
                    ),
                }
                .into());
            }
            create_dir(out)?;
            let written = if let [f] = files.as_slice() {
                sim::plot::run_figures(&f.trace, &f.label, &f.label, out)?
            } else {
                // Legends from the file stems; the paths as given where
                // two stems are the same.
                let unique = files
                    .iter()
                    .all(|f| files.iter().filter(|g| g.label == f.label).count() == 1);
                let labels: Vec<String> = files
                    .iter()
                    .map(|f| {
                        if unique {
                            f.label.clone()
                        } else {
                            f.path.display().to_string()
                        }
                    })
                    .collect();
                let runs: Vec<sim::plot::Labelled<'_>> = files
                    .iter()
                    .zip(&labels)
                    .map(|(f, l)| sim::plot::Labelled::new(l, &f.trace))
                    .collect();
                sim::plot::comparison_figures(&runs, "compare", out)?
            };
            if !cli.quiet {
                for f in written {
                    eprintln!("wrote {}", f.display());
                }
            }
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quiet_conflicts_with_progress_and_implies_never() {
        let parse = |args: &[&str]| Cli::try_parse_from(args);
        let c = parse(&["sim", "check", "x.toml", "--progress", "always"]).unwrap();
        assert_eq!(c.progress, Some(ProgressMode::Always));
        let c = parse(&["sim", "--quiet", "check", "x.toml"]).unwrap();
        assert!(c.quiet && c.progress.is_none());
        assert!(parse(&["sim", "check", "x.toml", "-q", "--progress", "never"]).is_err());
        // Split around the subcommand, clap lets it through; execute refuses.
        let c = parse(&["sim", "-q", "check", "x.toml", "--progress", "never"]).unwrap();
        assert_eq!(execute(&c).map_err(|e| e.exit_code()).unwrap_err(), 2);
        assert!(parse(&["sim", "check", "x.toml", "--progress", "often"]).is_err());
    }
}
