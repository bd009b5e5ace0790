//! The extraction bench (thesis §6.1.3, §6.5; docs/chemgymrl-reference.md §4 "ExT"): `GenWurtzExtract-v2` and
//! `WaterOilExtract-v0`, separating a target from salts by adding a second solvent, shaking,
//! settling and draining layers.
//!
//! Discrete actions are the original's flattened (action, multiplier) list: index = block·5 + k
//! with multipliers [0.2, 0.4, 0.6, 0.8, 1.0]; 41 actions, 50-step episodes, −0.1 per overflow,
//! terminal action 40, and the reward R(final) − R(initial) at the end.

use std::sync::Arc;

use gomdp_core::{Action, Env, Info, InfoValue, Space, StepResult};

use crate::catalog::{Catalog, DataSet};
use crate::error::{Error, Result};
use crate::layers::{Kernels, LayerMode, LayeredVessel, settle_working, write_image};
use crate::legacy_rng::LegacyRng;
use crate::material::{Material, Phase};
use crate::reaction_bench::shared_catalog;
use crate::vessel::{EventStatus, Vessel};

/// The five multipliers of every action block (`np.linspace(0.2, 1, 5)`).
pub const EXTRACT_AMOUNTS: [f64; 5] = [0.2, 0.4, 0.6000000000000001, 0.8, 1.0];

/// The Wurtz products, the targets of `GenWurtzExtract-v2` (one-hot order).
const WURTZ_TARGETS: [&str; 7] = ["dodecane", "5-methylundecane", "4-ethyldecane", "5,6-dimethyldecane", "4-ethyl-5-methylnonane", "4,5-diethyloctane", "NaCl"];

/// Which extraction bench.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExtractKind {
    /// `GenWurtzExtract-v2`: ether with Na⁺, Cl⁻ and one Wurtz product; hexane and ether to add;
    /// solute-purity reward.
    WurtzV2,
    /// `WaterOilExtract-v0`: hexane with dissolved NaCl; hexane and water to add; reward = dissolved
    /// NaCl − hexane per vessel.
    WaterOilV0,
}

impl ExtractKind {
    /// The original's env id.
    #[must_use]
    pub fn id(self) -> &'static str {
        match self {
            ExtractKind::WurtzV2 => "GenWurtzExtract-v2",
            ExtractKind::WaterOilV0 => "WaterOilExtract-v0",
        }
    }

    /// What discrete action `a` does, as (event, amount) in the terms of thesis figure 6.3 (d):
    /// EV the extraction vessel, B1 and B2 the beakers (B2 is the waste vessel of water/oil), and
    /// the solvent vessels by their solvent; `None` outside Discrete(41). For plots and logs.
    #[must_use]
    pub fn action_label(self, a: usize) -> Option<(String, String)> {
        let (b2, s2) = match self {
            ExtractKind::WurtzV2 => ("B2", "ether"),
            ExtractKind::WaterOilV0 => ("waste", "H2O"),
        };
        if a == 40 {
            return Some(("end".to_owned(), String::new()));
        }
        let (block, amount) = (a / 5, *EXTRACT_AMOUNTS.get(a % 5)?);
        let litres = |v: f64| format!("{v:.1} L");
        Some(match block {
            0 => ("drain EV→B1".to_owned(), format!("{} px", 2 * (a % 5 + 1))),
            1 => ("shake EV".to_owned(), format!("t {amount:.1}")),
            2 => ("pour B1→EV".to_owned(), litres(amount)),
            3 => (format!("pour {b2}→EV"), litres(amount)),
            4 => (format!("pour EV→{b2}"), litres(amount)),
            5 => ("add C6H14".to_owned(), litres(amount / 2.0)),
            6 => (format!("add {s2}"), litres(amount / 2.0)),
            7 => ("settle".to_owned(), format!("t {:.2}", 32f64.powf(amount) / 200.0)),
            _ => return None,
        })
    }
}

/// Configuration of an extraction bench.
#[derive(Debug, Clone, PartialEq)]
pub struct ExtractConfig {
    /// Data set; [`DataSet::ChemGymRL`] also keeps the original's layer bugs
    /// ([`LayerMode::ChemGymRL`], class-reverting pours), [`DataSet::Corrected`] fixes them.
    pub data_set: DataSet,
    /// Fix the target instead of drawing it at reset.
    pub target: Option<String>,
}

impl ExtractConfig {
    /// Defaults for `data_set`.
    #[must_use]
    pub fn new(data_set: DataSet) -> ExtractConfig {
        ExtractConfig { data_set, target: None }
    }
}

/// An extraction bench.
///
/// # Arguments
///
/// | Name | Default | Purpose | Range |
/// |---|---|---|---|
/// | `data` | `chemgymrl` | data set and bug fidelity | `chemgymrl`, `corrected` |
/// | `target` | drawn | fix the target | a target name |
///
/// # Observation
/// Per working vessel the 100-pixel layer image (colours, pixel 0 = bottom) then the target's
/// one-hot: Box(0, 1, (321,)) for Wurtz (3 vessels × (100 + 7)), (202,) for water/oil.
///
/// # Action
/// Discrete(41): 0-4 drain 2..10 pixels EV→B1; 5-9 shake EV (t = −0.2..−1); 10-14 pour B1→EV;
/// 15-19 pour B2→EV; 20-24 pour EV→B2 (0.2..1 L); 25-29 pour solvent 1 (hexane) into EV; 30-34
/// pour solvent 2 (ether, or water for water/oil) into EV (0.1..0.5 L); 35-39 let EV, B1, B2
/// settle for 32^a/200; 40 end.
///
/// # Version History
/// - v2 (Wurtz) / v0 (water/oil): port of ChemGymRL@ab8227b.
#[derive(Debug, Clone)]
pub struct ExtractBench {
    kind: ExtractKind,
    config: ExtractConfig,
    catalog: Arc<Catalog>,
    mode: LayerMode,
    vessels: Vec<LayeredVessel>,
    n_working: usize,
    targets: Vec<String>,
    target: usize,
    clock: EpisodeClock,
    target_rng: LegacyRng,
    layer_rng: LegacyRng,
    obs_space: Space,
    act_space: Space,
    kernels: Kernels,
    /// The starting vessels of each target, built once ([`ExtractBench::build`] is
    /// deterministic); resets copy them into the current vessels' allocations.
    templates: Vec<Option<ResetTemplate>>,
}

fn ion(cat: &Catalog, name: &str, charge: f64, boiling_point: Option<f64>) -> Result<(Material, Arc<Material>)> {
    let class = cat.material(name)?.clone();
    let mut m = class.as_ref().clone();
    m.charge = charge;
    m.solute = true;
    m.color = 0.0;
    m.polarity = 2.0;
    m.phase = Phase::Liquid;
    if let Some(bp) = boiling_point {
        m.boiling_point = bp;
    }
    Ok((m, class))
}

impl ExtractBench {
    /// A new bench (not yet reset).
    pub fn new(kind: ExtractKind, config: &ExtractConfig) -> Result<ExtractBench> {
        let catalog = shared_catalog(config.data_set)?;
        let targets: Vec<String> = match kind {
            ExtractKind::WurtzV2 => WURTZ_TARGETS.iter().map(|s| (*s).to_owned()).collect(),
            ExtractKind::WaterOilV0 => vec!["NaCl".to_owned()],
        };
        if let Some(t) = &config.target
            && !targets.contains(t)
        {
            return Err(Error::Config(format!("unknown target `{t}` of {}; known: {}", kind.id(), targets.join(", "))));
        }
        let n_working = match kind {
            ExtractKind::WurtzV2 => 3,
            ExtractKind::WaterOilV0 => 2,
        };
        let mode = match config.data_set {
            DataSet::ChemGymRL => LayerMode::ChemGymRL,
            _ => LayerMode::Corrected,
        };
        let obs_space = Space::uniform_box(n_working * (100 + targets.len()), 0.0, 1.0)?;
        let mut bench = ExtractBench {
            kind,
            config: config.clone(),
            catalog,
            mode,
            vessels: Vec::new(),
            n_working,
            targets,
            target: 0,
            clock: EpisodeClock::new(50),
            target_rng: LegacyRng::new(0),
            layer_rng: LegacyRng::new(5489),
            obs_space,
            act_space: Space::Discrete { n: 41 },
            kernels: Kernels::Fast,
            templates: Vec::new(),
        };
        bench.templates.resize(bench.targets.len(), None);
        bench.reset_state(Some(0))?;
        bench.clock.started = false;
        Ok(bench)
    }

    /// Which bench.
    #[must_use]
    pub fn kind(&self) -> ExtractKind {
        self.kind
    }

    /// The vessels: extraction vessel, Beaker 1, Beaker 2 (or waste), solvent 1, solvent 2.
    #[must_use]
    pub fn vessels(&self) -> &[LayeredVessel] {
        &self.vessels
    }

    /// The current target.
    #[must_use]
    pub fn target(&self) -> &str {
        &self.targets[self.target]
    }

    /// Steps taken in this episode.
    #[must_use]
    pub fn steps(&self) -> u32 {
        self.clock.steps
    }

    /// Layer mode in use.
    #[must_use]
    pub fn mode(&self) -> LayerMode {
        self.mode
    }

    /// Switches between the fast kernels and the plain reference ones (same trajectories; for
    /// benchmarks and tests).
    pub fn set_kernels(&mut self, kernels: Kernels) {
        self.kernels = kernels;
    }

    fn fresh(&self, label: &str) -> Vessel {
        let mut v = Vessel::new(label, 1.0);
        v.quirks.pour_reverts_to_class = self.mode == LayerMode::ChemGymRL;
        v
    }

    fn solvent_vessel(&self, name: &str) -> Result<Vessel> {
        let mut v = self.fresh(&format!("{name} Vessel"));
        let class = self.catalog.material(name)?.clone();
        let mut m = class.as_ref().clone();
        m.solvent = true;
        v.add_instance(m, class, 1e6)?;
        Ok(v)
    }

    /// Builds the starting vessels (the original's `wurtz_vessel` / `oil_vessel`).
    fn build(&self, target: &str) -> Result<Vec<LayeredVessel>> {
        let cat = &self.catalog;
        let mut ev = self.fresh("extraction_vessel");
        match self.kind {
            ExtractKind::WurtzV2 => {
                ev.add(cat.material("diethyl ether")?, 4.0)?;
                let bp = cat.material("NaCl")?.boiling_point;
                let (na, na_class) = ion(cat, "Na", 1.0, Some(bp))?;
                let (cl, cl_class) = ion(cat, "Cl", -1.0, Some(bp))?;
                ev.add_instance(na, na_class, 1.0)?;
                ev.add_instance(cl, cl_class, 1.0)?;
                let product = if target == "NaCl" { "dodecane" } else { target };
                let class = cat.material(product)?.clone();
                let mut m = class.as_ref().clone();
                m.solute = true;
                m.color = 0.0;
                m.phase = Phase::Liquid;
                ev.add_instance(m, class, 1.0)?;
            }
            ExtractKind::WaterOilV0 => {
                ev.add(cat.material("C6H14")?, 1.0)?;
                let (na, na_class) = ion(cat, "Na", 1.0, None)?;
                let (cl, cl_class) = ion(cat, "Cl", -1.0, None)?;
                ev.add_instance(na, na_class, 1.0)?;
                ev.add_instance(cl, cl_class, 1.0)?;
            }
        }
        let mut ev = LayeredVessel::new(ev);
        if self.kind == ExtractKind::WurtzV2 {
            ev.mix(-1000.0)?;
        }
        let (b2, s2) = match self.kind {
            ExtractKind::WurtzV2 => ("Beaker 2", "diethyl ether"),
            ExtractKind::WaterOilV0 => ("Waste Vessel", "H2O"),
        };
        Ok(vec![
            ev,
            LayeredVessel::new(self.fresh("Beaker 1")),
            LayeredVessel::new(self.fresh(b2)),
            LayeredVessel::new(self.solvent_vessel("C6H14")?),
            LayeredVessel::new(self.solvent_vessel(s2)?),
        ])
    }

    /// Resets with `seed` (target draw as `np.random.seed(seed); np.random.choice(targets)`; the
    /// layer image's MT19937 is seeded with the same seed; `None` continues both streams).
    pub fn reset_state(&mut self, seed: Option<u64>) -> Result<()> {
        self.reset_from(seed, false)
    }

    /// [`ExtractBench::reset_state`], then, when `observed`, the observation's first images
    /// drawn from the template's premixed vessels (the same vessels, images and draws as the
    /// observation's mix with t = 0 and draw, without the mix).
    fn reset_from(&mut self, seed: Option<u64>, observed: bool) -> Result<()> {
        if let Some(s) = seed {
            self.target_rng.reseed_pair(&mut self.layer_rng, s);
        }
        self.target = match &self.config.target {
            Some(t) => {
                // Keep the draw so seeds give the same stream either way.
                let _ = self.target_rng.choice(self.targets.len());
                self.targets.iter().position(|x| x == t).unwrap_or(0)
            }
            None => self.target_rng.choice(self.targets.len()),
        };
        if self.templates[self.target].is_none() {
            let mut template = self.template()?;
            template.share_materials_with(self.templates.iter().flatten());
            self.templates[self.target] = Some(template);
        }
        let Some(template) = &self.templates[self.target] else {
            return Err(Error::Config("reset template missing".to_owned()));
        };
        if observed {
            self.vessels.clone_from(&template.observed);
            for &v in &template.draws {
                self.vessels[v].layers.refresh_image(&mut self.layer_rng);
            }
        } else {
            self.vessels.clone_from(&template.vessels);
        }
        self.clock.begin(template.reward);
        Ok(())
    }

    /// Builds the current target's [`ResetTemplate`] (and leaves its vessels in `vessels`).
    fn template(&mut self) -> Result<ResetTemplate> {
        let mut vessels = self.build(&self.targets[self.target])?;
        let observed = vessels.clone();
        for vessel in &mut vessels[..self.n_working] {
            // `reset_state` + `observe` draw their first images from these states.
            vessel.prepare_first_image()?;
        }
        self.vessels.clone_from(&vessels);
        let reward = self.reward_value();
        ResetTemplate::new(vessels, observed, self.n_working, reward)
    }

    /// Starts an episode from given vessels (the lab's hand-over): `vessels[0]` becomes the
    /// extraction vessel (unchanged, layers included); Beakers and solvent stocks are fresh.
    pub fn reset_with(&mut self, input: LayeredVessel, target: &str, seed: Option<u64>) -> Result<()> {
        self.target = self.targets.iter().position(|x| x == target).ok_or_else(|| Error::Config(format!("unknown target `{target}` of {}", self.kind.id())))?;
        if let Some(s) = seed {
            self.layer_rng.reseed(s);
        }
        let mut vessels = self.build(target)?;
        vessels[0] = input;
        self.vessels = vessels;
        self.clock.begin(self.reward_value());
        Ok(())
    }

    /// Writes the observation.
    pub fn observe(&mut self, obs: &mut [f32]) -> Result<()> {
        let width = 100 + self.targets.len();
        for v in 0..self.n_working {
            let image = self.vessels[v].observe_with(&mut self.layer_rng, self.kernels)?;
            let out = &mut obs[v * width..(v + 1) * width];
            write_image(&mut out[..100], image);
            for (k, o) in out[100..].iter_mut().enumerate() {
                *o = if k == self.target { 1.0 } else { 0.0 };
            }
        }
        Ok(())
    }

    /// The reward function R of the working vessels (docs/chemgymrl-reference.md §4): Wurtz: Σ_v amount²/(non-solvent
    /// mol − excluded) with the amount counting dissolved Na⁺/Cl⁻ pairs for NaCl; water/oil:
    /// Σ_v dissolved NaCl + NaCl − hexane.
    #[must_use]
    pub fn reward_value(&self) -> f64 {
        let target = self.target();
        self.vessels[..self.n_working]
            .iter()
            .map(|lv| {
                let v = &lv.vessel;
                let (dissolved, exclude) = dissolved_amount(v, target);
                let mut amount = dissolved + v.mol(target);
                match self.kind {
                    ExtractKind::WurtzV2 => {
                        let all: f64 = v.portions().iter().filter(|p| !p.material.solvent).map(|p| p.mol).sum::<f64>() - exclude;
                        if all > 0.0 { amount * amount / all } else { 0.0 }
                    }
                    ExtractKind::WaterOilV0 => {
                        if target != "C6H14" {
                            amount -= v.mol("C6H14");
                        }
                        amount
                    }
                }
            })
            .sum()
    }


    fn run(&mut self, src: usize, event: impl FnOnce(&mut Self) -> Result<EventStatus>, dt: f64) -> Result<EventStatus> {
        let status = event(self)?;
        settle_working(&mut self.vessels, src, self.n_working, dt, &mut self.layer_rng, self.kernels)?;
        Ok(status)
    }

    fn between(&mut self, src: usize, dst: usize, f: impl FnOnce(&mut LayeredVessel, &mut LayeredVessel) -> Result<EventStatus>) -> Result<EventStatus> {
        let (s, d) = pair(&mut self.vessels, src, dst);
        f(s, d)
    }

}

/// Mutable references to two different vessels.
pub(crate) fn pair(vessels: &mut [LayeredVessel], a: usize, b: usize) -> (&mut LayeredVessel, &mut LayeredVessel) {
    if a < b {
        let (lo, hi) = vessels.split_at_mut(b);
        (&mut lo[a], &mut hi[0])
    } else {
        let (lo, hi) = vessels.split_at_mut(a);
        (&mut hi[0], &mut lo[b])
    }
}

/// The original's `get_dissolved_amounts`: for NaCl, the pairs min(Na, Cl) that dissolved ions
/// would form (only when both are in the vessel's solute table), and the mol to subtract from
/// the total (one per pair).
pub(crate) fn dissolved_amount(v: &Vessel, target: &str) -> (f64, f64) {
    if target != "NaCl" || v.solvents().is_empty() {
        return (0.0, 0.0);
    }
    let has = |n: &str| v.solute_table().iter().any(|(s, _)| s == n);
    if !(has("Na") && has("Cl")) {
        return (0.0, 0.0);
    }
    let m = v.mol("Na").min(v.mol("Cl"));
    (m, m)
}

impl Env for ExtractBench {
    fn observation_space(&self) -> &Space {
        &self.obs_space
    }

    fn action_space(&self) -> &Space {
        &self.act_space
    }

    fn reset_into(&mut self, seed: Option<u64>, obs: &mut [f32]) -> gomdp_core::Result<Info> {
        // The reference kernels take the plain way: mix and draw in `observe`.
        self.reset_from(seed, self.kernels == Kernels::Fast)?;
        self.observe(obs)?;
        Ok(Info::new().with("target", InfoValue::Text(self.target().to_owned())))
    }

    fn step_into(&mut self, action: &Action, obs: &mut [f32]) -> gomdp_core::Result<StepResult> {
        step_discrete(self, action, obs)
    }
}

impl DiscreteBench for ExtractBench {
    fn clock(&mut self) -> &mut EpisodeClock {
        &mut self.clock
    }

    fn bench_apply(&mut self, a: usize) -> Result<(bool, f64)> {
        if a == 40 {
            self.run(0, |bench| bench.vessels[0].mix_with(0.0, bench.kernels).map(|()| EventStatus::Done), 0.0)?;
            return Ok((true, 0.0));
        }
        let (block, k) = (a / 5, a % 5);
        let amount = EXTRACT_AMOUNTS[k];
        let mode = self.mode;
        let (src, dt, status) = match block {
            0 => (0, 0.01, self.between(0, 1, |s, t| s.drain_by_pixel(&mut t.vessel, 2 * (k + 1), mode))?),
            1 => (0, 0.01, {
                self.vessels[0].mix_with(-amount, self.kernels)?;
                EventStatus::Done
            }),
            2 => (1, 0.01, self.between(1, 0, |s, t| s.vessel.pour_by_volume(&mut t.vessel, amount))?),
            3 => (2, 0.01, self.between(2, 0, |s, t| s.vessel.pour_by_volume(&mut t.vessel, amount))?),
            4 => (0, 0.01, self.between(0, 2, |s, t| s.vessel.pour_by_volume(&mut t.vessel, amount))?),
            5 => (3, 0.0, self.between(3, 0, |s, t| s.vessel.pour_by_volume(&mut t.vessel, amount / 2.0))?),
            6 => (4, 0.0, self.between(4, 0, |s, t| s.vessel.pour_by_volume(&mut t.vessel, amount / 2.0))?),
            7 => {
                let t = 32f64.powf(amount) / 200.0;
                for v in 0..3 {
                    self.vessels[v].mix_with(t, self.kernels)?;
                    self.vessels[v].settle_and_draw_with(0.0, &mut self.layer_rng, self.kernels)?;
                }
                for v in 3..self.n_working {
                    self.vessels[v].settle_and_draw_with(0.0, &mut self.layer_rng, self.kernels)?;
                }
                return Ok((false, 0.0));
            }
            _ => return Err(Error::InvalidArgument { what: "extraction action", value: a.to_string() }),
        };
        let penalty = if status == EventStatus::Illegal { -0.1 } else { 0.0 };
        settle_working(&mut self.vessels, src, self.n_working, dt, &mut self.layer_rng, self.kernels)?;
        Ok((false, penalty))
    }

    fn bench_reward(&self) -> f64 {
        self.reward_value()
    }

    fn bench_observe(&mut self, obs: &mut [f32]) -> Result<()> {
        self.observe(obs)
    }

    fn bench_final_info(&self, ret: f64) -> Info {
        let target = self.target().to_owned();
        let mol: f64 = self.vessels[..self.n_working].iter().map(|v| v.vessel.mol(&target)).sum();
        Info::new()
            .with("outcome", InfoValue::Text(if ret > 0.0 { "success" } else { "failure" }.into()))
            .with("target", InfoValue::Text(target))
            .with("target_mol", InfoValue::Float(mol))
    }
}

/// A bench's starting vessels for one target, and the same vessels as the reset's first
/// observation finds them: after the bench's reset work (DiT's corrected first reaction step)
/// and, for each working vessel without an image, the observation's mix with t = 0, with that
/// image's pixel table attached. Resets copy `observed` and draw `draws`' images: the same
/// vessels, images and draws as resetting and observing, without the mixes.
#[derive(Debug, Clone)]
pub(crate) struct ResetTemplate {
    /// The starting vessels.
    pub vessels: Vec<LayeredVessel>,
    /// The vessels as the first observation draws them.
    pub observed: Vec<LayeredVessel>,
    /// The working vessels whose first image the observation draws, in its order.
    pub draws: Vec<usize>,
    /// R at the start of the episode.
    pub reward: f64,
}

impl ResetTemplate {
    /// The template of starting `vessels` whose state after the reset's own work is `observed`
    /// (mixed here with t = 0 where the first observation will draw: its first `n_working`
    /// vessels without an image) and whose starting R is `reward`.
    pub fn new(vessels: Vec<LayeredVessel>, mut observed: Vec<LayeredVessel>, n_working: usize, reward: f64) -> Result<ResetTemplate> {
        let mut draws = Vec::new();
        for (v, lv) in observed.iter_mut().enumerate().take(n_working) {
            if lv.layers.image().is_none() && !lv.vessel.ignore_layout {
                lv.mix(0.0)?;
                lv.attach_image_table();
                draws.push(v);
            }
        }
        Ok(ResetTemplate { vessels, observed, draws, reward })
    }

    /// Lets this template's vessels share the equal materials of the templates built before
    /// it (see [`Vessel::share_equal_materials`]); the vessels are unchanged.
    pub fn share_materials_with<'a>(&mut self, others: impl IntoIterator<Item = &'a ResetTemplate>) {
        for other in others {
            for (mine, theirs) in [(&mut self.vessels, &other.vessels), (&mut self.observed, &other.observed)] {
                for (a, b) in mine.iter_mut().zip(theirs) {
                    a.vessel.share_equal_materials(&b.vessel);
                }
            }
        }
    }
}

/// Episode bookkeeping shared by the extraction and distillation benches.
#[derive(Debug, Clone)]
pub(crate) struct EpisodeClock {
    /// Whether a reset happened.
    pub(crate) started: bool,
    /// Steps taken in this episode.
    pub(crate) steps: u32,
    /// Episode length (the original's `max_steps`).
    pub(crate) max_steps: u32,
    /// R at the start of the episode.
    pub(crate) initial_reward: f64,
}

impl EpisodeClock {
    pub(crate) fn new(max_steps: u32) -> EpisodeClock {
        EpisodeClock { started: false, steps: 0, max_steps, initial_reward: 0.0 }
    }

    /// Starts an episode whose reward function is `initial_reward` now.
    pub(crate) fn begin(&mut self, initial_reward: f64) {
        self.steps = 0;
        self.started = true;
        self.initial_reward = initial_reward;
    }
}

/// What the extraction and distillation benches share in a step: a discrete action, episodes of
/// `max_steps` whose reward R(final) − R(initial) comes at the end, the penalties of each step.
pub(crate) trait DiscreteBench: Env {
    /// The episode bookkeeping.
    fn clock(&mut self) -> &mut EpisodeClock;
    /// Performs action `a`; (terminal, penalty).
    fn bench_apply(&mut self, a: usize) -> Result<(bool, f64)>;
    /// The reward function R now.
    fn bench_reward(&self) -> f64;
    /// Writes the observation.
    fn bench_observe(&mut self, obs: &mut [f32]) -> Result<()>;
    /// The info of the last step, given its reward.
    fn bench_final_info(&self, ret: f64) -> Info;
}

/// The step of a [`DiscreteBench`] (the original's `step`: checks, the action, the end-of-episode
/// reward, the observation).
pub(crate) fn step_discrete<B: DiscreteBench>(bench: &mut B, action: &Action, obs: &mut [f32]) -> gomdp_core::Result<StepResult> {
    let clock = bench.clock();
    if !clock.started {
        return Err(gomdp_core::Error::StepBeforeReset);
    }
    if clock.steps >= clock.max_steps {
        return Err(gomdp_core::Error::StepAfterEnd);
    }
    bench.action_space().check(action)?;
    let Action::Discrete(a) = action else {
        return Err(gomdp_core::Error::ActionOutOfSpace { action: format!("{action:?}"), space: bench.action_space().to_string() });
    };
    let (terminal, mut reward) = bench.bench_apply(*a)?;
    let clock = bench.clock();
    clock.steps += 1;
    let done = terminal || clock.steps >= clock.max_steps;
    if done {
        clock.steps = clock.max_steps;
        let initial = clock.initial_reward;
        reward += bench.bench_reward() - initial;
    }
    bench.bench_observe(obs)?;
    let info = if done { bench.bench_final_info(reward) } else { Info::new() };
    Ok(StepResult { reward, terminated: done, truncated: false, info })
}

/// The original's `WurtzExtractHeuristic` for levels 2 and 3 (docs/chemgymrl-reference.md §6): a fixed action sequence.
#[must_use]
pub fn wurtz_extract_heuristic(level: u8) -> Vec<usize> {
    match level {
        3 => vec![25, 39, 39, 2, 4, 4, 4, 4, 34, 39, 39, 4, 4, 4, 4, 4, 40],
        _ => vec![25, 9, 39, 2, 4, 4, 4, 4, 40],
    }
}

/// The original's `WaterOilHeuristic` for levels 2 and 3 (docs/chemgymrl-reference.md §6).
#[must_use]
pub fn water_oil_heuristic(level: u8) -> Vec<usize> {
    let head = [33, 9, 39, 39, 4, 4, 4, 4];
    let mut seq = head.to_vec();
    if level == 3 {
        seq.extend_from_slice(&head);
    }
    seq.extend_from_slice(&[24, 40]);
    seq
}

#[cfg(test)]
mod tests {
    use rand::{RngExt, SeedableRng};

    use super::*;
    use crate::distill::{DistillBench, DistillConfig};

    /// Runs random episodes of two copies of a bench, one with each kernel set, and asserts that
    /// observations, rewards and ends agree exactly.
    fn same_trajectories(fast: &mut dyn Env, reference: &mut dyn Env, n_actions: usize, episodes: u64) {
        let dim = fast.observation_space().flat_dim();
        let (mut o1, mut o2) = (vec![0.0f32; dim], vec![0.0f32; dim]);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for ep in 0..episodes {
            fast.reset_into(Some(ep), &mut o1).unwrap();
            reference.reset_into(Some(ep), &mut o2).unwrap();
            assert_eq!(o1, o2, "episode {ep} reset");
            for step in 0..50 {
                let a = Action::Discrete(rng.random_range(0..n_actions - 1));
                let (r1, r2) = (fast.step_into(&a, &mut o1).unwrap(), reference.step_into(&a, &mut o2).unwrap());
                assert_eq!(o1, o2, "episode {ep} step {step}");
                assert_eq!(r1.reward.to_bits(), r2.reward.to_bits(), "episode {ep} step {step}");
                assert_eq!(r1.terminated, r2.terminated);
                if r1.terminated {
                    break;
                }
            }
        }
    }

    #[test]
    fn premixed_resets_equal_a_reset_then_observe() {
        // `reset_into` copies the template's premixed vessels and draws their images; the plain
        // way resets and lets `observe` mix and draw: the same vessels, observations, reward
        // and random streams (checked along a random episode after each reset).
        for data in [DataSet::ChemGymRL, DataSet::Corrected] {
            for kind in [ExtractKind::WurtzV2, ExtractKind::WaterOilV0] {
                let mut fast = ExtractBench::new(kind, &ExtractConfig::new(data)).unwrap();
                let mut plain = ExtractBench::new(kind, &ExtractConfig::new(data)).unwrap();
                let dim = fast.observation_space().flat_dim();
                let (mut o_fast, mut o_plain) = (vec![0.0f32; dim], vec![0.0f32; dim]);
                let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
                for seed in [Some(0), Some(1), None, Some(7), None, Some(12)] {
                    fast.reset_into(seed, &mut o_fast).unwrap();
                    plain.reset_state(seed).unwrap();
                    plain.observe(&mut o_plain).unwrap();
                    assert_eq!(o_fast, o_plain, "{kind:?} {data:?} seed {seed:?}");
                    assert!(fast.vessels == plain.vessels, "{kind:?} {data:?} seed {seed:?}");
                    for _ in 0..rng.random_range(0..40) {
                        let a = Action::Discrete(rng.random_range(0..41));
                        let (r1, r2) = (fast.step_into(&a, &mut o_fast).unwrap(), plain.step_into(&a, &mut o_plain).unwrap());
                        assert_eq!((r1.reward.to_bits(), r1.terminated, r1.truncated), (r2.reward.to_bits(), r2.terminated, r2.truncated));
                        assert_eq!(o_fast, o_plain, "{kind:?} {data:?} seed {seed:?}");
                        if r1.terminated || r1.truncated {
                            break;
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn templates_of_different_targets_share_their_equal_materials() {
        // Every Wurtz target's template holds the same ether, ions and stock solvents: after
        // resets to each target, they are one allocation each (resets copy them without
        // touching reference counts), and each target's own product is its own.
        let mut env = ExtractBench::new(ExtractKind::WurtzV2, &ExtractConfig::new(DataSet::ChemGymRL)).unwrap();
        let mut obs = vec![0.0f32; env.observation_space().flat_dim()];
        let mut seed = 0;
        while env.templates.iter().any(Option::is_none) {
            env.reset_into(Some(seed), &mut obs).unwrap();
            seed += 1;
        }
        let templates: Vec<&ResetTemplate> = env.templates.iter().flatten().collect();
        let first = &templates[0].observed;
        for t in &templates[1..] {
            for v in [0, 3, 4] {
                for k in 0..first[v].vessel.portions().len().min(3) {
                    let (a, b) = (&t.observed[v].vessel.portions()[k], &first[v].vessel.portions()[k]);
                    assert!(Arc::ptr_eq(&a.material, &b.material), "vessel {v} portion {k} {}", a.material.name);
                    assert!(Arc::ptr_eq(a.class(), b.class()));
                    assert!(Arc::ptr_eq(&t.vessels[v].vessel.portions()[k].material, &a.material));
                }
            }
        }
        let products: Vec<&str> = templates.iter().map(|t| t.vessels[0].vessel.portions()[3].material.name.as_str()).collect();
        assert_eq!(products.len(), 7);
        assert_eq!(products.iter().filter(|n| **n == "dodecane").count(), 2, "{products:?}");
    }

    #[test]
    fn resets_from_templates_equal_freshly_built_vessels() {
        // Resets copy a template into the previous episode's vessels: the result must be the
        // built vessels exactly, whatever the previous episode did to them.
        for data in [DataSet::ChemGymRL, DataSet::Corrected] {
            for kind in [ExtractKind::WurtzV2, ExtractKind::WaterOilV0] {
                let mut env = ExtractBench::new(kind, &ExtractConfig::new(data)).unwrap();
                let mut obs = vec![0.0f32; env.observation_space().flat_dim()];
                let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
                for seed in 0..30 {
                    env.reset_state(Some(seed)).unwrap();
                    let built = env.build(env.target()).unwrap();
                    assert_eq!(env.vessels, built, "{kind:?} seed {seed}");
                    env.observe(&mut obs).unwrap();
                    for _ in 0..rng.random_range(0..30) {
                        env.step_into(&Action::Discrete(rng.random_range(0..40)), &mut obs).unwrap();
                    }
                }
            }
        }
        let mut env = DistillBench::new(&DistillConfig::new(DataSet::ChemGymRL)).unwrap();
        let mut obs = vec![0.0f32; env.observation_space().flat_dim()];
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
        for seed in 0..40 {
            env.reset_state(Some(seed)).unwrap();
            let salt = env.vessels()[0].vessel.portions().len() > 2;
            let built = env.build(env.target(), salt).unwrap();
            assert_eq!(env.vessels()[0].vessel, built, "seed {seed}");
            assert!(env.vessels()[1].vessel.portions().is_empty() && env.vessels()[2].vessel.portions().is_empty());
            for _ in 0..rng.random_range(0..30) {
                env.step_into(&Action::Discrete(rng.random_range(0..30)), &mut obs).unwrap();
            }
        }
    }

    #[test]
    fn fast_and_reference_kernels_give_the_same_vessels_and_stock_vessels_draw_no_image() {
        // Pours from the stock vessels are frequent here; their images are never drawn (the
        // original's are air only and take no draws), in either kernel.
        for kind in [ExtractKind::WurtzV2, ExtractKind::WaterOilV0] {
            let mut fast = ExtractBench::new(kind, &ExtractConfig::new(DataSet::ChemGymRL)).unwrap();
            let mut reference = fast.clone();
            reference.set_kernels(Kernels::Reference);
            let dim = fast.observation_space().flat_dim();
            let (mut o1, mut o2) = (vec![0.0f32; dim], vec![0.0f32; dim]);
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
            let mut stock_pours = 0;
            for ep in 0..6 {
                fast.reset_into(Some(ep), &mut o1).unwrap();
                reference.reset_into(Some(ep), &mut o2).unwrap();
                for _ in 0..50 {
                    let a = if rng.random_bool(0.4) { rng.random_range(25..35) } else { rng.random_range(0..40) };
                    stock_pours += usize::from((25..35).contains(&a));
                    let a = Action::Discrete(a);
                    let (r1, r2) = (fast.step_into(&a, &mut o1).unwrap(), reference.step_into(&a, &mut o2).unwrap());
                    assert_eq!(o1, o2);
                    assert!(fast.vessels() == reference.vessels(), "{kind:?} episode {ep}");
                    for v in 3..5 {
                        assert!(fast.vessels()[v].layers.image().is_none() && reference.vessels()[v].layers.image().is_none(), "{kind:?} stock vessel {v}");
                    }
                    if r1.terminated || r2.terminated {
                        break;
                    }
                }
            }
            assert!(stock_pours > 20, "{stock_pours}");
        }
    }

    #[test]
    fn fast_and_reference_kernels_give_the_same_episodes() {
        for data in [DataSet::ChemGymRL, DataSet::Corrected] {
            for kind in [ExtractKind::WurtzV2, ExtractKind::WaterOilV0] {
                let mut fast = ExtractBench::new(kind, &ExtractConfig::new(data)).unwrap();
                let mut reference = fast.clone();
                reference.set_kernels(Kernels::Reference);
                same_trajectories(&mut fast, &mut reference, 41, 8);
            }
            let mut fast = DistillBench::new(&DistillConfig::new(data)).unwrap();
            let mut reference = fast.clone();
            reference.set_kernels(Kernels::Reference);
            same_trajectories(&mut fast, &mut reference, 31, 8);
        }
    }
}
