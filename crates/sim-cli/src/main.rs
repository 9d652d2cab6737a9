//! The `sim` command; see the `sim_cli` library for the subcommands and exit
//! codes.

fn main() -> std::process::ExitCode {
    std::process::ExitCode::from(sim_cli::main_with_args(std::env::args_os()))
}
