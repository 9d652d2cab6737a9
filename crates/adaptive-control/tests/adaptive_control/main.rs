//! The integration tests of `adaptive-control`, one test binary:
//!
//! * [`controllers`] — controller formulas against hand-written and
//!   independent references (Eq. (19), the laws (22)–(24), the baselines,
//!   options, bad input);
//! * [`lyapunov`] — Lyapunov functions and decrease properties along
//!   closed-loop trajectories;
//! * [`alloc`] — the control step does not allocate;
//! * [`common`] — shared helpers (plant terms, RK4, TFCMAC builders).
//!
//! Allocations are counted by `allocation-counter`, whose counting
//! `#[global_allocator]` is installed for this whole binary by linking the
//! crate (below). It forwards every allocation to the system allocator and
//! counts only on the thread inside `allocation_counter::measure`, so the
//! other tests, run on other threads, are unaffected and do not disturb the
//! counts.

// The counting global allocator (one per binary).
use allocation_counter as _;

mod alloc;
mod common;
mod controllers;
mod lyapunov;
