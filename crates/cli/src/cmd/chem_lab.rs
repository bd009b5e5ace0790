//! `gomdp chem workflow|extract|distill`: the ChemGymRL lab (thesis §6.3.2) chaining the
//! reaction, extraction and distillation benches, and episodes of the extraction and
//! distillation benches with the original's heuristics, random actions or a given action list.
//! `gomdp chem run` and `gomdp chem replay` (in `chem.rs`) call [`run_bench_episodes`] and
//! [`replay_bench`] here when their `--env` is a lab bench.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Context as _;
use clap::{Args, Subcommand, ValueEnum};
use gomdp_chem::{DataSet, Driver, LabConfig, VesselState, Workflow, run_workflow};
pub use gomdp_experiments::chem_lab::{LAB_BENCH_IDS, LabBench};
use gomdp_experiments::chem_lab::{EpisodePolicy, Recording, play_episode, plot_layers};
use gomdp_experiments::plot::action_strips;
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;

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
    /// The original's random actions: gymnasium's `env.action_space.sample()` after
    /// `env.reset(seed)` (numpy's `default_rng(seed)`), so episode k plays the original's random
    /// episode k.
    OriginalRandom,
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

/// What a run of lab-bench episodes does: `gomdp chem extract|distill` and `gomdp chem run` on
/// a lab bench build one of these and call [`run_bench_episodes`].
#[derive(Debug, Clone)]
pub struct LabRun<'a> {
    /// Which bench.
    pub bench: LabBench,
    /// Policy (unused when `actions` is given).
    pub policy: LabPolicy,
    /// Heuristic level (2 or 3).
    pub level: u8,
    /// Actions to take instead of a policy in every episode.
    pub actions: Option<Vec<usize>>,
    /// Number of episodes; episode k resets with seed `seed + k`.
    pub episodes: u64,
    /// Reset seed of the first episode.
    pub seed: u64,
    /// Data set.
    pub data: LabData,
    /// Layer image of the first episode's vessel 0 to this PNG.
    pub layers_plot: Option<&'a Path>,
    /// Action sequence of the first episode to this PNG.
    pub actions_plot: Option<&'a Path>,
}

/// Runs a lab subcommand.
pub fn run(cmd: LabCommand) -> anyhow::Result<()> {
    match cmd {
        LabCommand::Workflow(args) => workflow(&args),
        LabCommand::Extract(args) => {
            let full = gomdp_registry::registry().spec(&args.env)?.id;
            let bench = LabBench::from_id(full)
                .filter(|b| *b != LabBench::WurtzDistill)
                .with_context(|| format!("{full} is not an extraction bench; `gomdp chem extract` takes GenWurtzExtract-v2, WaterOilExtract-v0"))?;
            run_bench_episodes(&args.lab_run(bench)?)
        }
        LabCommand::Distill(args) => run_bench_episodes(&args.lab_run(LabBench::WurtzDistill)?),
    }
}

impl BenchArgs {
    fn lab_run(&self, bench: LabBench) -> anyhow::Result<LabRun<'_>> {
        let actions = match &self.actions {
            None => None,
            Some(list) => Some(
                list.split(',')
                    .map(|s| s.trim().parse::<usize>().with_context(|| format!("`{s}` in --actions is not an action index")))
                    .collect::<anyhow::Result<Vec<usize>>>()?,
            ),
        };
        Ok(LabRun {
            bench,
            policy: self.policy,
            level: self.level,
            actions,
            episodes: self.episodes,
            seed: self.seed,
            data: self.data,
            layers_plot: self.layers_plot.as_deref(),
            actions_plot: self.actions_plot.as_deref(),
        })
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

/// Runs `run.episodes` episodes and prints the returns per target (the output of `gomdp chem
/// extract|distill`, and of `gomdp chem run` on a lab bench).
pub fn run_bench_episodes(run: &LabRun<'_>) -> anyhow::Result<()> {
    anyhow::ensure!(run.episodes > 0, "the number of episodes must be positive");
    anyhow::ensure!(run.seed.checked_add(run.episodes - 1).is_some(), "--seed {} with --episodes {} runs past the largest seed {}: episode k resets with seed SEED + k", run.seed, run.episodes, u64::MAX);
    let data_set = run.data.data_set();
    let mut bench = run.bench.build(data_set)?;
    let name = run.bench.id();
    let bar = ProgressBar::new(run.episodes);
    bar.set_style(ProgressStyle::with_template("{bar:40} {pos}/{len} episodes {elapsed}").unwrap_or_else(|_| ProgressStyle::default_bar()));
    let mut per_target: Vec<(String, Vec<f64>)> = Vec::new();
    for k in 0..run.episodes {
        let seed = run.seed + k;
        let mut policy = match (&run.actions, run.policy) {
            (Some(list), _) => EpisodePolicy::Given(list),
            (None, LabPolicy::Heuristic) => EpisodePolicy::Heuristic(run.level),
            (None, LabPolicy::Random) => EpisodePolicy::Random(Box::new(gomdp_core::EnvRng::from_seed(gomdp_core::derive_seed(run.seed, k)))),
            (None, LabPolicy::OriginalRandom) => EpisodePolicy::OriginalRandom,
        };
        let first = k == 0 && (run.layers_plot.is_some() || run.actions_plot.is_some());
        let played = play_episode(&mut bench, run.bench, seed, &mut policy, if first { Recording::Full } else { Recording::Returns })?;
        let ret = played.episodic_return;
        if k == 0 {
            if let Some(path) = run.layers_plot {
                plot_layers(path, &format!("{name}: layers of vessel 0 (seed {seed})"), &played.images)?;
            }
            if let Some(path) = run.actions_plot {
                let strip = run.bench.action_strip(format!("seed {seed}, {}: {ret:.4}", played.target), &played.actions, &mut Vec::new());
                action_strips(path, &format!("{name}: actions (× = repeats)"), &[strip])?;
            }
            if run.actions.is_some() || run.episodes == 1 {
                println!("seed {seed}, target {}: actions {:?}, return {ret:.10}", played.target, played.actions);
            }
        }
        match per_target.iter_mut().find(|(t, _)| *t == played.target) {
            Some((_, r)) => r.push(ret),
            None => per_target.push((played.target, vec![ret])),
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    let policy = match (&run.actions, run.policy) {
        (Some(_), _) => "given actions".to_owned(),
        (None, LabPolicy::Heuristic) => format!("Heuristic (level {})", run.level),
        (None, LabPolicy::Random) => "Random".to_owned(),
        (None, LabPolicy::OriginalRandom) => "the original's random actions".to_owned(),
    };
    println!("{name} with {policy}, data set {}, seeds {}..{}", data_set.name(), run.seed, run.seed + (run.episodes - 1));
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

/// The JSON record `gomdp chem replay` prints for a lab bench (the field names follow the
/// reaction benches' `EpisodeTrace` where they apply).
#[derive(Debug, Serialize)]
struct LabEpisodeRecord {
    /// Format of this record.
    format_version: u32,
    /// Environment id, with the `gomdp/` namespace.
    env: String,
    /// Reset seed.
    seed: u64,
    /// Data set.
    data: &'static str,
    /// Target material.
    target: String,
    /// Sum of the rewards.
    episodic_return: f64,
    /// Actions taken.
    actions: Vec<usize>,
    /// Every vessel after reset.
    initial_vessels: Vec<VesselState>,
    /// One entry per step.
    steps: Vec<LabStepRecord>,
    /// Every vessel at the end (the last step's vessels).
    final_vessels: Vec<VesselState>,
}

/// One step of a [`LabEpisodeRecord`].
#[derive(Debug, Serialize)]
struct LabStepRecord {
    /// Step number, from 1.
    step: usize,
    /// Action index.
    action: usize,
    /// Reward of the step.
    reward: f64,
    /// Every vessel after the step.
    vessels: Vec<VesselState>,
}

/// Reads a JSON list of discrete action indices (`[25, 9, 39, 40]`) from `text`, naming what is
/// wrong with it.
pub fn parse_action_indices(text: &str, source: &str) -> anyhow::Result<Vec<usize>> {
    anyhow::ensure!(!text.trim().is_empty(), "{source} is empty; expected a JSON list of action indices such as [25, 9, 39, 40]");
    let value: serde_json::Value = serde_json::from_str(text).with_context(|| format!("{source} is not JSON; expected a list of action indices such as [25, 9, 39, 40]"))?;
    let serde_json::Value::Array(items) = value else {
        anyhow::bail!("{source} holds `{value}`, not a JSON list of action indices such as [25, 9, 39, 40]");
    };
    anyhow::ensure!(!items.is_empty(), "{source} holds an empty list; an episode needs at least one action");
    items
        .iter()
        .enumerate()
        .map(|(idx, item)| {
            item.as_u64()
                .and_then(|a| usize::try_from(a).ok())
                .with_context(|| format!("element {} of {source} (`{item}`) is not an action index (a non-negative integer)", idx + 1))
        })
        .collect()
}

/// Replays `actions` on `lab` from `seed` and prints the episode as JSON; the episode must end
/// exactly with the last action, as the reaction benches' replay asks.
pub fn replay_bench(lab: LabBench, data: LabData, seed: u64, actions: &[usize]) -> anyhow::Result<()> {
    let data_set = data.data_set();
    let mut bench = lab.build(data_set)?;
    let n_actions = bench.n_actions()?;
    let played = play_episode(&mut bench, lab, seed, &mut EpisodePolicy::Given(actions), Recording::Full)?;
    anyhow::ensure!(
        played.actions.len() == actions.len(),
        "the episode ended after {} of the {} given actions; drop the rest",
        played.actions.len(),
        actions.len()
    );
    anyhow::ensure!(
        played.ended,
        "the episode has not ended after the {} given actions; give more, or end it with action {} (the end action of {})",
        actions.len(),
        n_actions - 1,
        lab.id()
    );
    let mut vessels = played.vessels.into_iter();
    let initial_vessels = vessels.next().unwrap_or_default();
    let steps: Vec<LabStepRecord> = vessels
        .zip(played.actions.iter().zip(&played.rewards))
        .enumerate()
        .map(|(idx, (vessels, (action, reward)))| LabStepRecord { step: idx + 1, action: *action, reward: *reward, vessels })
        .collect();
    let final_vessels = steps.last().map_or_else(|| initial_vessels.clone(), |s| s.vessels.clone());
    let record = LabEpisodeRecord {
        format_version: 1,
        env: format!("gomdp/{}", lab.id()),
        seed,
        data: data_set.name(),
        target: played.target,
        episodic_return: played.episodic_return,
        actions: played.actions,
        initial_vessels,
        steps,
        final_vessels,
    };
    // A write error (a closed pipe) returns instead of panicking like `println!`.
    writeln!(std::io::stdout().lock(), "{}", serde_json::to_string_pretty(&record)?)?;
    Ok(())
}
