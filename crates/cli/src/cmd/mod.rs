//! Argument definitions and dispatch for every subcommand.

mod analyze;
mod chem;
mod chem_lab;
mod envs;
mod heat;
mod nav;
mod pomdp;
mod reproduce;
mod solve;
mod train;

use clap::{Parser, Subcommand};

/// gomdp: goal-oriented Markov decision problems, their solvers and the thesis's experiments.
#[derive(Debug, Parser)]
#[command(name = "gomdp", version, propagate_version = true)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Rerun the thesis's experiments and write a report with figures and tables.
    Reproduce(reproduce::ReproduceArgs),
    /// Solve a tabular MDP exactly and write values and policy as JSON.
    Solve(solve::SolveArgs),
    /// Validate a model file and report the generalized-GOMDP conditions (thesis §3.2).
    Check(solve::CheckArgs),
    /// Solve POMDPs (thesis §2.4).
    #[command(subcommand)]
    Pomdp(pomdp::PomdpCommand),
    /// List the registered environments and check them against the Env contract.
    #[command(subcommand)]
    Envs(envs::EnvsCommand),
    /// Model heat engine experiments (thesis chapter 4).
    #[command(subcommand)]
    Heat(heat::HeatCommand),
    /// Nautical navigation experiments (thesis chapter 5).
    #[command(subcommand)]
    Nav(nav::NavCommand),
    /// ChemGymRL benches and workflows (thesis chapter 6).
    #[command(subcommand)]
    Chem(chem::ChemCommand),
    /// Difficulty analysis: topology, path classes, sample-complexity bounds (thesis chapter 3).
    #[command(subcommand)]
    Analyze(analyze::AnalyzeCommand),
    /// Train a deep RL agent (PPO, A2C) on a registered environment.
    Train(train::TrainArgs),
    /// Evaluate a trained policy: mean and standard error of the return.
    Eval(train::EvalArgs),
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Reproduce(args) => reproduce::run(args),
        Command::Solve(args) => solve::run_solve(args),
        Command::Check(args) => solve::run_check(args),
        Command::Pomdp(cmd) => pomdp::run(cmd),
        Command::Envs(cmd) => envs::run(cmd),
        Command::Heat(cmd) => heat::run(cmd),
        Command::Nav(cmd) => nav::run(cmd),
        Command::Chem(cmd) => chem::run(cmd),
        Command::Analyze(cmd) => analyze::run(cmd),
        Command::Train(args) => train::run_train(args),
        Command::Eval(args) => train::run_eval(args),
    }
}
