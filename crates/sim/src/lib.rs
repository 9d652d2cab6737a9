#![doc = include_str!("../README.md")]

mod error;
pub mod plot;
mod trace;

pub use error::SimError;
pub use trace::Trace;
