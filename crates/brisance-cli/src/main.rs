//! The `brisance` command.

fn main() -> anyhow::Result<()> {
    brisance_cli::main_from(std::env::args_os())
}
