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
    let arms_record: Option<crate::arms::ArmsRecord> =
        files::read_json_if_present(&root.join(crate::arms::RECORD))?;
    let arm_setups = match &arms_record {
        Some(r) => r
            .arms
            .iter()
            .map(|a| {
                let path = root.join(crate::arms::tuned_scenario(&a.arm));
                Setup::load_file(&path)
                    .and_then(|s| s.with_duration(crate::arms::PREFIX))
                    .map(|s| (a.arm.clone(), s))
            })
            .collect::<Result<Vec<_>, _>>()?,
        None => Vec::new(),
    };
    let arms_robust: Option<crate::arms_robust::Record> =
        files::read_json_if_present(&root.join(crate::arms_robust::RECORD))?;
    let batch = runs::Batch::run(&setup, robust, &arm_setups)?;
    eprintln!("runs: {:.2} s", start.elapsed().as_secs_f64());
    let runs = batch.collect(&setup)?;
    let checks = checks::Checks::judge(
        root,
        &setup,
        &runs,
        arms_record.as_ref(),
        arms_robust.as_ref(),
        bless,
    )?;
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
    let pareto_nominal = match &tuning {
        Some(t) => figures::pareto_nominal(t, &out.join("figures"))?,
        None => None,
    };
    eprintln!("figures: {:.2} s", drawing.elapsed().as_secs_f64());

    let mut arm_figures = Vec::new();
    if let Some(record) = &arms_record {
        for a in &record.arms {
            let [errors, torques] = crate::arms::figure_files(&a.arm);
            for (file, what) in [(errors, "tracking error"), (torques, "joint torques")] {
                let src = root.join(&file);
                let svg = files::read(&src)?;
                let name = src
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default();
                files::write(&out.join("figures").join(&name), &svg)?;
                arm_figures.push((
                    format!(
                        "{}: {what} of every controller, per joint (tuned scenario; drawn by \
                         `cargo xtask arms` into `{file}`).",
                        a.label
                    ),
                    format!("figures/{name}"),
                    svg,
                ));
            }
        }
    }
    report::write(
        out,
        &report::Input {
            setup: &setup,
            runs: &runs,
            checks: &checks,
            tuning: tuning.as_ref(),
            robust_tuning: robust_tuning.as_ref(),
            pareto: pareto.as_ref(),
            pareto_nominal: pareto_nominal.as_ref(),
            figures: &figures,
            arms: arms_record.as_ref(),
            arms_robust: arms_robust.as_ref(),
            arm_figures: &arm_figures,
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
