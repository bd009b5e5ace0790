//! `gomdp solve` and `gomdp check`: placeholder until the tabular solvers land.

use clap::Args;

/// Arguments of `gomdp solve`.
#[derive(Debug, Args)]
pub struct SolveArgs {
    /// Model file (JSON).
    model: std::path::PathBuf,
}

/// Arguments of `gomdp check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// Model file (JSON).
    model: std::path::PathBuf,
}

/// Runs `gomdp solve`.
pub fn run_solve(args: SolveArgs) -> anyhow::Result<()> {
    anyhow::bail!("gomdp solve is not implemented yet ({})", args.model.display())
}

/// Runs `gomdp check`.
pub fn run_check(args: CheckArgs) -> anyhow::Result<()> {
    anyhow::bail!("gomdp check is not implemented yet ({})", args.model.display())
}
