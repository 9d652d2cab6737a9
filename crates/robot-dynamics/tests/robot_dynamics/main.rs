//! The integration tests of `robot-dynamics`, one test binary:
//!
//! * [`two_link`] — the closed-form arm against independent references
//!   (point-mass energies, central differences), the paper's errata,
//!   friction models, forward/inverse dynamics and bad input;
//! * [`chain`] — the generic serial chain against the closed form, property
//!   tests over random chains, spec validation;
//! * [`pinocchio`] — the chain against Pinocchio fixtures;
//! * [`passivity`] — the passivity-form term `f*` against inverse dynamics,
//!   the term-by-term formula, Pinocchio and central differences;
//! * [`recursive`] — the chain's recursive algorithms (RNEA, CRBA, Coriolis
//!   matrix, ABA, passivity RNEA) against the dual-number oracle;
//! * [`no_alloc`] — workspace evaluations do not allocate;
//! * `urdf` (feature `urdf`) — URDF loading: the shipped UR5 and Panda against
//!   Pinocchio, the merge of fixed links, locking, every error, mutated files.
//!
//! Allocations are counted by `allocation-counter`, whose counting
//! `#[global_allocator]` is installed for this whole binary by linking the
//! crate (below). It forwards every allocation to the system allocator and
//! counts only on the thread inside `allocation_counter::measure`, so the
//! other tests, run on other threads, are unaffected and do not disturb the
//! counts.

// The counting global allocator (one per binary).
use allocation_counter as _;

use robot_dynamics::CholeskyBackend;

/// Every Cholesky backend this build has (faer with the `faer` feature).
fn backends() -> Vec<CholeskyBackend> {
    vec![
        CholeskyBackend::Nalgebra,
        #[cfg(feature = "faer")]
        CholeskyBackend::Faer,
    ]
}

mod chain;
mod no_alloc;
mod passivity;
mod pinocchio;
mod recursive;
mod two_link;
#[cfg(feature = "urdf")]
mod urdf;
