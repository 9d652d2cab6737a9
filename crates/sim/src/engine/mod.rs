//! The engine: the sampled-data loop, ODE integration, the plant, the
//! recorded trace and its metrics.
//!
//! Everything here works on already-built objects (a [`Plant`], a
//! `adaptive_control::Controller`, a reference, a [`LoopConfig`]); nothing
//! here reads a scenario, touches a file or prints. [`simulate`] is the
//! nominal loop and [`simulate_faulted`] the same loop with fault hooks
//! ([`LoopFaults`]); both are the one loop `closed_loop::run_loop`.

mod closed_loop;
mod faults;
mod metrics;
pub mod ode;
mod plant;
mod rng;
mod stop;
mod trace;

pub use crate::error::{Failure, FailureKind};
pub use closed_loop::{Integrator, LoopConfig, intervals, simulate};
pub use faults::{DisturbanceEvent, FaultedDisturbance, LoopFaults, NoiseSpec, simulate_faulted};
pub use metrics::{Metrics, MetricsSpec};
pub use plant::{
    Disturbance, DisturbanceModel, NoDisturbance, Plant, PlantWorkspace, SineDisturbance,
};
pub use rng::SplitMix64;
pub use trace::Trace;
