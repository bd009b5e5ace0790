//! `gomdp chem`: placeholder until the chem commands land.

use clap::Subcommand;

/// Subcommands of `gomdp chem`.
#[derive(Debug, Subcommand)]
pub enum ChemCommand {
    /// Not implemented yet.
    Pending,
}

/// Runs a `gomdp chem` subcommand.
pub fn run(cmd: ChemCommand) -> anyhow::Result<()> {
    match cmd {
        ChemCommand::Pending => anyhow::bail!("gomdp chem is not implemented yet"),
    }
}
