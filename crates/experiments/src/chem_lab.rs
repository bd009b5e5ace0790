//! Chapter 6, part 2: the extraction and distillation benches' episodes, their layer images
//! and action sequences as plots, and their part of the report (the benches' heuristics against
//! the original ChemGymRL's returns, docs/chemgymrl-reference.md §9, and the lab workflows RxN -> ExT -> DiT and
//! RxN -> DiT, thesis §6.3.2). `gomdp chem run|replay|extract|distill` play their episodes with
//! [`play_episode`] too.

use std::path::Path;

use gomdp_chem::{
    DataSet, DistillBench, DistillConfig, ExtractBench, ExtractConfig, ExtractKind, LabConfig, LayeredVessel, NumpyGenerator, VesselState, Workflow, distill_action_label, run_workflow,
    water_oil_heuristic, wurtz_distill_heuristic, wurtz_extract_heuristic,
};
use gomdp_core::{Action, Env, EnvRng, InfoValue, Space};

use crate::error::{Error, Result};
use crate::plot::{ActionStrip, Axes, Grid, action_strips, heatmap};
use crate::report::{Figure, ReproduceContext, Section, Table};

fn chem_err(e: impl std::fmt::Display) -> Error {
    Error::Config(format!("chemistry lab: {e}"))
}

/// Ids of the extraction and distillation benches, without the `gomdp/` namespace.
pub const LAB_BENCH_IDS: [&str; 3] = ["GenWurtzExtract-v2", "WaterOilExtract-v0", "GenWurtzDistill-v2"];

/// The extraction and distillation benches.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LabBench {
    /// `GenWurtzExtract-v2`.
    WurtzExtract,
    /// `WaterOilExtract-v0`.
    WaterOilExtract,
    /// `GenWurtzDistill-v2`.
    WurtzDistill,
}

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

    /// A new bench with `data_set`.
    pub fn build(self, data_set: DataSet) -> Result<LabEnv> {
        Ok(match self {
            LabBench::WurtzExtract => LabEnv::Extract(ExtractBench::new(ExtractKind::WurtzV2, &ExtractConfig::new(data_set))?),
            LabBench::WaterOilExtract => LabEnv::Extract(ExtractBench::new(ExtractKind::WaterOilV0, &ExtractConfig::new(data_set))?),
            LabBench::WurtzDistill => LabEnv::Distill(Box::new(DistillBench::new(&DistillConfig::new(data_set))?)),
        })
    }

    /// The original's heuristic action sequence at `level` (the distillation one depends on
    /// whether the episode has salt).
    #[must_use]
    pub fn heuristic(self, level: u8, salt: bool) -> Vec<usize> {
        match self {
            LabBench::WurtzExtract => wurtz_extract_heuristic(level),
            LabBench::WaterOilExtract => water_oil_heuristic(level),
            LabBench::WurtzDistill => wurtz_distill_heuristic(level, salt),
        }
    }

    /// What action `a` does, as (event, amount); an index outside the action space is named as
    /// such.
    #[must_use]
    pub fn action_label(self, a: usize) -> (String, String) {
        let label = match self {
            LabBench::WurtzExtract => ExtractKind::WurtzV2.action_label(a),
            LabBench::WaterOilExtract => ExtractKind::WaterOilV0.action_label(a),
            LabBench::WurtzDistill => distill_action_label(a),
        };
        label.unwrap_or_else(|| (format!("action {a}"), "invalid".to_owned()))
    }

    /// The runs of `actions` as a strip of labelled boxes (see [`action_strips`]).
    pub fn action_strip(self, name: impl Into<String>, actions: &[usize], colors: &mut Vec<String>) -> ActionStrip {
        ActionStrip::from_actions(name, actions, |a| self.action_label(a), colors)
    }
}

/// An extraction or a distillation bench.
#[derive(Debug)]
pub enum LabEnv {
    /// GenWurtzExtract-v2 or WaterOilExtract-v0.
    Extract(ExtractBench),
    /// GenWurtzDistill-v2 (boxed: it is twice the extraction bench's size).
    Distill(Box<DistillBench>),
}

impl LabEnv {
    /// The bench as an environment.
    pub fn env(&mut self) -> &mut dyn Env {
        match self {
            LabEnv::Extract(b) => b,
            LabEnv::Distill(b) => b.as_mut(),
        }
    }

    /// The episode's target material.
    #[must_use]
    pub fn target(&self) -> String {
        match self {
            LabEnv::Extract(b) => b.target().to_owned(),
            LabEnv::Distill(b) => b.target().to_owned(),
        }
    }

    /// The bench's vessels (the working vessel first).
    #[must_use]
    pub fn vessels(&self) -> &[LayeredVessel] {
        match self {
            LabEnv::Extract(b) => b.vessels(),
            LabEnv::Distill(b) => b.vessels(),
        }
    }

    /// The current layer image of vessel 0 (pixel 0 = bottom).
    #[must_use]
    pub fn image(&self) -> Vec<f32> {
        self.vessels()[0].layers.image().map(<[f32]>::to_vec).unwrap_or_default()
    }

    /// Every vessel's contents and conditions.
    #[must_use]
    pub fn vessel_states(&self) -> Vec<VesselState> {
        self.vessels().iter().map(|v| VesselState::of(&v.vessel)).collect()
    }

    /// The number of discrete actions.
    pub fn n_actions(&mut self) -> Result<usize> {
        match self.env().action_space() {
            Space::Discrete { n } => usize::try_from(*n).map_err(|_| Error::Config(format!("action space of {n} actions is too large"))),
            other => Err(Error::Config(format!("expected a discrete action space, got {other}"))),
        }
    }
}

/// Where an episode's actions come from.
#[derive(Debug)]
pub enum EpisodePolicy<'a> {
    /// This list, in order; the episode stops when it runs out.
    Given(&'a [usize]),
    /// The bench's heuristic at this level.
    Heuristic(u8),
    /// Uniform random actions from this stream.
    Random(Box<EnvRng>),
    /// The original's random actions: gymnasium's `env.action_space.sample()` after
    /// `env.reset(seed)`, i.e. numpy's `default_rng(seed).integers(n)` ([`NumpyGenerator`]), so
    /// an episode plays the original's random episode of the same seed.
    OriginalRandom,
}

/// How much of an episode [`play_episode`] keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Recording {
    /// Actions, rewards and the return.
    Returns,
    /// Also vessel 0's layer image and every vessel after reset and after each step.
    Full,
}

/// One played episode.
#[derive(Debug, Clone)]
pub struct LabEpisode {
    /// The reset seed.
    pub seed: u64,
    /// The target material.
    pub target: String,
    /// Whether the distillation bench's episode started with salt (false on extraction).
    pub salt: bool,
    /// Actions taken.
    pub actions: Vec<usize>,
    /// Reward of each step.
    pub rewards: Vec<f64>,
    /// Sum of the rewards.
    pub episodic_return: f64,
    /// Whether the bench ended the episode (terminated or truncated).
    pub ended: bool,
    /// Vessel 0's layer image after reset and after each step (with [`Recording::Full`]).
    pub images: Vec<Vec<f32>>,
    /// Every vessel after reset and after each step (with [`Recording::Full`]).
    pub vessels: Vec<Vec<VesselState>>,
}

/// Resets `bench` with `seed` and steps it with the actions of `policy` until the episode ends
/// (or a given list runs out). An action outside the bench's space is an error naming it.
pub fn play_episode(bench: &mut LabEnv, lab: LabBench, seed: u64, policy: &mut EpisodePolicy<'_>, recording: Recording) -> Result<LabEpisode> {
    let n_actions = bench.n_actions()?;
    let (_, info) = bench.env().reset(Some(seed))?;
    let salt = matches!(info.get("salt"), Some(InfoValue::Bool(true)));
    let heuristic = match policy {
        EpisodePolicy::Heuristic(level) => lab.heuristic(*level, salt),
        _ => Vec::new(),
    };
    let space = bench.env().action_space().clone();
    let mut numpy = NumpyGenerator::new(seed);
    let n_u32 = u32::try_from(n_actions).map_err(|_| Error::Config(format!("{n_actions} actions are too many for numpy's 32-bit draws")))?;
    let full = recording == Recording::Full;
    let mut played = LabEpisode {
        seed,
        target: bench.target(),
        salt,
        actions: Vec::new(),
        rewards: Vec::new(),
        episodic_return: 0.0,
        ended: false,
        images: if full { vec![bench.image()] } else { Vec::new() },
        vessels: if full { vec![bench.vessel_states()] } else { Vec::new() },
    };
    for step in 0.. {
        let a = match policy {
            EpisodePolicy::Given(list) => match list.get(step) {
                Some(a) => *a,
                None => break,
            },
            EpisodePolicy::Heuristic(_) => match heuristic.get(step) {
                Some(a) => *a,
                None => break,
            },
            EpisodePolicy::Random(rng) => match space.sample(rng.rng()) {
                Action::Discrete(a) => a,
                other => return Err(Error::Config(format!("unexpected random action {other:?}"))),
            },
            EpisodePolicy::OriginalRandom => numpy.integers(n_u32) as usize,
        };
        if a >= n_actions {
            return Err(Error::Config(format!("action {a} (number {} of the list) is outside Discrete({n_actions}) of {}", step + 1, lab.id())));
        }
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

/// Vessel 0's layer images over an episode as a heatmap (step across, pixel 0 at the bottom,
/// colour = the material's colour value: the form of thesis figure 6.3's observations).
pub fn plot_layers(path: &Path, title: &str, images: &[Vec<f32>]) -> Result<()> {
    let values: Vec<Vec<f64>> = (0..gomdp_chem::LAYER_PIXELS).map(|p| images.iter().map(|img| img.get(p).map_or(f64::NAN, |x| f64::from(*x))).collect()).collect();
    let grid = Grid { values, x_range: (0.0, images.len() as f64), y_range: (0.0, gomdp_chem::LAYER_PIXELS as f64), value_range: Some((0.0, 1.0)), annotate: false };
    heatmap(path, &Axes::new(title, "step (0 = after reset)", "pixel (0 = bottom)"), &grid, &[])
}

/// Plays one episode of `lab` from `seed` with `policy`.
fn episode(lab: LabBench, data: DataSet, seed: u64, mut policy: EpisodePolicy<'_>, recording: Recording) -> Result<LabEpisode> {
    let mut bench = lab.build(data)?;
    play_episode(&mut bench, lab, seed, &mut policy, recording)
}

/// One reference case of docs/chemgymrl-reference.md §9: a bench, the seed that draws its target (and salt), and the
/// original's level-2 and level-3 heuristic returns; level 2 is checked within `tol2` (docs/chemgymrl-reference.md §9
/// prints DiT's salt case to four places), level 3 within 1e-6.
struct Reference {
    lab: LabBench,
    seed: u64,
    level2: f64,
    tol2: f64,
    level3: f64,
}

/// docs/chemgymrl-reference.md §9's single-episode references (seeds give the targets; DiT seed 3 has no salt, seed 2
/// has NaCl, whose level-3 return, printed 0.8333, is the optimum 5/6; the WaterOil level-2
/// heuristic is the docs' lesson).
const REFERENCES: [Reference; 5] = [
    Reference { lab: LabBench::WurtzExtract, seed: 2, level2: 0.510567, tol2: 1e-6, level3: 0.654272 },
    Reference { lab: LabBench::WurtzExtract, seed: 9, level2: 0.411101, tol2: 1e-6, level3: 0.493511 },
    Reference { lab: LabBench::WaterOilExtract, seed: 0, level2: 0.8213018800367559, tol2: 1e-6, level3: 0.968067 },
    Reference { lab: LabBench::WurtzDistill, seed: 3, level2: 0.8, tol2: 1e-6, level3: 0.8 },
    Reference { lab: LabBench::WurtzDistill, seed: 2, level2: 0.3331, tol2: 5e-5, level3: 5.0 / 6.0 },
];

/// One mean of docs/chemgymrl-reference.md §9: a bench, the heuristic's level (`None`: the original's random actions,
/// [`EpisodePolicy::OriginalRandom`]), the seeds 0..`seeds` it averages over, the original's mean
/// and its standard error where docs/chemgymrl-reference.md §9 gives one.
struct Mean {
    lab: LabBench,
    level: Option<u8>,
    seeds: u64,
    original: f64,
    original_se: Option<f64>,
}

/// docs/chemgymrl-reference.md §9's means: the heuristics over seeds 0-199; the random policy's numbers are gymnasium's
/// seeded `action_space.sample()` streams, over seeds 0-199 (ExT, DiT) and 0-99 (water/oil).
const MEANS: [Mean; 7] = [
    Mean { lab: LabBench::WurtzExtract, level: Some(2), seeds: 200, original: 0.4957, original_se: None },
    Mean { lab: LabBench::WurtzExtract, level: Some(3), seeds: 200, original: 0.6302, original_se: None },
    Mean { lab: LabBench::WurtzExtract, level: None, seeds: 200, original: -0.821, original_se: Some(0.043) },
    Mean { lab: LabBench::WaterOilExtract, level: None, seeds: 100, original: -3.23, original_se: None },
    Mean { lab: LabBench::WurtzDistill, level: Some(2), seeds: 200, original: 0.5666, original_se: None },
    Mean { lab: LabBench::WurtzDistill, level: Some(3), seeds: 200, original: 0.8167, original_se: None },
    Mean { lab: LabBench::WurtzDistill, level: None, seeds: 200, original: -0.242, original_se: Some(0.020) },
];

/// The returns of episodes 0..`m.seeds`, each reset with its seed, with the heuristic or the
/// original's random actions; with the best episode.
fn returns(m: &Mean) -> Result<(Vec<f64>, LabEpisode)> {
    let mut bench = m.lab.build(DataSet::ChemGymRL)?;
    let mut out = Vec::new();
    let mut best: Option<LabEpisode> = None;
    for k in 0..m.seeds {
        let mut policy = m.level.map_or(EpisodePolicy::OriginalRandom, EpisodePolicy::Heuristic);
        let played = play_episode(&mut bench, m.lab, k, &mut policy, Recording::Returns)?;
        out.push(played.episodic_return);
        if best.as_ref().is_none_or(|b| played.episodic_return > b.episodic_return) {
            best = Some(played);
        }
    }
    let best = best.ok_or_else(|| Error::Config("no episodes".into()))?;
    Ok((out, best))
}

fn mean_and_se(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    (mean, (var / n).sqrt())
}

fn salt_note(e: &LabEpisode) -> &'static str {
    if e.salt { " + salt" } else { "" }
}

/// A [`Reference`] replayed: the level-2 and level-3 episodes (`chemgymrl` data) and the
/// level-3 return with the `corrected` data.
struct ReferenceRun {
    reference: &'static Reference,
    level2: LabEpisode,
    level3: LabEpisode,
    corrected3: f64,
}

impl ReferenceRun {
    /// Whether both levels are within their tolerance of the original (level 3: 1e-6).
    fn reproduces(&self) -> bool {
        let r = self.reference;
        (self.level2.episodic_return - r.level2).abs() < r.tol2 && (self.level3.episodic_return - r.level3).abs() < 1e-6
    }
}

fn reference_runs() -> Result<Vec<ReferenceRun>> {
    REFERENCES
        .iter()
        .map(|r| {
            Ok(ReferenceRun {
                reference: r,
                level2: episode(r.lab, DataSet::ChemGymRL, r.seed, EpisodePolicy::Heuristic(2), Recording::Returns)?,
                level3: episode(r.lab, DataSet::ChemGymRL, r.seed, EpisodePolicy::Heuristic(3), Recording::Returns)?,
                corrected3: episode(r.lab, DataSet::Corrected, r.seed, EpisodePolicy::Heuristic(3), Recording::Returns)?.episodic_return,
            })
        })
        .collect()
}

/// A [`Mean`] measured: mean and standard error, and the best episode.
struct MeanRun {
    mean: &'static Mean,
    value: f64,
    se: f64,
    best: LabEpisode,
}

fn mean_runs(mut tick: impl FnMut()) -> Result<Vec<MeanRun>> {
    MEANS
        .iter()
        .map(|mean| {
            let (x, best) = returns(mean)?;
            let (value, se) = mean_and_se(&x);
            tick();
            Ok(MeanRun { mean, value, se, best })
        })
        .collect()
}

/// Runs the part-2 chemistry section of the report.
pub fn reproduce(ctx: &ReproduceContext) -> Result<Section> {
    let dir = ctx.subdir("chem-lab")?;
    let rel = |p: &Path| p.strip_prefix(&ctx.out_dir).unwrap_or(p).to_path_buf();
    let total = (MEANS.len() + 6) as u64;
    let done = std::cell::Cell::new(0);
    let tick = |what: &str| {
        done.set(done.get() + 1);
        (ctx.progress)(what, done.get(), total);
    };

    let runs = reference_runs()?;
    tick("extraction and distillation heuristics");
    // The originals as docs/chemgymrl-reference.md §9 prints them (`{}`: 0.3331 stays 0.3331).
    let ref_rows = runs
        .iter()
        .map(|r| {
            vec![
                r.reference.lab.id().to_owned(),
                format!("{}{} (seed {})", r.level3.target, salt_note(&r.level3), r.reference.seed),
                format!("{:.6}", r.level2.episodic_return),
                format!("{}", r.reference.level2),
                format!("{:.6}", r.level3.episodic_return),
                if r.reference.level3 == 5.0 / 6.0 { "0.8333 (5/6)".to_owned() } else { format!("{}", r.reference.level3) },
                format!("{:.6}", r.corrected3),
                if r.reproduces() { format!("yes (within {:.0e})", r.reference.tol2) } else { "NO".to_owned() },
            ]
        })
        .collect();

    let means = mean_runs(|| tick("heuristic and random means"))?;
    let mean_rows = means
        .iter()
        .map(|m| {
            let Mean { lab, level, seeds, original, original_se } = m.mean;
            vec![
                lab.id().to_owned(),
                level.map_or_else(|| "random (the original's action streams)".to_owned(), |l| format!("heuristic, level {l}")),
                format!("0-{}", seeds - 1),
                format!("{:.4} ± {:.4}", m.value, m.se),
                original_se.map_or_else(|| format!("{original}"), |e| format!("{original} ± {e}")),
            ]
        })
        .collect();

    // Figure 6.3's form: the extraction vessel's and the distillation vessel's layers over the
    // level-3 heuristic's episode (dodecane; DiT with salt).
    let mut figures = Vec::new();
    for (lab, seed, file) in [(LabBench::WurtzExtract, 2, "layers_extraction.png"), (LabBench::WurtzDistill, 2, "layers_distillation.png")] {
        let played = episode(lab, DataSet::ChemGymRL, seed, EpisodePolicy::Heuristic(3), Recording::Full)?;
        let path = dir.join(file);
        let vessel = if lab == LabBench::WurtzDistill { "distillation vessel" } else { "extraction vessel" };
        plot_layers(&path, &format!("{}: {vessel}, level-3 heuristic, seed {seed}", lab.id()), &played.images)?;
        figures.push(Figure {
            path: rel(&path),
            caption: format!(
                "Layer image of the {vessel} after reset and after each step of the level-3 heuristic ({}{}, seed {seed}, `chemgymrl` mode): \
                 the observation of thesis figure 6.3, one column per step, pixel 0 at the bottom, colour = material colour value \
                 (air 0.65); return {:.6}",
                played.target,
                salt_note(&played),
                played.episodic_return
            ),
        });
        tick("layer images");
    }

    // Figures 6.11 and 6.13's form: action sequences as runs of repeated actions.
    for (lab, file, thesis) in [
        (LabBench::WurtzExtract, "actions_extraction.png", "figure 6.11"),
        (LabBench::WaterOilExtract, "actions_water_oil.png", "figure 6.11"),
        (LabBench::WurtzDistill, "actions_distillation.png", "figure 6.13"),
    ] {
        let mut colors = Vec::new();
        let mut strips = Vec::new();
        for r in runs.iter().filter(|r| r.reference.lab == lab) {
            for (level, e) in [(2, &r.level2), (3, &r.level3)] {
                strips.push(lab.action_strip(format!("L{level}, {}{}: {:.4}", e.target, salt_note(e), e.episodic_return), &e.actions, &mut colors));
            }
        }
        if let Some(m) = means.iter().find(|m| m.mean.lab == lab && m.mean.level.is_none()) {
            strips.push(lab.action_strip(format!("random, best of {}: {:.4}", m.mean.seeds, m.best.episodic_return), &m.best.actions, &mut colors));
        }
        let path = dir.join(file);
        action_strips(&path, &format!("{}: action sequences (× = repeats)", lab.id()), &strips)?;
        figures.push(Figure {
            path: rel(&path),
            caption: format!(
                "{}: the heuristics' action sequences per reference case and the best of the original's random episodes (seeds of the means \
                 table), each box one run of a \
                 repeated action (thesis {thesis}'s form; its rows of trained PPO, A2C and DQN agents come with the learning agents)",
                lab.id()
            ),
        });
        tick("action sequences");
    }

    let mut wf_rows = Vec::new();
    let cases = [
        (DataSet::ChemGymRL, Workflow::Full),
        (DataSet::ChemGymRL, Workflow::Shortcut),
        (DataSet::Corrected, Workflow::Full),
        (DataSet::Corrected, Workflow::Shortcut),
    ];
    for (i, (data, workflow)) in cases.iter().enumerate() {
        let config = LabConfig { seed: ctx.seed, ..LabConfig::new(*data) };
        let report = run_workflow(&config, *workflow, Vec::new()).map_err(chem_err)?;
        let stages: Vec<String> =
            report.stages.iter().map(|s| format!("{:?} {:.3} mol, purity {:.3}", s.bench, s.output.target_mol, s.output.purity)).collect();
        wf_rows.push(vec![
            format!("{data:?}"),
            format!("{workflow:?}"),
            stages.join(" -> "),
            format!("{:.4}", report.product.target_mol),
            format!("{:.4}", report.product.purity),
        ]);
        (ctx.progress)("lab workflows", i as u64 + 1, cases.len() as u64);
    }
    Ok(Section {
        title: "Chapter 6: extraction, distillation and the lab".into(),
        body: "The extraction benches (GenWurtzExtract-v2, WaterOilExtract-v0) and the distillation bench (GenWurtzDistill-v2) \
               replay the original's level-2 and level-3 heuristics; in `chemgymrl` mode (the original's data and quirks, the \
               layer image drawn from MT19937 seeded with the reset seed) the returns reproduce the original's to 1e-6 (docs/chemgymrl-reference.md §9 \
               prints DiT's salt case to four places). The random rows replay the original's own random actions: its \
               `env.action_space.sample()` after `env.reset(seed)` is numpy's `default_rng(seed).integers(n)`, one fixed \
               sequence per seed, which gomdp draws the same way (`EpisodePolicy::OriginalRandom`); their means agree with the \
               original's within the spread that the original's unseeded layer-image stream adds to episodes that drain. The \
               lab hands one vessel from bench to bench (thesis §6.3.2): each bench is driven by its heuristic and passes on \
               the working vessel holding the most dodecane. With the original's data the distillation step barely purifies, \
               because of the data set's diethyl-ether heat capacity; the `corrected` data set fixes it. See docs/chem-lab.md."
            .into(),
        tables: vec![
            Table {
                caption: "Heuristic returns of the extraction and distillation benches against the original ChemGymRL (docs/chemgymrl-reference.md §9), and in corrected mode".into(),
                header: ["bench", "target (seed)", "level 2", "original", "level 3", "original", "level 3 corrected", "reproduced"].map(String::from).to_vec(),
                rows: ref_rows,
            },
            Table {
                caption: "Mean returns (± standard error) against the original's (docs/chemgymrl-reference.md §9), over the original's seeds".into(),
                header: ["bench", "policy", "seeds", "gomdp", "original"].map(String::from).to_vec(),
                rows: mean_rows,
            },
            Table {
                caption: "Lab workflows for dodecane, heuristic bench agents: amount and absolute purity handed on by each bench".into(),
                header: ["data set", "workflow", "benches", "dodecane (mol)", "purity"].map(String::from).to_vec(),
                rows: wf_rows,
            },
        ],
        figures,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::Scale;

    #[test]
    fn references_reproduce_the_original() {
        for r in reference_runs().unwrap() {
            let (lab, seed) = (r.reference.lab, r.reference.seed);
            for (ours, original, tol) in [(r.level2.episodic_return, r.reference.level2, r.reference.tol2), (r.level3.episodic_return, r.reference.level3, 1e-6)] {
                assert!((ours - original).abs() < tol, "{} seed {seed}: {ours} against {original}", lab.id());
            }
            assert!(r.reproduces());
            assert!(r.corrected3.is_finite());
        }
    }

    #[test]
    fn heuristic_means_match_the_original_and_random_ones_agree_within_their_errors() {
        for m in mean_runs(|| {}).unwrap() {
            let Mean { lab, level, original, original_se, .. } = m.mean;
            match level {
                // The original's means are printed to four places.
                Some(_) => assert!((m.value - original).abs() < 1e-4, "{} L{level:?}: {} against {original}", lab.id(), m.value),
                None => {
                    // The same action sequences as the original's; what differs is the layer
                    // image's stream (the original's is unseeded), which moves episodes that
                    // drain: well within one standard error of the mean.
                    let se = original_se.unwrap_or(m.se);
                    assert!((m.value - original).abs() < 0.25 * se, "{} random: {} ± {} against {original} ± {se}", lab.id(), m.value, m.se);
                }
            }
            assert_eq!(m.best.episodic_return, m.best.rewards.iter().sum::<f64>());
        }
    }

    #[test]
    fn action_labels_name_every_action_of_each_bench_once() {
        for lab in [LabBench::WurtzExtract, LabBench::WaterOilExtract, LabBench::WurtzDistill] {
            let n = lab.build(DataSet::ChemGymRL).unwrap().n_actions().unwrap();
            let labels: Vec<(String, String)> = (0..n).map(|a| lab.action_label(a)).collect();
            for (a, l) in labels.iter().enumerate() {
                assert_ne!(l.1, "invalid", "{} action {a}", lab.id());
                assert_eq!(labels.iter().filter(|m| *m == l).count(), 1, "{} action {a}: {l:?} is not unique", lab.id());
            }
            assert_eq!(lab.action_label(n).1, "invalid");
            assert_eq!(labels[n - 1].0, "end");
        }
        assert_eq!(LabBench::WurtzExtract.action_label(25), ("add C6H14".to_owned(), "0.1 L".to_owned()));
        assert_eq!(LabBench::WaterOilExtract.action_label(34), ("add H2O".to_owned(), "0.5 L".to_owned()));
        assert_eq!(LabBench::WurtzDistill.action_label(9), ("heat DV".to_owned(), "1000 K".to_owned()));
        assert_eq!(LabBench::WurtzDistill.action_label(0), ("cool DV".to_owned(), "270 K".to_owned()));
    }

    #[test]
    fn an_action_outside_the_space_is_named() {
        let mut bench = LabBench::WurtzExtract.build(DataSet::ChemGymRL).unwrap();
        let err = play_episode(&mut bench, LabBench::WurtzExtract, 0, &mut EpisodePolicy::Given(&[25, 41]), Recording::Returns).unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("action 41") && msg.contains("number 2") && msg.contains("Discrete(41)"), "{msg}");
    }

    #[test]
    fn the_section_draws_one_layer_column_per_step_and_every_figure() {
        let dir = std::env::temp_dir().join(format!("gomdp-chem-lab-test-{}", std::process::id()));
        let ctx = ReproduceContext { out_dir: dir.clone(), scale: Scale::Quick, seed: 0, progress: &|_, _, _| {} };
        let section = reproduce(&ctx).unwrap();
        assert_eq!(section.tables.len(), 3);
        assert_eq!(section.tables[0].rows.len(), REFERENCES.len());
        assert_eq!(section.tables[1].rows.len(), MEANS.len());
        assert_eq!(section.figures.len(), 5);
        for f in &section.figures {
            let bytes = std::fs::read(dir.join(&f.path)).unwrap();
            assert_eq!(&bytes[1..4], b"PNG", "{}", f.path.display());
        }
        // The recorded episode behind the layer figure: an image after reset and after each step.
        let played = episode(LabBench::WurtzExtract, DataSet::ChemGymRL, 2, EpisodePolicy::Heuristic(3), Recording::Full).unwrap();
        assert_eq!(played.images.len(), played.actions.len() + 1);
        assert!(played.images.iter().all(|img| img.len() == gomdp_chem::LAYER_PIXELS));
        assert!(played.ended);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
