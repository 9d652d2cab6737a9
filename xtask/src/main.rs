//! Project automation, run as `cargo xtask <command>` (alias in `.cargo/config.toml`).
//!
//! * `cargo xtask reproduce-paper [--check | --check-regression] [--bless]
//!   [--out DIR]` runs the paper's scenario for every controller, prints
//!   Table 1 side by side with the published values, draws Figs. 4–8 and the
//!   extra figures, and writes `report.md` and a self-contained
//!   `report.html`. `--check` exits non-zero on a regression against
//!   `xtask/expected-results.json` or when TFCMAC's RMSE is above the
//!   paper's under the paper's stated settings (the regression guard
//!   covers Table 1 and the report's errata diagnostic). `--check-regression` (CI)
//!   exits non-zero on a regression, a departure from the paper's stated
//!   settings, or a paper-bound or ranking verdict that differs from the one
//!   the expected results record; it prints both verdicts either way.
//! * `cargo xtask tune [--budget N] [--dry-run]` searches every scheme's free
//!   parameters with the same budget and objective, writes the choice into
//!   `crates/sim/scenarios/paper.toml` and the search into
//!   `xtask/tuning-record.json`. `--objective robust` scores every candidate
//!   on the robust set of `crates/sim/scenarios/tune-robust.toml` instead
//!   (perturbed, delayed and noisy runs under an actuator limit; see the
//!   `tune_robust` module), writes `crates/sim/scenarios/paper-robust.toml`
//!   and `xtask/tuning-record-robust.json`, and can be split with
//!   `--shard i/n --shard-out FILE` and finished with `--merge FILE…`.

mod arms;
mod arms_robust;
mod check;
mod doc;
mod errata;
mod error;
#[cfg(test)]
mod feature_sets;
mod files;
mod format;
mod paper;
mod params;
mod readme;
mod reproduce;
mod robustness;
mod setup;
mod tune;
mod tune_cmd;
mod tune_robust;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// The workspace root, found from this crate's manifest directory.
fn project_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask lives one level below the workspace root")
        .to_path_buf()
}

#[derive(Parser)]
#[command(
    name = "xtask",
    about = "Project automation for the RATFC reproduction"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Reproduce Table 1 and Figs. 4–8 and write the report.
    ReproducePaper {
        /// Full check: exit non-zero on a regression against
        /// `xtask/expected-results.json`, a departure from the paper's stated
        /// settings, or when TFCMAC's RMSE is above the paper's Table 1.
        #[arg(long, conflicts_with = "check_regression")]
        check: bool,
        /// CI check: exit non-zero on a regression against
        /// `xtask/expected-results.json`, a departure from the paper's stated
        /// gains/plant/friction/disturbance/reference/initial state, or when
        /// the paper-bound or ranking verdict differs from the one that file
        /// records (re-bless deliberately to accept a flip). TFCMAC above the
        /// paper's bound alone does not fail it; both verdicts are printed.
        #[arg(long)]
        check_regression: bool,
        /// Overwrite `xtask/expected-results.json` with this run's results,
        /// verdicts (paper bound, ranking) and errata-diagnostic results.
        #[arg(long)]
        bless: bool,
        /// Output directory (default `target/reproduce-paper`).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Tune the four schemes on the shipped 6- and 7-joint arms (the same
    /// budget each), run every controller there, and write the record, the
    /// tuned scenarios and the figures that `reproduce-paper` reports; with
    /// `--scenario FILE`, the same search on an arm scenario of one's own
    /// (as `sim init` writes it), writing `STEM-tuned.toml` and
    /// `STEM-tuned.json` next to it.
    Arms {
        /// Candidates of the global stage per scheme and arm.
        #[arg(long, default_value_t = arms::DEFAULT_BUDGET)]
        budget: usize,
        /// Candidates of the local stage (around the global stage's best
        /// feasible candidate) per scheme and arm; 0 for none.
        #[arg(long, default_value_t = arms::DEFAULT_LOCAL_BUDGET)]
        local: usize,
        /// Search and run, but write nothing.
        #[arg(long)]
        dry_run: bool,
        /// Only redraw the figures from the committed tuned scenarios.
        #[arg(long, conflicts_with_all = ["dry_run", "budget", "local", "scenario"])]
        figures_only: bool,
        /// Tune this arm scenario (a chain or URDF plant with the four
        /// schemes, e.g. from `sim init`) instead of the shipped arms.
        #[arg(long, requires = "payload")]
        scenario: Option<PathBuf>,
        /// With `--scenario`: the arm's rated payload (kg), for the search's
        /// half-payload check.
        #[arg(long, requires = "scenario")]
        payload: Option<f64>,
        /// With `--scenario`: where the payload sits in the last link's
        /// frame (m), `X,Y,Z`.
        #[arg(
            long,
            requires = "scenario",
            value_delimiter = ',',
            allow_negative_numbers = true,
            default_value = "0,0,0"
        )]
        tool_point: Vec<f64>,
        /// With `--scenario`: replace existing tuned files.
        #[arg(long, requires = "scenario")]
        force: bool,
    },
    /// Run every controller of the tuned arm scenarios under a start off
    /// the reference, a payload, measurement noise and measurement delays,
    /// and write the record (with each delay margin) that `reproduce-paper`
    /// reports.
    ArmsRobustness {
        /// Run, but write nothing.
        #[arg(long)]
        dry_run: bool,
    },
    /// Run the fault scenarios, the Monte Carlo sweep and its
    /// one-factor-at-a-time variants, and write `docs/robustness.md`.
    Robustness {
        /// Samples of the Monte Carlo sweep.
        #[arg(long, default_value_t = robustness::DEFAULT_SAMPLES)]
        samples: usize,
        /// Samples of each one-factor sweep.
        #[arg(long, default_value_t = robustness::DEFAULT_FACTOR_SAMPLES)]
        factor_samples: usize,
        /// Print the page instead of writing it.
        #[arg(long)]
        dry_run: bool,
    },
    /// Tune every scheme's free parameters with the same budget and objective.
    Tune {
        /// Candidates per scheme (default 48 nominal, 64 robust).
        #[arg(long)]
        budget: Option<usize>,
        /// What a candidate is scored on.
        #[arg(long, value_enum, default_value_t = Objective::Nominal)]
        objective: Objective,
        /// Print the choice without writing the scenario or the record.
        #[arg(long)]
        dry_run: bool,
        /// Evaluate only shard `i/n` (0-based) of the robust search's jobs.
        #[arg(long, requires = "shard_out", conflicts_with = "merge")]
        shard: Option<String>,
        /// Where `--shard` writes its jobs (JSON).
        #[arg(long)]
        shard_out: Option<PathBuf>,
        /// Finish the robust search from these shard files.
        #[arg(long, num_args = 1..)]
        merge: Vec<PathBuf>,
        /// Add each candidate's peak torque to the committed nominal record
        /// (rerunning it; the chosen values are not changed).
        #[arg(long, conflicts_with_all = ["budget", "dry_run", "shard", "merge"])]
        record_torques: bool,
    },
}

/// What `cargo xtask tune` scores a candidate on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Objective {
    /// `RMSE(q₁) + RMSE(q₂)` of the shipped paper run.
    Nominal,
    /// The worst of that over the robust set (`tune_robust`).
    Robust,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let root = project_root();
    let result = match cli.command {
        Command::ReproducePaper {
            check,
            check_regression,
            bless,
            out,
        } => {
            let out = out.unwrap_or_else(|| root.join("target").join("reproduce-paper"));
            let mode = match (check, check_regression) {
                (true, _) => reproduce::CheckMode::Full,
                (false, true) => reproduce::CheckMode::Regression,
                (false, false) => reproduce::CheckMode::None,
            };
            reproduce::reproduce(&root, &out, mode, bless)
        }
        Command::Tune {
            budget,
            objective,
            dry_run,
            shard,
            shard_out,
            merge,
            record_torques,
        } => match objective {
            Objective::Nominal if record_torques => tune_cmd::record_torques(&root),
            Objective::Robust if record_torques => Err(error::Error::Invalid(
                "--record-torques completes the nominal record (the robust one has its torques)"
                    .into(),
            )),
            Objective::Nominal if shard.is_some() || !merge.is_empty() => {
                Err(error::Error::Invalid(
                    "--shard and --merge split the robust search: add --objective robust".into(),
                ))
            }
            Objective::Nominal => {
                tune_cmd::tune(&root, budget.unwrap_or(tune_cmd::DEFAULT_BUDGET), dry_run)
            }
            Objective::Robust => {
                let mode = match (shard, shard_out) {
                    (Some(s), Some(out)) => match sim::build::Shard::parse(&s) {
                        Ok(sh) => Ok(tune_robust::Mode::Shard {
                            index: sh.index,
                            count: sh.count,
                            out,
                        }),
                        Err(e) => Err(error::Error::from(e)),
                    },
                    _ if !merge.is_empty() => Ok(tune_robust::Mode::Merge(merge)),
                    _ => Ok(tune_robust::Mode::All),
                };
                mode.and_then(|m| {
                    tune_robust::tune(
                        &root,
                        budget.unwrap_or(tune_robust::DEFAULT_BUDGET),
                        m,
                        dry_run,
                    )
                })
            }
        },
        Command::ArmsRobustness { dry_run } => arms_robust::arms_robustness(&root, dry_run),
        Command::Arms {
            budget,
            local,
            dry_run,
            figures_only,
            scenario,
            payload,
            tool_point,
            force,
        } => {
            if figures_only {
                arms::figures_only(&root)
            } else if let Some(file) = scenario {
                arms_robust::ArmSet::given(payload.unwrap_or(f64::NAN), &tool_point)
                    .and_then(|p| arms::arms_scenario(&file, p, budget, local, dry_run, force))
            } else {
                arms::arms(&root, budget, local, dry_run)
            }
        }
        Command::Robustness {
            samples,
            factor_samples,
            dry_run,
        } => robustness::robustness(&root, samples, factor_samples, dry_run),
    };
    match result {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::FAILURE,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
