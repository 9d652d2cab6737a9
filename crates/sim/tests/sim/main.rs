//! The `sim` crate's integration tests, one binary: each module tests one
//! part of the library through its public API.

mod arms;
mod entry_points;
mod key_paths;
mod layering;
mod multi_output;
mod no_alloc;
mod no_alloc_chain;
mod parser_fuzz;
mod properties;
mod robustness;
mod robustness_input;
mod robustness_no_alloc;

use sim::{Experiment, Run, RunOptions, RunOutput, Scenario, SimError};

/// The run of `name` as it ended (through the one entry point).
fn run_robust(s: &Scenario, name: &str) -> Result<Run, SimError> {
    Experiment::new(s).run(name, RunOptions::new())
}

/// The completed run of `name` (a run that stopped early is an error).
fn run(s: &Scenario, name: &str) -> Result<RunOutput, SimError> {
    run_robust(s, name).and_then(Run::completed)
}
