//! The integration tests of `fcmac`, one binary with a module per area.
//!
//! `no_alloc` counts heap allocations with `allocation-counter`, whose
//! counting global allocator is installed in this binary by linking the crate
//! (it counts per thread, so the other modules running in parallel do not
//! disturb it).

mod common;
mod derivatives;
mod errors;
mod no_alloc;
mod outside_ranges;
mod per_output;
mod reference;
mod serialisation;
mod workspace;
