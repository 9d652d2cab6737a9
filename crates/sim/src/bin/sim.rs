//! The `sim` command; see [`sim::cli`] for the subcommands and exit codes.

fn main() -> std::process::ExitCode {
    std::process::ExitCode::from(sim::cli::main_with_args(std::env::args_os()))
}
