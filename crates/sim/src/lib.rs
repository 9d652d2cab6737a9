#![doc = include_str!("../README.md")]

mod atomic;
pub mod cli;
pub mod closed_loop;
mod error;
pub mod faults;
pub mod metrics;
pub mod ode;
pub mod plant;
pub mod plot;
mod runner;
pub mod scenario;
pub mod sweep;
mod trace;

pub use atomic::write_atomic;
pub use closed_loop::{Integrator, LoopConfig, simulate};
pub use error::SimError;
pub use faults::{Failure, FaultSpec, RobustRun, run_robust};
pub use metrics::{Metrics, MetricsSpec};
pub use runner::{
    Outcome, RunOutput, Summary, compare, compare_each, run, run_on_body,
    run_on_body_with_progress, run_with_progress, write_json,
};
pub use scenario::Scenario;
pub use trace::Trace;
