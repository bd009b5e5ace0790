//! `gomdp chem workflow|extract|distill`: the ChemGymRL lab (thesis §6.3.2) chaining the
//! reaction, extraction and distillation benches, and episodes of the extraction and
//! distillation benches with the original's heuristics, random actions or a given action list.

use std::path::PathBuf;

use anyhow::Context as _;
use clap::{Args, Subcommand, ValueEnum};
use gomdp_chem::{
    DataSet, DistillBench, DistillConfig, Driver, ExtractBench, ExtractConfig, ExtractKind, LabConfig, Workflow, run_workflow, water_oil_heuristic, wurtz_distill_heuristic,
    wurtz_extract_heuristic,
};
use gomdp_core::{Action, Env};
use gomdp_experiments::plot::{Axes, Grid, Series, heatmap, scatter_plot};
use indicatif::{ProgressBar, ProgressStyle};

/// Subcommands for the lab and its extraction and distillation benches.
#[derive(Debug, Subcommand)]
pub enum LabCommand {
    /// Run a lab workflow: RxN -> ExT -> DiT (full) or RxN -> DiT (shortcut).
    ///
    /// Each bench is operated by the original's heuristic; the vessel a bench hands on is the
    /// working vessel holding the most target. Prints the return of every bench and the amount
    /// and purity of the target after it.
    Workflow(WorkflowArgs),
    /// Run extraction-bench episodes (GenWurtzExtract-v2 or WaterOilExtract-v0).
    Extract(BenchArgs),
    /// Run distillation-bench episodes (GenWurtzDistill-v2).
    Distill(BenchArgs),
}

/// Data set choice.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LabData {
    /// The original ChemGymRL's values and bugs (its results reproduce).
    Chemgymrl,
    /// Physical values and the original's bugs fixed.
    Corrected,
}

impl LabData {
    fn data_set(self) -> DataSet {
        match self {
            LabData::Chemgymrl => DataSet::ChemGymRL,
            LabData::Corrected => DataSet::Corrected,
        }
    }
}

/// Which workflow.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum WorkflowName {
    /// Reaction, extraction, distillation.
    Full,
    /// Reaction then distillation.
    Shortcut,
}

/// Arguments of `gomdp chem workflow`.
#[derive(Debug, Args)]
pub struct WorkflowArgs {
    /// Which chain of benches.
    #[arg(long, value_enum, default_value_t = WorkflowName::Full)]
    workflow: WorkflowName,
    /// Product to make (a Wurtz product: dodecane, 5-methylundecane, ...).
    #[arg(long, default_value = "dodecane")]
    target: String,
    /// Data set.
    #[arg(long, value_enum, default_value_t = LabData::Chemgymrl)]
    data: LabData,
    /// Run seed (bench b is reset with derive_seed(SEED, b)).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Heuristic level of the extraction bench (2 or 3).
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u8).range(2..=3))]
    extract_level: u8,
    /// Heuristic level of the distillation bench (2 or 3).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u8).range(2..=3))]
    distill_level: u8,
}

/// Policy of `gomdp chem extract|distill`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LabPolicy {
    /// The original's heuristic (action sequence) at `--level`.
    Heuristic,
    /// Uniform random actions.
    Random,
}

/// Arguments of `gomdp chem extract` and `gomdp chem distill`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Bench id: GenWurtzExtract-v2 or WaterOilExtract-v0 for `extract` (ignored by `distill`).
    #[arg(long, value_name = "ID", default_value = "GenWurtzExtract-v2")]
    env: String,
    /// Policy.
    #[arg(long, value_enum, default_value_t = LabPolicy::Heuristic)]
    policy: LabPolicy,
    /// Heuristic level (2 or 3).
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u8).range(2..=3))]
    level: u8,
    /// Comma-separated action indices to replay instead of a policy (e.g. 25,9,39,2,4,40).
    #[arg(long, value_name = "LIST")]
    actions: Option<String>,
    /// Number of episodes; episode k resets with seed SEED + k (the original's targets).
    #[arg(long, default_value_t = 200)]
    episodes: u64,
    /// Reset seed of the first episode.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Data set.
    #[arg(long, value_enum, default_value_t = LabData::Chemgymrl)]
    data: LabData,
    /// Write the first episode's layer image of the first vessel over the steps (figure 6.3's
    /// form) to this PNG.
    #[arg(long, value_name = "PATH")]
    layers_plot: Option<PathBuf>,
    /// Write the first episode's action sequence (figures 6.11/6.13's form) to this PNG.
    #[arg(long, value_name = "PATH")]
    actions_plot: Option<PathBuf>,
}

/// Runs a lab subcommand.
pub fn run(cmd: LabCommand) -> anyhow::Result<()> {
    match cmd {
        LabCommand::Workflow(args) => workflow(&args),
        LabCommand::Extract(args) => bench_episodes(&args, false),
        LabCommand::Distill(args) => bench_episodes(&args, true),
    }
}

fn workflow(args: &WorkflowArgs) -> anyhow::Result<()> {
    let config = LabConfig { data_set: args.data.data_set(), target: args.target.clone(), seed: args.seed };
    let wf = match args.workflow {
        WorkflowName::Full => Workflow::Full,
        WorkflowName::Shortcut => Workflow::Shortcut,
    };
    let mut drivers = vec![Driver::Heuristic { level: 2 }];
    if wf == Workflow::Full {
        drivers.push(Driver::Heuristic { level: args.extract_level });
    }
    drivers.push(Driver::Heuristic { level: args.distill_level });
    let report = run_workflow(&config, wf, drivers)?;
    println!("{:?} workflow for {}, data set {}, seed {}", args.workflow, args.target, config.data_set.name(), args.seed);
    println!("{:<6} {:>6} {:>12} {:>14} {:>10} {:>12}  vessel", "bench", "steps", "return", "target mol", "purity", "total mol");
    for s in &report.stages {
        println!("{:<6} {:>6} {:>12.6} {:>14.6} {:>10.6} {:>12.6}  {}", s.bench.short(), s.steps, s.episode_return, s.output.target_mol, s.output.purity, s.output.total_mol, s.output.label);
    }
    println!("product: {:.6} mol {} at purity {:.6} (in {})", report.product.target_mol, args.target, report.product.purity, report.product.label);
    Ok(())
}

enum AnyBench {
    Extract(ExtractBench),
    Distill(DistillBench),
}

impl AnyBench {
    fn env(&mut self) -> &mut dyn Env {
        match self {
            AnyBench::Extract(b) => b,
            AnyBench::Distill(b) => b,
        }
    }

    fn target(&self) -> String {
        match self {
            AnyBench::Extract(b) => b.target().to_owned(),
            AnyBench::Distill(b) => b.target().to_owned(),
        }
    }

    fn image(&self) -> Vec<f32> {
        let v = match self {
            AnyBench::Extract(b) => &b.vessels()[0],
            AnyBench::Distill(b) => &b.vessels()[0],
        };
        v.layers.image().map(<[f32]>::to_vec).unwrap_or_default()
    }
}

fn bench_episodes(args: &BenchArgs, distill: bool) -> anyhow::Result<()> {
    anyhow::ensure!(args.episodes > 0, "the number of episodes must be positive");
    let data_set = args.data.data_set();
    let mut bench = if distill {
        AnyBench::Distill(DistillBench::new(&DistillConfig::new(data_set))?)
    } else {
        let kind = match args.env.trim_start_matches("gomdp/") {
            "GenWurtzExtract-v2" => ExtractKind::WurtzV2,
            "WaterOilExtract-v0" => ExtractKind::WaterOilV0,
            other => anyhow::bail!("unknown extraction bench `{other}`; known: GenWurtzExtract-v2, WaterOilExtract-v0"),
        };
        AnyBench::Extract(ExtractBench::new(kind, &ExtractConfig::new(data_set))?)
    };
    let name = if distill { "GenWurtzDistill-v2".to_owned() } else { args.env.trim_start_matches("gomdp/").to_owned() };
    let given: Option<Vec<usize>> = match &args.actions {
        None => None,
        Some(list) => Some(
            list.split(',')
                .map(|s| s.trim().parse::<usize>().with_context(|| format!("`{s}` in --actions is not an action index")))
                .collect::<anyhow::Result<Vec<usize>>>()?,
        ),
    };
    let n_actions = match bench.env().action_space() {
        gomdp_core::Space::Discrete { n } => usize::try_from(*n)?,
        other => anyhow::bail!("expected a discrete action space, got {other}"),
    };
    let bar = ProgressBar::new(args.episodes);
    bar.set_style(ProgressStyle::with_template("{bar:40} {pos}/{len} episodes {elapsed}").unwrap_or_else(|_| ProgressStyle::default_bar()));
    let mut per_target: Vec<(String, Vec<f64>)> = Vec::new();
    for k in 0..args.episodes {
        let seed = args.seed + k;
        let (_, info) = bench.env().reset(Some(seed))?;
        let salt = matches!(info.get("salt"), Some(gomdp_core::InfoValue::Bool(true)));
        let seq: Option<Vec<usize>> = match (&given, args.policy) {
            (Some(list), _) => Some(list.clone()),
            (None, LabPolicy::Heuristic) => Some(match (&bench, distill) {
                (_, true) => wurtz_distill_heuristic(args.level, salt),
                (AnyBench::Extract(b), false) if b.kind() == ExtractKind::WaterOilV0 => water_oil_heuristic(args.level),
                _ => wurtz_extract_heuristic(args.level),
            }),
            (None, LabPolicy::Random) => None,
        };
        let mut rng = gomdp_core::EnvRng::from_seed(gomdp_core::derive_seed(args.seed, k));
        let space = bench.env().action_space().clone();
        let mut ret = 0.0;
        let mut images = vec![bench.image()];
        let mut taken = Vec::new();
        for step in 0.. {
            let a = match &seq {
                Some(list) => match list.get(step) {
                    Some(a) => *a,
                    None => break,
                },
                None => match space.sample(rng.rng()) {
                    Action::Discrete(a) => a,
                    other => anyhow::bail!("unexpected random action {other:?}"),
                },
            };
            anyhow::ensure!(a < n_actions, "action {a} is outside Discrete({n_actions})");
            let (_, r, done, truncated, _) = bench.env().step(&Action::Discrete(a))?;
            ret += r;
            taken.push(a);
            images.push(bench.image());
            if done || truncated {
                break;
            }
        }
        if k == 0 {
            if let Some(path) = &args.layers_plot {
                let values: Vec<Vec<f64>> = (0..100).map(|p| images.iter().map(|img| img.get(p).map_or(f64::NAN, |x| f64::from(*x))).collect()).collect();
                let grid = Grid { values, x_range: (0.0, images.len() as f64), y_range: (0.0, 100.0), value_range: Some((0.0, 1.0)), annotate: false };
                heatmap(path, &Axes::new(format!("{name}: layers of vessel 0 (seed {seed})"), "step", "pixel (0 = bottom)"), &grid, &[])?;
            }
            if let Some(path) = &args.actions_plot {
                let points: Vec<(f64, f64)> = taken.iter().enumerate().map(|(i, a)| (i as f64, *a as f64)).collect();
                scatter_plot(path, &Axes::new(format!("{name}: actions (seed {seed}), return {ret:.4}"), "step", "action index").with_y_range(-0.5, n_actions as f64 - 0.5), &[Series::new("action", points, 0)])?;
            }
            if given.is_some() || args.episodes == 1 {
                println!("seed {seed}, target {}: actions {taken:?}, return {ret:.10}", bench.target());
            }
        }
        let target = bench.target();
        match per_target.iter_mut().find(|(t, _)| *t == target) {
            Some((_, r)) => r.push(ret),
            None => per_target.push((target, vec![ret])),
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    let policy = if given.is_some() { "given actions".to_owned() } else { format!("{:?} (level {})", args.policy, args.level) };
    println!("{name} with {policy}, data set {}, seeds {}..{}", data_set.name(), args.seed, args.seed + args.episodes - 1);
    println!("{:<26} {:>8} {:>12} {:>12} {:>12}", "target", "episodes", "mean return", "min", "max");
    let mut all = Vec::new();
    for (target, returns) in &per_target {
        let mean = returns.iter().sum::<f64>() / returns.len() as f64;
        let min = returns.iter().copied().fold(f64::INFINITY, f64::min);
        let max = returns.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        println!("{target:<26} {:>8} {mean:>12.6} {min:>12.6} {max:>12.6}", returns.len());
        all.extend_from_slice(returns);
    }
    println!("{:<26} {:>8} {:>12.6}", "all", all.len(), all.iter().sum::<f64>() / all.len() as f64);
    Ok(())
}
