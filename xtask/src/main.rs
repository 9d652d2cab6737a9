//! Project automation, run as `cargo xtask <command>` (alias in `.cargo/config.toml`).
//!
//! * `cargo xtask reproduce-paper [--check] [--bless] [--out DIR]` runs the
//!   paper's scenario for every controller, prints Table 1 side by side with
//!   the published values, draws Figs. 4–8 and the extra figures, and writes
//!   `report.md` and a self-contained `report.html`. `--check` exits
//!   non-zero on a regression against `xtask/expected-results.json` or when
//!   TFCMAC's RMSE is above the paper's under the paper's stated settings.
//! * `cargo xtask tune [--budget N] [--dry-run]` searches every scheme's free
//!   parameters with the same budget and objective, writes the choice into
//!   `crates/sim/scenarios/paper.toml` and the search into
//!   `xtask/tuning-record.json`.

mod check;
mod doc;
mod paper;
mod parallel;
mod params;
mod reproduce;
mod setup;
mod tune;
mod tune_cmd;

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
        /// Exit non-zero on a regression against the expected results or when
        /// TFCMAC is above the paper's RMSE.
        #[arg(long)]
        check: bool,
        /// Overwrite `xtask/expected-results.json` with this run's results.
        #[arg(long)]
        bless: bool,
        /// Output directory (default `target/reproduce-paper`).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Tune every scheme's free parameters with the same budget and objective.
    Tune {
        /// Closed-loop runs per controller.
        #[arg(long, default_value_t = tune_cmd::DEFAULT_BUDGET)]
        budget: usize,
        /// Print the choice without writing the scenario or the record.
        #[arg(long)]
        dry_run: bool,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let root = project_root();
    let result = match cli.command {
        Command::ReproducePaper { check, bless, out } => {
            let out = out.unwrap_or_else(|| root.join("target").join("reproduce-paper"));
            reproduce::reproduce(&root, &out, check, bless)
        }
        Command::Tune { budget, dry_run } => tune_cmd::tune(&root, budget, dry_run),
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
