#![doc = include_str!("../README.md")]

mod atomic;
pub mod closed_loop;
mod error;
pub mod metrics;
pub mod ode;
pub mod plant;
pub mod plot;
mod trace;

pub use atomic::write_atomic;
pub use closed_loop::{Integrator, LoopConfig, simulate};
pub use error::SimError;
pub use metrics::{Metrics, MetricsSpec};
pub use trace::Trace;
