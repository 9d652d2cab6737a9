#![doc = include_str!("../README.md")]

mod atomic;
mod error;

pub mod build;
pub mod engine;
pub mod io;
pub mod plot;
pub mod spec;

pub use build::{Experiment, Run, RunOptions, RunOutput, sweep};
pub use engine::{Failure, FailureKind, Integrator, LoopConfig, Metrics, MetricsSpec, Trace};
pub use error::{ErrorKind, SimError};
pub use io::{Summary, write_json};
pub use spec::{Scenario, ScenarioSpec};
