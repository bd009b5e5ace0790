//! `gomdp nav`: placeholder until the nav commands land.

use clap::Subcommand;

/// Subcommands of `gomdp nav`.
#[derive(Debug, Subcommand)]
pub enum NavCommand {
    /// Not implemented yet.
    Pending,
}

/// Runs a `gomdp nav` subcommand.
pub fn run(cmd: NavCommand) -> anyhow::Result<()> {
    match cmd {
        NavCommand::Pending => anyhow::bail!("gomdp nav is not implemented yet"),
    }
}
