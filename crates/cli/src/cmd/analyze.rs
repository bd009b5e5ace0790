//! `gomdp analyze`: placeholder until the analyze commands land.

use clap::Subcommand;

/// Subcommands of `gomdp analyze`.
#[derive(Debug, Subcommand)]
pub enum AnalyzeCommand {
    /// Not implemented yet.
    Pending,
}

/// Runs a `gomdp analyze` subcommand.
pub fn run(cmd: AnalyzeCommand) -> anyhow::Result<()> {
    match cmd {
        AnalyzeCommand::Pending => anyhow::bail!("gomdp analyze is not implemented yet"),
    }
}
