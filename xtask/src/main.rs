//! Project automation, run as `cargo xtask <command>` (alias in `.cargo/config.toml`).

use std::path::PathBuf;
use std::process::ExitCode;

/// The workspace root, found from this crate's manifest directory.
fn project_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask lives one level below the workspace root")
        .to_path_buf()
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("reproduce-paper") => {
            eprintln!(
                "reproduce-paper: not yet available (root: {})",
                project_root().display()
            );
            ExitCode::FAILURE
        }
        _ => {
            eprintln!("usage: cargo xtask reproduce-paper [--check]");
            ExitCode::FAILURE
        }
    }
}
