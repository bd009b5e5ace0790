//! `gomdp chem workflow|extract|distill`: the ChemGymRL lab (thesis §6.3.2) chaining the
//! reaction, extraction and distillation benches, and episodes of the extraction and
//! distillation benches with the original's heuristics, random actions or a given action list.
//! `gomdp chem run` and `gomdp chem replay` (in `chem.rs`) call [`run_bench_episodes`] and
//! [`replay_bench`] here when their `--env` is a lab bench.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Context as _;
use clap::{Args, Subcommand, ValueEnum};
use gomdp_chem::{
    DataSet, DistillBench, DistillConfig, Driver, ExtractBench, ExtractConfig, ExtractKind, LabConfig, LayeredVessel, VesselState, Workflow, run_workflow, water_oil_heuristic,
    wurtz_distill_heuristic, wurtz_extract_heuristic,
};
use gomdp_core::{Action, Env};
use gomdp_experiments::plot::{Axes, Grid, Series, heatmap, scatter_plot};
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

/// The extraction and distillation benches that `gomdp chem run|replay|extract|distill` drive.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LabBench {
    /// `GenWurtzExtract-v2`.
    WurtzExtract,
    /// `WaterOilExtract-v0`.
    WaterOilExtract,
    /// `GenWurtzDistill-v2`.
    WurtzDistill,
}

/// Ids of the lab benches, without the `gomdp/` namespace.
pub const LAB_BENCH_IDS: [&str; 3] = ["GenWurtzExtract-v2", "WaterOilExtract-v0", "GenWurtzDistill-v2"];

impl LabBench {
    /// The bench named `id` (with or without the `gomdp/` prefix), if it is a lab bench.
    #[must_use]
    pub fn from_id(id: &str) -> Option<LabBench> {
        match id.strip_prefix("gomdp/").unwrap_or(id) {
            "GenWurtzExtract-v2" => Some(LabBench::WurtzExtract),
            "WaterOilExtract-v0" => Some(LabBench::WaterOilExtract),
            "GenWurtzDistill-v2" => Some(LabBench::WurtzDistill),
            _ => None,
        }
    }

    /// The original's id, without the namespace.
    #[must_use]
    pub fn id(self) -> &'static str {
        match self {
            LabBench::WurtzExtract => ExtractKind::WurtzV2.id(),
            LabBench::WaterOilExtract => ExtractKind::WaterOilV0.id(),
            LabBench::WurtzDistill => LAB_BENCH_IDS[2],
        }
    }

    fn build(self, data_set: DataSet) -> anyhow::Result<AnyBench> {
        Ok(match self {
            LabBench::WurtzExtract => AnyBench::Extract(ExtractBench::new(ExtractKind::WurtzV2, &ExtractConfig::new(data_set))?),
            LabBench::WaterOilExtract => AnyBench::Extract(ExtractBench::new(ExtractKind::WaterOilV0, &ExtractConfig::new(data_set))?),
            LabBench::WurtzDistill => AnyBench::Distill(DistillBench::new(&DistillConfig::new(data_set))?),
        })
    }

    /// The original's heuristic action sequence at `level` (the distillation one depends on
    /// whether the episode has salt).
    fn heuristic(self, level: u8, salt: bool) -> Vec<usize> {
        match self {
            LabBench::WurtzExtract => wurtz_extract_heuristic(level),
            LabBench::WaterOilExtract => water_oil_heuristic(level),
            LabBench::WurtzDistill => wurtz_distill_heuristic(level, salt),
        }
    }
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
            let bench = LabBench::from_id(&args.env)
                .filter(|b| *b != LabBench::WurtzDistill)
                .with_context(|| format!("unknown extraction bench `{}`; known: GenWurtzExtract-v2, WaterOilExtract-v0", args.env.trim_start_matches("gomdp/")))?;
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

    fn vessels(&self) -> &[LayeredVessel] {
        match self {
            AnyBench::Extract(b) => b.vessels(),
            AnyBench::Distill(b) => b.vessels(),
        }
    }

    fn image(&self) -> Vec<f32> {
        self.vessels()[0].layers.image().map(<[f32]>::to_vec).unwrap_or_default()
    }

    fn vessel_states(&self) -> Vec<VesselState> {
        self.vessels().iter().map(|v| VesselState::of(&v.vessel)).collect()
    }

    fn n_actions(&mut self) -> anyhow::Result<usize> {
        match self.env().action_space() {
            gomdp_core::Space::Discrete { n } => Ok(usize::try_from(*n)?),
            other => anyhow::bail!("expected a discrete action space, got {other}"),
        }
    }
}

/// Where an episode's actions come from.
enum Chooser<'a> {
    /// This list, in order; the episode stops when it runs out.
    Given(&'a [usize]),
    /// The bench's heuristic at this level.
    Heuristic(u8),
    /// Uniform random actions from this stream.
    Random(Box<gomdp_core::EnvRng>),
}

/// How much of an episode to keep.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Recording {
    /// Actions, rewards and the return.
    Returns,
    /// Also vessel 0's layer image and every vessel after reset and after each step.
    Full,
}

/// One played episode.
struct Played {
    target: String,
    actions: Vec<usize>,
    rewards: Vec<f64>,
    episodic_return: f64,
    /// Whether the bench ended the episode (terminated or truncated).
    ended: bool,
    /// Vessel 0's layer image after reset and after each step (with [`Recording::Full`]).
    images: Vec<Vec<f32>>,
    /// Every vessel after reset and after each step (with [`Recording::Full`]).
    vessels: Vec<Vec<VesselState>>,
}

/// Resets `bench` with `seed` and steps it with the actions of `chooser` until the episode ends
/// (or a given list runs out).
fn play(bench: &mut AnyBench, lab: LabBench, seed: u64, chooser: &mut Chooser<'_>, recording: Recording) -> anyhow::Result<Played> {
    let n_actions = bench.n_actions()?;
    let (_, info) = bench.env().reset(Some(seed))?;
    let salt = matches!(info.get("salt"), Some(gomdp_core::InfoValue::Bool(true)));
    let heuristic = match chooser {
        Chooser::Heuristic(level) => lab.heuristic(*level, salt),
        _ => Vec::new(),
    };
    let space = bench.env().action_space().clone();
    let full = recording == Recording::Full;
    let mut played = Played {
        target: bench.target(),
        actions: Vec::new(),
        rewards: Vec::new(),
        episodic_return: 0.0,
        ended: false,
        images: if full { vec![bench.image()] } else { Vec::new() },
        vessels: if full { vec![bench.vessel_states()] } else { Vec::new() },
    };
    for step in 0.. {
        let a = match chooser {
            Chooser::Given(list) => match list.get(step) {
                Some(a) => *a,
                None => break,
            },
            Chooser::Heuristic(_) => match heuristic.get(step) {
                Some(a) => *a,
                None => break,
            },
            Chooser::Random(rng) => match space.sample(rng.rng()) {
                Action::Discrete(a) => a,
                other => anyhow::bail!("unexpected random action {other:?}"),
            },
        };
        anyhow::ensure!(a < n_actions, "action {a} (number {} of the list) is outside Discrete({n_actions}) of {}", step + 1, lab.id());
        let (_, r, done, truncated, _) = bench.env().step(&Action::Discrete(a))?;
        played.episodic_return += r;
        played.actions.push(a);
        played.rewards.push(r);
        if full {
            played.images.push(bench.image());
            played.vessels.push(bench.vessel_states());
        }
        if done || truncated {
            played.ended = true;
            break;
        }
    }
    Ok(played)
}

/// Runs `run.episodes` episodes and prints the returns per target (the output of `gomdp chem
/// extract|distill`, and of `gomdp chem run` on a lab bench).
pub fn run_bench_episodes(run: &LabRun<'_>) -> anyhow::Result<()> {
    anyhow::ensure!(run.episodes > 0, "the number of episodes must be positive");
    let data_set = run.data.data_set();
    let mut bench = run.bench.build(data_set)?;
    let name = run.bench.id();
    let n_actions = bench.n_actions()?;
    let bar = ProgressBar::new(run.episodes);
    bar.set_style(ProgressStyle::with_template("{bar:40} {pos}/{len} episodes {elapsed}").unwrap_or_else(|_| ProgressStyle::default_bar()));
    let mut per_target: Vec<(String, Vec<f64>)> = Vec::new();
    for k in 0..run.episodes {
        let seed = run.seed + k;
        let mut chooser = match (&run.actions, run.policy) {
            (Some(list), _) => Chooser::Given(list),
            (None, LabPolicy::Heuristic) => Chooser::Heuristic(run.level),
            (None, LabPolicy::Random) => Chooser::Random(Box::new(gomdp_core::EnvRng::from_seed(gomdp_core::derive_seed(run.seed, k)))),
        };
        let first = k == 0 && (run.layers_plot.is_some() || run.actions_plot.is_some());
        let played = play(&mut bench, run.bench, seed, &mut chooser, if first { Recording::Full } else { Recording::Returns })?;
        let ret = played.episodic_return;
        if k == 0 {
            if let Some(path) = run.layers_plot {
                let images = &played.images;
                let values: Vec<Vec<f64>> = (0..100).map(|p| images.iter().map(|img| img.get(p).map_or(f64::NAN, |x| f64::from(*x))).collect()).collect();
                let grid = Grid { values, x_range: (0.0, images.len() as f64), y_range: (0.0, 100.0), value_range: Some((0.0, 1.0)), annotate: false };
                heatmap(path, &Axes::new(format!("{name}: layers of vessel 0 (seed {seed})"), "step", "pixel (0 = bottom)"), &grid, &[])?;
            }
            if let Some(path) = run.actions_plot {
                let points: Vec<(f64, f64)> = played.actions.iter().enumerate().map(|(i, a)| (i as f64, *a as f64)).collect();
                scatter_plot(path, &Axes::new(format!("{name}: actions (seed {seed}), return {ret:.4}"), "step", "action index").with_y_range(-0.5, n_actions as f64 - 0.5), &[Series::new("action", points, 0)])?;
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
    };
    println!("{name} with {policy}, data set {}, seeds {}..{}", data_set.name(), run.seed, run.seed + run.episodes - 1);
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
    let played = play(&mut bench, lab, seed, &mut Chooser::Given(actions), Recording::Full)?;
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
