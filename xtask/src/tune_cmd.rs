//! `cargo xtask tune`: the same search, budget and objective for each of
//! RBF, CMAC, RCMAC and TFCMAC over the parameters the paper leaves free.

use std::path::Path;

use crate::paper;
use crate::parallel;
use crate::reproduce::tuning_record_path;
use crate::setup::{self, Error, Setup};
use crate::tune::{self, Search, TuningRecord};

/// Closed-loop runs per controller unless `--budget` says otherwise.
pub(crate) const DEFAULT_BUDGET: usize = 24;

/// Runs the search for every scheme, writes the chosen values into the
/// scenario file and the record into `xtask/tuning-record.json` (unless
/// `dry_run`).
pub(crate) fn tune(root: &Path, budget: usize, dry_run: bool) -> Result<bool, Error> {
    let setup = Setup::load(root)?;
    let mut searches: Vec<Search> = Vec::new();
    for (name, label) in paper::SCHEMES {
        let (axes, start) = setup.free_parameters(name);
        let points = tune::design(&axes, &start, budget);
        // Evaluate in parallel, then let `tune::search` pick from the
        // precomputed results in the same order.
        let results = parallel::map(&points, |values| {
            setup
                .with_free_parameters(name, values)
                .and_then(|s| s.run(name))
                .map(|o| o.rmse_q)
                .map_err(|e| e.to_string())
        });
        let mut it = results.into_iter();
        let search = tune::search(name, axes, &start, budget, |_| {
            it.next().expect("one result per design point")
        });
        let c = search.chosen();
        println!(
            "{label}: chose candidate {} of {} ({}), objective {:.6}",
            search.best,
            search.candidates.len(),
            search
                .axes
                .iter()
                .zip(&c.values)
                .map(|(a, v)| format!("{} = {v:.4e}", a.name))
                .collect::<Vec<_>>()
                .join(", "),
            c.objective()
        );
        searches.push(search);
    }
    let mut tuned = setup;
    for s in &searches {
        tuned = tuned.with_free_parameters(&s.controller, &s.chosen().values)?;
    }
    let record = TuningRecord {
        budget,
        objective: "RMSE(q₁) + RMSE(q₂) over the shipped scenario (rad)".to_owned(),
        design: "the scenario's values before tuning, then the first budget − 1 points of a \
                 Halton sequence (bases 2, 3, 5, …) over each free parameter's range, log-scaled \
                 for rates and widths, integer for layers and blocks; no randomness"
            .to_owned(),
        searches,
    };
    if dry_run {
        println!("--dry-run: nothing written");
        return Ok(true);
    }
    setup::write(&setup::scenario_path(root), &tuned.to_toml()?)?;
    let json = serde_json::to_string_pretty(&record).expect("the record serialises");
    setup::write(&tuning_record_path(root), &(json + "\n"))?;
    println!(
        "wrote {} and {}",
        setup::scenario_path(root).display(),
        tuning_record_path(root).display()
    );
    Ok(true)
}
