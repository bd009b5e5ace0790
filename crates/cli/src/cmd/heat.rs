//! `gomdp heat`: placeholder until the heat commands land.

use clap::Subcommand;

/// Subcommands of `gomdp heat`.
#[derive(Debug, Subcommand)]
pub enum HeatCommand {
    /// Not implemented yet.
    Pending,
}

/// Runs a `gomdp heat` subcommand.
pub fn run(cmd: HeatCommand) -> anyhow::Result<()> {
    match cmd {
        HeatCommand::Pending => anyhow::bail!("gomdp heat is not implemented yet"),
    }
}
