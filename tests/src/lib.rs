//! Shared helpers for the integration tests in `integration/`.

use std::path::PathBuf;

/// The workspace root.
pub fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ lives one level below the workspace root")
        .to_path_buf()
}

/// The top-level `README.md`, so that its Rust examples run as doctests of
/// this crate (`cargo test --workspace` runs them).
#[doc = include_str!("../../README.md")]
pub mod readme {}
