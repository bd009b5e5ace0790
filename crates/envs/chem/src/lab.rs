//! The lab (thesis §6.3.2, Figure 6.2): vessels handed from bench to bench. The Wurtz workflow
//! RxN → ExT → DiT and the shortcut RxN → DiT, each bench driven by its heuristic or by a
//! policy closure, reporting the purity and amount of the target after every bench.
//!
//! The output vessel of a bench is the input of the next, unchanged (contents, temperature,
//! layer state). Deviation: the original on `main` has no working lab (its `lab/` is
//! non-functional, docs/chemgymrl-reference.md §10 item 11); the hand-over rule "the working vessel that holds the most
//! target" is ours.

use gomdp_core::{Action, Env};

use crate::catalog::DataSet;
use crate::distill::{DistillBench, DistillConfig, wurtz_distill_heuristic};
use crate::error::{Error, Result};
use crate::extract::{ExtractBench, ExtractConfig, ExtractKind, wurtz_extract_heuristic};
use crate::heuristics::wurtz_heuristic;
use crate::layers::LayeredVessel;
use crate::reaction_bench::{ReactionBench, ReactionBenchConfig, ReactionBenchKind};
use crate::vessel::Vessel;

/// The Wurtz products in the original's target order.
const WURTZ_PRODUCTS: [&str; 7] = ["dodecane", "5-methylundecane", "4-ethyldecane", "5,6-dimethyldecane", "4-ethyl-5-methylnonane", "4,5-diethyloctane", "NaCl"];

/// Which chain of benches.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Workflow {
    /// Reaction, extraction, distillation (thesis Figure 6.2).
    Full,
    /// Reaction then distillation directly.
    Shortcut,
}

impl Workflow {
    /// The benches of the workflow in order.
    #[must_use]
    pub fn benches(self) -> &'static [BenchKind] {
        match self {
            Workflow::Full => &[BenchKind::Reaction, BenchKind::Extraction, BenchKind::Distillation],
            Workflow::Shortcut => &[BenchKind::Reaction, BenchKind::Distillation],
        }
    }
}

/// A bench of the lab.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BenchKind {
    /// `GenWurtzReact-v2`.
    Reaction,
    /// `GenWurtzExtract-v2`.
    Extraction,
    /// `GenWurtzDistill-v2`.
    Distillation,
}

impl BenchKind {
    /// Short name (RxN, ExT, DiT).
    #[must_use]
    pub fn short(self) -> &'static str {
        match self {
            BenchKind::Reaction => "RxN",
            BenchKind::Extraction => "ExT",
            BenchKind::Distillation => "DiT",
        }
    }
}

/// Who operates a bench: the original's heuristic or a policy closure mapping the bench's
/// observation to an action (Continuous(5) for RxN, Discrete for ExT/DiT).
pub enum Driver<'a> {
    /// The heuristic of docs/chemgymrl-reference.md §6 (RxN: the target's mask; ExT and DiT: the given level, 2 or 3).
    Heuristic {
        /// Heuristic level for ExT/DiT (ignored for RxN).
        level: u8,
    },
    /// A trained (or any) policy.
    Policy(PolicyFn<'a>),
}

/// A bench policy: observation → action.
pub type PolicyFn<'a> = Box<dyn FnMut(&[f32]) -> Action + 'a>;

impl std::fmt::Debug for Driver<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Driver::Heuristic { level } => write!(f, "Heuristic {{ level: {level} }}"),
            Driver::Policy(_) => write!(f, "Policy(..)"),
        }
    }
}

/// Configuration of a lab run.
#[derive(Debug, Clone, PartialEq)]
pub struct LabConfig {
    /// Data set (and bug fidelity) of every bench.
    pub data_set: DataSet,
    /// The product to make.
    pub target: String,
    /// Run seed; bench b is reset with `derive_seed(seed, b)`.
    pub seed: u64,
}

impl LabConfig {
    /// Dodecane with the original's data, seed 0.
    #[must_use]
    pub fn new(data_set: DataSet) -> LabConfig {
        LabConfig { data_set, target: "dodecane".to_owned(), seed: 0 }
    }
}

/// Amount and purity of the target in a vessel.
#[derive(Debug, Clone, PartialEq)]
pub struct VesselSummary {
    /// Vessel label.
    pub label: String,
    /// Target in mol.
    pub target_mol: f64,
    /// Target mol / all mol (absolute purity, solvents included).
    pub purity: f64,
    /// All mol in the vessel.
    pub total_mol: f64,
}

impl VesselSummary {
    /// Summarises `vessel` for `target`.
    #[must_use]
    pub fn of(vessel: &Vessel, target: &str) -> VesselSummary {
        let total = vessel.total_mol();
        let target_mol = vessel.mol(target);
        VesselSummary { label: vessel.label.clone(), target_mol, purity: if total > 0.0 { target_mol / total } else { 0.0 }, total_mol: total }
    }
}

/// What one bench did.
#[derive(Debug, Clone, PartialEq)]
pub struct StageReport {
    /// Which bench.
    pub bench: BenchKind,
    /// The bench's episode return.
    pub episode_return: f64,
    /// Steps taken.
    pub steps: u32,
    /// Actions taken, formatted.
    pub actions: Vec<String>,
    /// The vessel handed on.
    pub output: VesselSummary,
}

/// Result of a workflow.
#[derive(Debug, Clone, PartialEq)]
pub struct WorkflowReport {
    /// One entry per bench, in order.
    pub stages: Vec<StageReport>,
    /// The final vessel.
    pub product: VesselSummary,
    /// The final vessel itself.
    pub vessel: LayeredVessel,
}

/// Index of the vessel (among the first `n`) holding the most `target`.
pub(crate) fn richest(vessels: &[LayeredVessel], n: usize, target: &str) -> usize {
    (0..n.min(vessels.len())).fold(0, |best, i| if vessels[i].vessel.mol(target) > vessels[best].vessel.mol(target) { i } else { best })
}

fn drive<E: Env>(env: &mut E, mut obs: Vec<f32>, driver: &mut Driver<'_>, mut heuristic: impl FnMut(&[f32], usize) -> Option<Action>) -> Result<(f64, u32, Vec<String>)> {
    let mut ret = 0.0;
    let mut steps = 0u32;
    let mut actions = Vec::new();
    loop {
        let action = match driver {
            Driver::Heuristic { .. } => match heuristic(&obs, steps as usize) {
                Some(a) => a,
                None => break,
            },
            Driver::Policy(p) => p(&obs),
        };
        actions.push(match &action {
            Action::Discrete(a) => a.to_string(),
            other => format!("{other:?}"),
        });
        let (next, r, done, truncated, _) = env.step(&action).map_err(|e| Error::Config(e.to_string()))?;
        ret += r;
        steps += 1;
        obs = next;
        if done || truncated {
            break;
        }
    }
    Ok((ret, steps, actions))
}

/// Runs the reaction bench for `target` and returns its vessel (made layout-aware for the
/// benches downstream) and the stage report.
pub fn run_reaction(config: &LabConfig, driver: &mut Driver<'_>, seed: u64) -> Result<(LayeredVessel, StageReport)> {
    let rc = ReactionBenchConfig { target: Some(config.target.clone()), ..ReactionBenchConfig::new(config.data_set) };
    let mut env = ReactionBench::new(ReactionBenchKind::GenWurtzV2, &rc)?;
    let (obs, _) = env.reset(Some(seed)).map_err(|e| Error::Config(e.to_string()))?;
    // With the target fixed the bench's one-hot has one entry; the heuristic reads the
    // original's seven-entry one-hot, so give it that.
    let index = WURTZ_PRODUCTS.iter().position(|t| *t == config.target).ok_or_else(|| Error::Config(format!("unknown Wurtz target `{}`; known: {}", config.target, WURTZ_PRODUCTS.join(", "))))?;
    let mut one_hot = [0.0f32; 7];
    one_hot[index] = 1.0;
    let mask = wurtz_heuristic(&one_hot, 7).to_vec();
    let (ret, steps, actions) = drive(&mut env, obs, driver, |_, _| Some(Action::Continuous(mask.clone())))?;
    let mut vessel = env.vessels()[0].clone();
    // The reaction bench keeps no layer bookkeeping; downstream benches need it.
    vessel.ignore_layout = false;
    vessel.quirks.pour_reverts_to_class = config.data_set == DataSet::ChemGymRL;
    vessel.validate_solvents();
    vessel.validate_solutes();
    let output = VesselSummary::of(&vessel, &config.target);
    Ok((LayeredVessel::new(vessel), StageReport { bench: BenchKind::Reaction, episode_return: ret, steps, actions, output }))
}

/// Runs the extraction bench on `input`; hands on the working vessel holding the most target.
pub fn run_extraction(config: &LabConfig, input: LayeredVessel, driver: &mut Driver<'_>, seed: u64) -> Result<(LayeredVessel, StageReport)> {
    let mut env = ExtractBench::new(ExtractKind::WurtzV2, &ExtractConfig { data_set: config.data_set, target: Some(config.target.clone()) })?;
    env.reset_with(input, &config.target, Some(seed))?;
    let mut obs = vec![0.0; env.observation_space().flat_dim()];
    env.observe(&mut obs)?;
    let level = if let Driver::Heuristic { level } = driver { *level } else { 2 };
    let seq = wurtz_extract_heuristic(level);
    let (ret, steps, actions) = drive(&mut env, obs, driver, |_, k| seq.get(k).map(|a| Action::Discrete(*a)))?;
    let best = richest(env.vessels(), 3, &config.target);
    let out = env.vessels()[best].clone();
    let output = VesselSummary::of(&out.vessel, &config.target);
    Ok((out, StageReport { bench: BenchKind::Extraction, episode_return: ret, steps, actions, output }))
}

/// Runs the distillation bench with `input` as the boil vessel; hands on the vessel holding the
/// most target.
pub fn run_distillation(config: &LabConfig, input: LayeredVessel, driver: &mut Driver<'_>, seed: u64) -> Result<(LayeredVessel, StageReport)> {
    let mut env = DistillBench::new(&DistillConfig { target: Some(config.target.clone()), ..DistillConfig::new(config.data_set) })?;
    env.reset_with(input, &config.target, Some(seed))?;
    let mut obs = vec![0.0; env.observation_space().flat_dim()];
    env.observe(&mut obs)?;
    let level = if let Driver::Heuristic { level } = driver { *level } else { 3 };
    let seq = wurtz_distill_heuristic(level, env.has_salt());
    let (ret, steps, actions) = drive(&mut env, obs, driver, |_, k| seq.get(k).map(|a| Action::Discrete(*a)))?;
    let best = richest(env.vessels(), 3, &config.target);
    let out = env.vessels()[best].clone();
    let output = VesselSummary::of(&out.vessel, &config.target);
    Ok((out, StageReport { bench: BenchKind::Distillation, episode_return: ret, steps, actions, output }))
}

/// Runs `workflow`; `drivers` gives the driver of each bench in order (missing entries use the
/// heuristics: RxN mask, ExT level 2, DiT level 3).
pub fn run_workflow(config: &LabConfig, workflow: Workflow, mut drivers: Vec<Driver<'_>>) -> Result<WorkflowReport> {
    let benches = workflow.benches();
    while drivers.len() < benches.len() {
        let level = if benches[drivers.len()] == BenchKind::Extraction { 2 } else { 3 };
        drivers.push(Driver::Heuristic { level });
    }
    let mut stages = Vec::new();
    let mut vessel: Option<LayeredVessel> = None;
    for (b, (bench, driver)) in benches.iter().zip(drivers.iter_mut()).enumerate() {
        let seed = gomdp_core::derive_seed(config.seed, b as u64);
        let (out, report) = match (bench, vessel.take()) {
            (BenchKind::Reaction, _) => run_reaction(config, driver, seed)?,
            (BenchKind::Extraction, Some(v)) => run_extraction(config, v, driver, seed)?,
            (BenchKind::Distillation, Some(v)) => run_distillation(config, v, driver, seed)?,
            (other, None) => return Err(Error::Config(format!("{} needs an input vessel", other.short()))),
        };
        stages.push(report);
        vessel = Some(out);
    }
    let vessel = vessel.ok_or_else(|| Error::Config("empty workflow".into()))?;
    let product = VesselSummary::of(&vessel.vessel, &config.target);
    Ok(WorkflowReport { stages, product, vessel })
}
