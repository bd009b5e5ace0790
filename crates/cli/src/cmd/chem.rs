//! `gomdp chem`: run and replay the ChemGymRL benches (reaction benches here, extraction and
//! distillation benches through `chem_lab.rs`), list materials and reactions, measure UV-Vis
//! spectra (thesis chapter 6).

use std::io::Write as _;
use std::path::PathBuf;

use anyhow::Context as _;
use clap::{Args, Subcommand, ValueEnum};
use gomdp_chem::{Catalog, DataSet, REACTION_BENCH_IDS, ReactionEnv, ReactionPolicy, Spectrometer, Spectrum, Vessel, replay, run_episode};
use gomdp_core::{Action, EnvOptions, derive_seed};
use indicatif::{ProgressBar, ProgressStyle};

use super::chem_lab::{LAB_BENCH_IDS, LabBench, LabData, LabPolicy, LabRun, parse_action_indices, replay_bench, run_bench_episodes};

/// Subcommands of `gomdp chem`.
#[derive(Debug, Subcommand)]
pub enum ChemCommand {
    /// Run bench episodes with a policy and print returns per target.
    ///
    /// Any reaction, extraction or distillation bench. Episode k resets with seed SEED + k, which draws the same target as the original
    /// ChemGymRL's `reset(seed=SEED + k)`. Prints the mean, min and max return per target. On
    /// the extraction and distillation benches this is `gomdp chem extract` / `gomdp chem
    /// distill` (same episodes, same output).
    #[command(alias = "react")]
    Run(RunArgs),
    /// Replay a JSON list of actions from a seed and print the episode as JSON.
    ///
    /// Reaction benches: the actions are vectors (`[[1, 1, 0, 0, 1], ...]`; one 9-vector for a
    /// bandit); the output has `format_version`, `env`, `seed`, `target`, `episodic_return`,
    /// `actions`, `reaction_vessel` (the reaction vessel after reset and after every step) and
    /// `final_vessels` (the amount of every material in every vessel at the end).
    ///
    /// Extraction and distillation benches: the actions are discrete indices (`[25, 9, 39, 2,
    /// 4, 4, 4, 4, 40]`); the output has `format_version`, `env`, `seed`, `data`, `target`,
    /// `episodic_return`, `actions`, `initial_vessels` (every vessel after reset), `steps` (per
    /// step: `step` from 1, `action`, `reward`, and `vessels`, every vessel after the step) and
    /// `final_vessels`. A vessel is `label`, `temperature` (K), `filled_volume` (L) and
    /// `materials` (`name`, `mol`).
    ///
    /// In both, the episode must end exactly with the last action (on the extraction and
    /// distillation benches the last action index is the end action).
    Replay(ReplayArgs),
    /// List the materials of a data set (optionally with your own materials file).
    Materials(DataArgs),
    /// List the reaction sets of a data set with their atom balance.
    Reactions(DataArgs),
    /// Measure the UV-Vis spectrum of a vessel you describe.
    ///
    /// Prints one `wavelength_nm absorbance` line per point of the 200-point axis, or plots it.
    Spectrum(SpectrumArgs),
    /// Extraction and distillation benches and the lab workflows.
    #[command(flatten)]
    Lab(super::chem_lab::LabCommand),
}

/// Which policy drives `gomdp chem run`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PolicyName {
    /// The original's hand-written heuristic for the bench.
    Heuristic,
    /// Uniform random actions.
    Random,
    /// The original's random actions on the extraction and distillation benches: gymnasium's
    /// `env.action_space.sample()` after `env.reset(seed)` (numpy's `default_rng(seed)`), so
    /// episode k plays the original's random episode k.
    OriginalRandom,
}

/// Data set choice shared by the subcommands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum DataName {
    /// The original ChemGymRL's values (its results reproduce).
    Chemgymrl,
    /// Physical values where the original is wrong.
    Corrected,
}

impl DataName {
    fn data_set(self) -> DataSet {
        match self {
            DataName::Chemgymrl => DataSet::ChemGymRL,
            DataName::Corrected => DataSet::Corrected,
        }
    }
}

/// Arguments of `gomdp chem run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// Bench id.
    ///
    /// Reaction benches: GenWurtzReact-v2, GenWurtzReact-v0, FictReact-v2, FictReactBandit-v0,
    /// FictReactBandit-v1; extraction and distillation benches: GenWurtzExtract-v2,
    /// WaterOilExtract-v0, GenWurtzDistill-v2 (with or without the `gomdp/` prefix).
    #[arg(long, value_name = "ID", default_value = "GenWurtzReact-v2")]
    env: String,
    /// Policy to run.
    ///
    /// The heuristic is the original's for the bench (none for the bandits); on the extraction
    /// and distillation benches it is the action sequence of `--level`.
    #[arg(long, value_enum, default_value_t = PolicyName::Heuristic)]
    policy: PolicyName,
    /// Heuristic level of the extraction and distillation benches.
    ///
    /// 2 or 3 (default 2), as in `gomdp chem extract`; an error on a reaction bench and with
    /// the random policy.
    #[arg(long, value_name = "LEVEL", value_parser = clap::value_parser!(u8).range(2..=3))]
    level: Option<u8>,
    /// Number of episodes.
    #[arg(long, value_name = "N", default_value_t = 200)]
    episodes: u64,
    /// Reset seed of the first episode.
    #[arg(long, value_name = "SEED", default_value_t = 0)]
    seed: u64,
    /// Data set of materials and reactions.
    #[arg(long, value_enum, default_value_t = DataName::Chemgymrl)]
    data: DataName,
    /// Plot the amounts of every material through the first episode to this PNG.
    ///
    /// Reaction benches only; the extraction and distillation benches take `--layers-plot`
    /// and `--actions-plot`.
    #[arg(long, value_name = "PATH")]
    plot: Option<PathBuf>,
    /// Plot vessel 0's layers over the first episode to this PNG.
    ///
    /// The 100-pixel layer image after reset and after every step (figure 6.3's form);
    /// extraction and distillation benches only.
    #[arg(long, value_name = "PATH")]
    layers_plot: Option<PathBuf>,
    /// Plot the first episode's action sequence to this PNG.
    ///
    /// Figures 6.11/6.13's form; extraction and distillation benches only.
    #[arg(long, value_name = "PATH")]
    actions_plot: Option<PathBuf>,
}

/// Arguments of `gomdp chem replay`.
#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// Bench id (any id `gomdp chem run` takes).
    #[arg(long, value_name = "ID")]
    env: String,
    /// Reset seed.
    #[arg(long, value_name = "SEED")]
    seed: u64,
    /// JSON file with the list of actions.
    ///
    /// Vectors for the reaction benches (`[[1, 1, 0, 0, 1], ...]`), action indices for the
    /// extraction and distillation benches (`[25, 9, 39, 40]`).
    #[arg(long, value_name = "PATH")]
    actions: PathBuf,
    /// Data set of materials and reactions.
    #[arg(long, value_enum, default_value_t = DataName::Chemgymrl)]
    data: DataName,
}

/// Arguments of `gomdp chem materials` and `gomdp chem reactions`.
#[derive(Debug, Args)]
pub struct DataArgs {
    /// Data set of materials and reactions.
    #[arg(long, value_enum, default_value_t = DataName::Chemgymrl)]
    data: DataName,
    /// Also load this materials TOML file (validated; bad fields are named).
    #[arg(long, value_name = "PATH")]
    materials_file: Option<PathBuf>,
    /// Also load this reactions TOML file (validated; bad fields are named).
    #[arg(long, value_name = "PATH")]
    reactions_file: Option<PathBuf>,
}

/// Arguments of `gomdp chem spectrum`.
#[derive(Debug, Args)]
pub struct SpectrumArgs {
    /// A material and its amount in mol, as NAME=MOL; repeat for several.
    #[arg(long = "material", value_name = "NAME=MOL", required = true)]
    materials: Vec<String>,
    /// Data set of materials.
    #[arg(long, value_enum, default_value_t = DataName::Chemgymrl)]
    data: DataName,
    /// Write a PNG plot here instead of printing the values.
    #[arg(long, value_name = "PATH")]
    plot: Option<PathBuf>,
}

/// Runs a `gomdp chem` subcommand.
pub fn run(cmd: ChemCommand) -> anyhow::Result<()> {
    match cmd {
        ChemCommand::Lab(cmd) => super::chem_lab::run(cmd),
        ChemCommand::Run(args) => run_episodes(&args),
        ChemCommand::Replay(args) => run_replay(&args),
        ChemCommand::Materials(args) => list_materials(&args),
        ChemCommand::Reactions(args) => list_reactions(&args),
        ChemCommand::Spectrum(args) => spectrum(&args),
    }
}

fn options(data: DataName) -> EnvOptions {
    EnvOptions::new().with("data", data.data_set().name())
}

/// Which kind of bench an `--env` id names.
enum BenchId {
    /// A reaction bench (driven by gomdp-chem's `ReactionEnv`).
    Reaction,
    /// An extraction or distillation bench.
    Lab(LabBench),
}

/// Resolves `id` through the public registry (with or without the `gomdp/` namespace), then
/// tells which kind of bench it is.
fn bench_id(id: &str) -> anyhow::Result<BenchId> {
    let registry = gomdp_registry::registry();
    let full = registry.spec(id)?.id;
    if let Some(lab) = LabBench::from_id(full) {
        return Ok(BenchId::Lab(lab));
    }
    if REACTION_BENCH_IDS.contains(&full) {
        return Ok(BenchId::Reaction);
    }
    let benches: Vec<&str> = REACTION_BENCH_IDS.iter().copied().chain(LAB_BENCH_IDS).map(|k| k.strip_prefix("gomdp/").unwrap_or(k)).collect();
    anyhow::bail!("{full} is not a reaction, extraction or distillation bench; `gomdp chem run` and `replay` take {}", benches.join(", "))
}

impl DataName {
    fn lab(self) -> LabData {
        match self {
            DataName::Chemgymrl => LabData::Chemgymrl,
            DataName::Corrected => LabData::Corrected,
        }
    }
}

fn run_episodes(args: &RunArgs) -> anyhow::Result<()> {
    anyhow::ensure!(args.episodes > 0, "the number of episodes must be positive");
    anyhow::ensure!(args.seed.checked_add(args.episodes - 1).is_some(), "--seed {} with --episodes {} runs past the largest seed {}: episode k resets with seed SEED + k", args.seed, args.episodes, u64::MAX);
    match bench_id(&args.env)? {
        BenchId::Lab(lab) => return run_lab_episodes(args, lab),
        BenchId::Reaction => {
            let lab_only = [("--level", args.level.is_some()), ("--layers-plot", args.layers_plot.is_some()), ("--actions-plot", args.actions_plot.is_some())];
            if let Some((option, _)) = lab_only.iter().find(|(_, given)| *given) {
                anyhow::bail!("{option} applies to the extraction and distillation benches, not to the reaction bench {}", args.env);
            }
        }
    }
    let mut env = ReactionEnv::make(&args.env, &options(args.data)).with_context(|| format!("building {}", args.env))?;
    let dim = gomdp_core::Env::action_space(&env).flat_dim();
    let bar = ProgressBar::new(args.episodes);
    bar.set_style(ProgressStyle::with_template("{bar:40} {pos}/{len} episodes {elapsed}").unwrap_or_else(|_| ProgressStyle::default_bar()));
    let mut per_target: Vec<(String, Vec<f64>)> = Vec::new();
    for k in 0..args.episodes {
        let seed = args.seed + k;
        let mut policy = match args.policy {
            PolicyName::Heuristic => env.heuristic()?,
            PolicyName::Random => ReactionPolicy::random(dim, derive_seed(args.seed, k)),
            PolicyName::OriginalRandom => anyhow::bail!("--policy original-random replays gymnasium's discrete action samples; it applies to the extraction and distillation benches, not to the reaction bench {}", args.env),
        };
        let trace = run_episode(&mut env, &args.env, seed, &mut |obs| match policy.act(obs) {
            Action::Continuous(a) => a,
            _ => Vec::new(),
        })?;
        if k == 0
            && let Some(path) = &args.plot
        {
            gomdp_experiments::chem::plot_amounts(path, &trace, env.bench().vessels()[0].default_dt)?;
        }
        match per_target.iter_mut().find(|(t, _)| *t == trace.target) {
            Some((_, returns)) => returns.push(trace.episodic_return),
            None => per_target.push((trace.target.clone(), vec![trace.episodic_return])),
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    println!("{} with the {:?} policy, data set {}, seeds {}..{}", args.env, args.policy, args.data.data_set().name(), args.seed, args.seed + (args.episodes - 1));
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

/// `gomdp chem run` on an extraction or distillation bench: `gomdp chem extract|distill`'s episodes.
fn run_lab_episodes(args: &RunArgs, lab: LabBench) -> anyhow::Result<()> {
    anyhow::ensure!(args.plot.is_none(), "--plot draws the reaction benches' amounts; {} takes --layers-plot or --actions-plot", args.env);
    let policy = match args.policy {
        PolicyName::Heuristic => LabPolicy::Heuristic,
        PolicyName::Random | PolicyName::OriginalRandom => {
            anyhow::ensure!(args.level.is_none(), "--level sets the heuristic's level; it does nothing with the random policy on {}", args.env);
            if args.policy == PolicyName::Random { LabPolicy::Random } else { LabPolicy::OriginalRandom }
        }
    };
    run_bench_episodes(&LabRun {
        bench: lab,
        policy,
        level: args.level.unwrap_or(2),
        actions: None,
        episodes: args.episodes,
        seed: args.seed,
        data: args.data.lab(),
        layers_plot: args.layers_plot.as_deref(),
        actions_plot: args.actions_plot.as_deref(),
    })
}

fn run_replay(args: &ReplayArgs) -> anyhow::Result<()> {
    let kind = bench_id(&args.env)?;
    let text = std::fs::read_to_string(&args.actions).with_context(|| format!("reading {}", args.actions.display()))?;
    if let BenchId::Lab(lab) = kind {
        let actions = parse_action_indices(&text, &args.actions.display().to_string())?;
        return replay_bench(lab, args.data.lab(), args.seed, &actions);
    }
    let actions: Vec<Vec<f32>> = serde_json::from_str(&text).with_context(|| format!("{} must hold a JSON list of actions (lists of numbers)", args.actions.display()))?;
    let trace = replay(&args.env, &options(args.data), args.seed, &actions)?;
    writeln!(std::io::stdout().lock(), "{}", serde_json::to_string_pretty(&trace)?)?;
    Ok(())
}


fn catalog(args: &DataArgs) -> anyhow::Result<Catalog> {
    let mut catalog = Catalog::builtin(args.data.data_set())?;
    if let Some(path) = &args.materials_file {
        catalog.add_materials_file(path)?;
    }
    if let Some(path) = &args.reactions_file {
        catalog.add_reactions_file(path)?;
    }
    Ok(catalog)
}

fn list_materials(args: &DataArgs) -> anyhow::Result<()> {
    let catalog = catalog(args)?;
    println!(
        "{:<24} {:<10} {:>9} {:<7} {:>8} {:>9} {:>9} {:>9} {:>5} {:>7}",
        "name", "formula", "M g/mol", "phase", "ρ g/cm3", "bp K", "mp K", "cp J/gK", "peaks", "role"
    );
    for m in catalog.materials() {
        let formula = m.formula.as_ref().map_or("-".to_owned(), |f| f.elements.iter().map(|(s, n)| if *n == 1 { s.clone() } else { format!("{s}{n}") }).collect());
        let role = match (m.solvent, m.solute) {
            (true, _) => "solvent",
            (false, true) => "solute",
            _ => "-",
        };
        println!(
            "{:<24} {:<10} {:>9.3} {:<7} {:>8.4} {:>9.2} {:>9.2} {:>9.4} {:>5} {:>7}",
            m.name,
            formula,
            m.molar_mass,
            m.phase.name(),
            m.current_density(),
            m.boiling_point,
            m.melting_point,
            m.specific_heat,
            m.peaks().len(),
            role
        );
    }
    Ok(())
}

fn list_reactions(args: &DataArgs) -> anyhow::Result<()> {
    let catalog = catalog(args)?;
    for set in catalog.reaction_sets() {
        println!("{}: {}", set.name, set.description);
        let balance = set.atom_imbalances();
        for (idx, r) in set.reactions.iter().enumerate() {
            let status = match &balance {
                None => "atoms: no formulas".to_owned(),
                Some(list) => {
                    let bad: Vec<String> = list.iter().filter(|b| b.reaction == idx).map(|b| format!("{} {:+}", b.element, b.excess)).collect();
                    if bad.is_empty() { "atoms balanced".to_owned() } else { format!("atoms NOT balanced: {}", bad.join(", ")) }
                }
            };
            println!("  {:<60} A = {:<8} Ea = {:<8} J/mol  {status}", r.equation, r.pre_exponential, r.activation_energy);
        }
    }
    Ok(())
}

fn spectrum(args: &SpectrumArgs) -> anyhow::Result<()> {
    let catalog = Catalog::builtin(args.data.data_set())?;
    let mut vessel = Vessel::new("cuvette", 1.0);
    let mut names = Vec::new();
    for spec in &args.materials {
        let (name, mol) = spec.rsplit_once('=').with_context(|| format!("`{spec}` is not NAME=MOL"))?;
        let mol: f64 = mol.trim().parse().with_context(|| format!("`{mol}` in `{spec}` is not a number of mol"))?;
        vessel.add(catalog.material(name.trim())?, mol)?;
        names.push(spec.clone());
    }
    let spectrum = Spectrometer.measure(&vessel);
    if let Some(path) = &args.plot {
        gomdp_experiments::chem::plot_spectra(path, &format!("UV-Vis spectrum of {}", names.join(", ")), &[(names.join(", "), spectrum)])?;
        println!("wrote {}", path.display());
        return Ok(());
    }
    println!("# filled volume {:.6} L", vessel.filled_volume());
    println!("# wavelength_nm absorbance");
    for (w, a) in Spectrum::wavelengths_nm().iter().zip(&spectrum.absorbance) {
        println!("{w:.1} {a:.6}");
    }
    Ok(())
}
