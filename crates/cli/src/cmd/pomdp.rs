//! `gomdp pomdp`: placeholder until the POMDP solvers land.

use clap::Subcommand;

/// Subcommands of `gomdp pomdp`.
#[derive(Debug, Subcommand)]
pub enum PomdpCommand {
    /// Not implemented yet.
    Pending,
}

/// Runs a `gomdp pomdp` subcommand.
pub fn run(cmd: PomdpCommand) -> anyhow::Result<()> {
    match cmd {
        PomdpCommand::Pending => anyhow::bail!("gomdp pomdp is not implemented yet"),
    }
}
