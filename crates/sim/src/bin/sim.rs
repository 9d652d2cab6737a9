//! The `sim` command.

fn main() {
    eprintln!("sim: not yet available");
    std::process::exit(2);
}
