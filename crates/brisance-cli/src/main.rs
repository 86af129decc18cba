//! The `brisance` command.

fn main() {
    std::process::exit(brisance_cli::main_status(std::env::args_os()));
}
