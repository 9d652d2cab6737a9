//! `cargo xtask reproduce-paper`, in phases: runs ([`runs`]), verdicts and
//! regression guard ([`checks`]), figures ([`figures`]), report
//! ([`report`], with the errata section in [`errata_report`]), then the
//! console verdicts and the check result.

mod checks;
mod errata_report;
mod figures;
mod report;
mod runs;

use std::path::Path;
use std::time::Instant;

pub(crate) use checks::CheckMode;

use crate::error::Error;
use crate::files;
use crate::setup::Setup;
use crate::tune::TuningRecord;

/// Runs everything, writes the report into `out`, prints the table and the
/// verdicts. Returns `Ok(false)` when `mode` is a check and it fails.
pub(crate) fn reproduce(
    root: &Path,
    out: &Path,
    mode: CheckMode,
    bless: bool,
) -> Result<bool, Error> {
    let start = Instant::now();
    let setup = Setup::load(root)?;
    let robust_path = root.join(crate::tune_robust::ROBUST_SCENARIO);
    let robust = if robust_path.exists() {
        Some(Setup::load_file(&robust_path)?)
    } else {
        None
    };
    let batch = runs::Batch::run(&setup, robust)?;
    eprintln!("runs: {:.2} s", start.elapsed().as_secs_f64());
    let runs = batch.collect(&setup)?;
    let checks = checks::Checks::judge(root, &setup, &runs, bless)?;
    let tuning: Option<TuningRecord> =
        files::read_json_if_present(&files::tuning_record_path(root))?;
    let robust_tuning: Option<TuningRecord> =
        files::read_json_if_present(&root.join(crate::tune_robust::ROBUST_RECORD))?;

    let drawing = Instant::now();
    let figures = figures::draw(&runs.outcomes, &out.join("figures"))?;
    let pareto = robust_tuning
        .as_ref()
        .map(|r| figures::pareto(r, &out.join("figures")))
        .transpose()?;
    eprintln!("figures: {:.2} s", drawing.elapsed().as_secs_f64());

    report::write(
        out,
        &report::Input {
            setup: &setup,
            runs: &runs,
            checks: &checks,
            tuning: tuning.as_ref(),
            robust_tuning: robust_tuning.as_ref(),
            pareto: pareto.as_ref(),
            figures: &figures,
        },
    )?;

    checks.print();
    let ok = checks.passes(mode);
    println!("report: {}", out.join("report.html").display());
    eprintln!(
        "reproduce-paper took {:.2} s",
        start.elapsed().as_secs_f64()
    );
    checks.print_mode(mode, ok);
    Ok(ok)
}
