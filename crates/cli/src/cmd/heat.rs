//! `gomdp heat`: the model heat engine of thesis chapter 4 — reference cycles and evolutionary
//! learning.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Context;
use clap::{Args, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};

use gomdp_experiments::heat::{
    EngineKind, GRID_OPTIMUM_TOLERANCE, HeatEvolutionConfig, run_cycle, run_evolution,
    write_cycle_outputs, write_evolution_outputs,
};
use gomdp_heat::{CycleKind, EngineConfig, GridStart, best_grid_cycle, discretised_carnot};

/// Subcommands of `gomdp heat`.
#[derive(Debug, Subcommand)]
pub enum HeatCommand {
    /// Simulate a reference cycle, print its efficiency, plot it (figure 4.2).
    Cycle(CycleArgs),
    /// Learn a cycle by evolutionary search (thesis §4.2, §4.4) and plot the result.
    Evolve(EvolveArgs),
}

/// Arguments of `gomdp heat cycle`.
#[derive(Debug, Args)]
pub struct CycleArgs {
    /// Cycle to simulate.
    ///
    /// `carnot` runs the full-range Carnot cycle (two isotherms, two adiabats), `stirling` two
    /// isotherms and two isochores, `otto` two adiabats and two isochores.
    #[arg(value_enum, value_name = "CYCLE")]
    cycle: CycleName,
    /// Largest volume step dV in m^3.
    ///
    /// Every stroke is split into equal steps of at most DV, so the cycle ends exactly on its
    /// volumes and matches its closed form for any DV. For carnot the discretised Carnot cycle
    /// and the best four-stroke cycle of the fixed-DV grid are printed too.
    #[arg(long, value_name = "DV", default_value_t = 2e-5)]
    dv: f64,
    /// Compression ratio V_max / V_min of stirling or otto.
    ///
    /// Defaults: 5 for stirling (the full volume range), 2 for otto. Otto is feasible within the
    /// bath temperatures only up to (T_h/T_c)^(3/2) = 2.1517.
    #[arg(long, value_name = "R")]
    ratio: Option<f64>,
    /// Number of repetitions of the cycle.
    #[arg(long, value_name = "N", default_value_t = 5)]
    cycles: usize,
    /// Directory for the plots.
    #[arg(long, value_name = "DIR", default_value = "out/heat")]
    out: PathBuf,
}

/// Arguments of `gomdp heat evolve`.
#[derive(Debug, Args)]
pub struct EvolveArgs {
    /// Engine to learn on.
    ///
    /// `pomdp` observes (V, T) and scores a trajectory by its efficiency max_K eta_K (thesis
    /// §4.1); `mdp` adds the work and heat budgets and scores the net work W*_K - W*_0 (§4.3.1).
    #[arg(long, value_enum, value_name = "ENGINE", default_value_t = EngineName::Pomdp)]
    engine: EngineName,
    /// Number of generations.
    #[arg(long, value_name = "G", default_value_t = 300)]
    generations: usize,
    /// Run seed.
    #[arg(long, value_name = "SEED", default_value_t = 0)]
    seed: u64,
    /// Volume step dV in m^3 (2e-4 is the coarse grid).
    #[arg(long, value_name = "DV", default_value_t = 2e-5)]
    dv: f64,
    /// Directory for the learning curve (CSV, PNG) and the plots.
    #[arg(long, value_name = "DIR", default_value = "out/heat")]
    out: PathBuf,
}

/// Cycles of `gomdp heat cycle`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum CycleName {
    /// Carnot cycle.
    Carnot,
    /// Stirling cycle without regenerator.
    Stirling,
    /// Otto cycle.
    Otto,
}

/// Engines of `gomdp heat evolve`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum EngineName {
    /// The partially observable engine.
    Pomdp,
    /// The engine with work and heat budgets.
    Mdp,
}

/// Runs a `gomdp heat` subcommand.
pub fn run(cmd: HeatCommand) -> anyhow::Result<()> {
    match cmd {
        HeatCommand::Cycle(args) => run_cycle_command(&args),
        HeatCommand::Evolve(args) => run_evolve(&args),
    }
}

fn run_cycle_command(args: &CycleArgs) -> anyhow::Result<()> {
    let kind = match args.cycle {
        CycleName::Carnot => CycleKind::Carnot,
        CycleName::Stirling => CycleKind::Stirling,
        CycleName::Otto => CycleKind::Otto,
    };
    let mut out = std::io::stdout().lock();
    let run = run_cycle(kind, args.ratio, args.dv, args.cycles)?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let (pv, eta) = write_cycle_outputs(&args.out, &run)?;
    writeln!(
        out,
        "{} cycle, compression ratio {:.4}, {} steps per cycle (dV <= {:e} m^3), {} cycles",
        kind.name(),
        run.ratio,
        run.steps_per_cycle,
        args.dv,
        args.cycles
    )?;
    writeln!(
        out,
        "efficiency eta = {:.9}  (closed form {:.9})",
        run.efficiency, run.closed_form
    )?;
    writeln!(
        out,
        "per cycle: W = {:.6} kJ, Q_in = {:.6} kJ",
        run.ledger.total_work() / args.cycles.max(1) as f64,
        run.ledger.total_heat_in() / args.cycles.max(1) as f64
    )?;
    if kind == CycleKind::Carnot {
        let engine = EngineConfig::thesis(args.dv).check()?;
        match discretised_carnot(&engine) {
            Ok(c) => writeln!(
                out,
                "discretised Carnot on the fixed dV grid (truncated strokes): eta = {:.6}",
                c.efficiency
            )?,
            Err(e) => writeln!(out, "discretised Carnot on the fixed dV grid: {e}")?,
        }
        if engine.n_volume_steps() <= 200
            && let Some(best) = best_grid_cycle(&engine, GridStart::Anywhere)
        {
            writeln!(
                out,
                "best four-stroke cycle of the dV grid: eta = {:.6} (V = {:.3} -> {:.3} -> {:.3} -> {:.3} L)",
                best.efficiency,
                engine.grid_volume(best.start) * 1e3,
                engine.grid_volume(best.cold_end) * 1e3,
                engine.grid_volume(best.hot_start) * 1e3,
                engine.grid_volume(best.hot_end) * 1e3
            )?;
        }
    }
    writeln!(out, "wrote {} and {}", pv.display(), eta.display())?;
    Ok(())
}

fn run_evolve(args: &EvolveArgs) -> anyhow::Result<()> {
    let engine = match args.engine {
        EngineName::Pomdp => EngineKind::Pomdp,
        EngineName::Mdp => EngineKind::Mdp,
    };
    let mut config = HeatEvolutionConfig::thesis(engine, args.seed);
    config.volume_step = args.dv;
    config.evolution.generations = args.generations;
    let bar = ProgressBar::new(args.generations as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] generation {pos}/{len} best {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    let run = run_evolution(&config, &mut |record| {
        bar.set_message(format!("{:.6}", record.best_ever));
        bar.inc(1);
    })?;
    bar.finish_and_clear();
    let mut out = std::io::stdout().lock();
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let files = write_evolution_outputs(&args.out, &run)?;
    match engine {
        EngineKind::Pomdp => {
            writeln!(
                out,
                "best efficiency eta = {:.6} after {} generations (seed {})",
                run.efficiency, args.generations, args.seed
            )?;
            writeln!(
                out,
                "grid optimum (best four-stroke cycle at dV = {:e} m^3): {:.6}",
                args.dv, run.grid_optimum
            )?;
            match run.generation_within_tolerance {
                Some(g) => writeln!(
                    out,
                    "within {GRID_OPTIMUM_TOLERANCE} of the grid optimum from generation {g}"
                )?,
                None => writeln!(
                    out,
                    "did not come within {GRID_OPTIMUM_TOLERANCE} of the grid optimum"
                )?,
            }
        }
        EngineKind::Mdp => {
            writeln!(
                out,
                "best net work dW = {:.6} kJ from dQ = {:.6} kJ, efficiency eta = {:.6} after {} generations (seed {})",
                run.net_work, run.heat_in, run.efficiency, args.generations, args.seed
            )?;
        }
    }
    for f in files {
        writeln!(out, "wrote {}", f.display())?;
    }
    Ok(())
}
