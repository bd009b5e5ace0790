//! The reaction bench (RxN, thesis §6.1.2, §6.5.1): GenWurtzReact-v2/-v0, FictReact-v2 and the
//! FictReactBandit-v0/-v1 variants, with the original's spaces, 20-step episodes and rewards.

use std::sync::Arc;

use gomdp_core::{Action, Env, Info, InfoValue, Space, StepResult};

use crate::catalog::{Catalog, DataSet};
use crate::error::{Error, Result};
use crate::integrator::{IntegratorKind, Tolerances};
use crate::legacy_rng::LegacyRng;
use crate::material::SPECTRUM_POINTS;
use crate::reaction::Reactor;
use crate::spectrometer::{SpectralBasis, Spectrometer};
use crate::vessel::{Vessel, VesselQuirks};

/// The reaction benches the original registers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ReactionBenchKind {
    /// GenWurtzReact-v2: Wurtz coupling of three chlorohexanes, seven targets (NaCl included).
    GenWurtzV2,
    /// GenWurtzReact-v0: as v2 without the NaCl target (observation 209).
    GenWurtzV0,
    /// FictReact-v2: the fictitious A..I reactions, five targets, fict_E penalised.
    FictV2,
}

/// Layout of a reaction bench: which reaction set, vessels, heat action, targets and reward.
///
/// The thesis's "template" (§6.1.1): a new reaction bench is a new layout over data-file
/// reactions, with no code change.
#[derive(Debug, Clone, PartialEq)]
pub struct ReactionBenchLayout {
    /// Reaction set name in the catalog.
    pub reaction_set: String,
    /// Solvent and its amount in mol in the reaction vessel.
    pub solvent: (String, f64),
    /// Reagent vessels: material and amount in mol, one pour action each.
    pub reagents: Vec<(String, f64)>,
    /// Reservoir temperature at action 0 = 0, in K.
    pub min_temperature: f64,
    /// Reservoir temperature at action 0 = 1, in K.
    pub max_temperature: f64,
    /// Heat transfer (conductance × time) of each heat contact, J/K.
    pub heat_transfer: f64,
    /// Target materials, in one-hot order.
    pub targets: Vec<String>,
    /// A material whose amount is subtracted from the reward unless it is the target.
    pub penalized: Option<String>,
    /// Steps per episode.
    pub max_steps: u32,
    /// Pour actions at or below this value pour nothing (the original's threshold 1e-3).
    pub pour_threshold: f64,
}

impl ReactionBenchLayout {
    /// The original's layout of `kind` (docs/chemgymrl-reference.md §3).
    #[must_use]
    pub fn original(kind: ReactionBenchKind) -> ReactionBenchLayout {
        let wurtz_targets: Vec<String> =
            ["dodecane", "5-methylundecane", "4-ethyldecane", "5,6-dimethyldecane", "4-ethyl-5-methylnonane", "4,5-diethyloctane", "NaCl"]
                .iter()
                .map(|s| (*s).to_owned())
                .collect();
        match kind {
            ReactionBenchKind::GenWurtzV2 | ReactionBenchKind::GenWurtzV0 => ReactionBenchLayout {
                reaction_set: "chloro_wurtz".into(),
                solvent: ("diethyl ether".into(), 4.0),
                reagents: vec![("1-chlorohexane".into(), 1.0), ("2-chlorohexane".into(), 1.0), ("3-chlorohexane".into(), 1.0), ("Na".into(), 3.0)],
                min_temperature: 156.0,
                max_temperature: 307.0,
                heat_transfer: 500.0,
                targets: if kind == ReactionBenchKind::GenWurtzV2 { wurtz_targets } else { wurtz_targets[..6].to_vec() },
                penalized: None,
                max_steps: 20,
                pour_threshold: 1e-3,
            },
            ReactionBenchKind::FictV2 => ReactionBenchLayout {
                reaction_set: "fict_react".into(),
                solvent: ("H2O".into(), 30.0),
                reagents: vec![("fict_A".into(), 1.0), ("fict_B".into(), 1.0), ("fict_C".into(), 1.0), ("fict_D".into(), 3.0)],
                min_temperature: 273.0,
                max_temperature: 373.0,
                heat_transfer: 300.0,
                targets: ["fict_E", "fict_F", "fict_G", "fict_H", "fict_I"].iter().map(|s| (*s).to_owned()).collect(),
                penalized: Some("fict_E".into()),
                max_steps: 20,
                pour_threshold: 1e-3,
            },
        }
    }
}

/// Configuration of a reaction bench.
#[derive(Debug, Clone, PartialEq)]
pub struct ReactionBenchConfig {
    /// Which shipped data set supplies materials and reactions.
    pub data_set: DataSet,
    /// ODE tolerances of the reaction step (default rtol 1e-3, atol 1e-6, the original's).
    pub tolerances: Tolerances,
    /// Restrict the targets to this one (the original's `targets=[...]` argument).
    pub target: Option<String>,
    /// Which Dormand-Prince 5(4) implementation runs the reaction step (hand-written by
    /// default; the ODE crate's is the reference).
    pub integrator: IntegratorKind,
}

impl ReactionBenchConfig {
    /// The original's settings for `data_set`.
    #[must_use]
    pub fn new(data_set: DataSet) -> ReactionBenchConfig {
        ReactionBenchConfig { data_set, tolerances: Tolerances::default(), target: None, integrator: IntegratorKind::default() }
    }
}

/// A reaction bench environment (RxN).
///
/// # Description
/// Thesis §6.1.2 and §6.5.1: a reaction vessel holds a solvent; the agent heats or cools it by
/// contact with a reservoir and pours reagents in from reagent vessels; the reaction set's rate
/// equations (thesis eqs. 8.6-8.8) run for 0.01 s after every step, integrated with the
/// hand-written [`Rk45`](crate::Rk45) (`ReactionBenchConfig::integrator` selects the
/// `differential-equations` crate's Dormand-Prince as the reference; both run scipy's RK45 rules
/// and agree to within 1e-9 mol, so the choice changes no version).
///
/// # Action Space
/// `Box(0, 1, (1 + n_reagents,))` (5 for the shipped benches): a0 sets the reservoir temperature
/// T_f = min + a0·(max − min) (156-307 K Wurtz, 273-373 K fictitious) for a heat contact of 500
/// (300) J/K; a_i (i ≥ 1) pours fraction a_i of what is left in reagent vessel i (nothing when
/// a_i ≤ 1e-3). Deviation: actions outside [0, 1], NaN or of the wrong length are rejected with an
/// error (the original passes them through, so a0 > 1 heated beyond T_max).
///
/// # Observation Space
/// `Box(0, 1, (3 + 200 + n_targets,))`, f32:
///
/// | Index | Name | Unit | Min | Max |
/// |---|---|---|---|---|
/// | 0 | temperature / 1000 | K/1000 | 0 | 1 |
/// | 1 | filled volume / capacity | 1 | 0 | 1 |
/// | 2 | pressure (not modelled, always 0) | 1 | 0 | 1 |
/// | 3..203 | UV-Vis absorbance on the 2000-20000 nm axis | 1 | 0 | 1 |
/// | 203.. | target one-hot | 1 | 0 | 1 |
///
/// # Rewards
/// 0 on every step but the last, which pays R(final) − R(initial) with R = mol of the target in
/// the reaction vessel (minus mol of fict_E on FictReact-v2 when the target is not fict_E);
/// R(initial) = 0.
///
/// # Starting State
/// Reaction vessel at 297 K with 4 mol diethyl ether (30 mol H2O), reagent vessels with 1, 1, 1
/// and 3 mol (the original's 3 mol Na / fict_D; the thesis says 1). The target is drawn as the
/// original does: `np.random.seed(seed); np.random.choice(targets)` (MT19937).
///
/// # Episode End
/// 1. Termination: after 20 steps (the original returns `terminated=True`, never truncates).
///
/// # Arguments
///
/// | Name | Default | Purpose | Range |
/// |---|---|---|---|
/// | `data` | `chemgymrl` | data set | `chemgymrl`, `corrected` |
/// | `rtol` | 1e-3 | ODE relative tolerance | > 0 |
/// | `atol` | 1e-6 | ODE absolute tolerance | > 0 |
/// | `target` | all | fix the target | a target name |
///
/// `registry.make("gomdp/GenWurtzReact-v2", &EnvOptions::new().with("data", "corrected"))`.
///
/// # Vectorized
/// Through `gomdp_core::VecEnv`; episodes are independent and seeded per env.
///
/// # Version History
/// - v2 (GenWurtzReact, FictReact): port of ChemGymRL@ab8227b's v2 benches.
/// - v0 (GenWurtzReact): the six alkane targets only.
#[derive(Debug, Clone)]
pub struct ReactionBench {
    layout: ReactionBenchLayout,
    reactor: Reactor,
    spectra: SpectralBasis,
    template: Vec<Vessel>,
    vessels: Vec<Vessel>,
    target: usize,
    steps: u32,
    initial_reward: f64,
    rng: LegacyRng,
    obs_space: Space,
    act_space: Space,
}

fn catalog(data_set: DataSet) -> Result<Arc<Catalog>> {
    use std::sync::OnceLock;
    static CHEMGYMRL: OnceLock<std::result::Result<Arc<Catalog>, String>> = OnceLock::new();
    static CORRECTED: OnceLock<std::result::Result<Arc<Catalog>, String>> = OnceLock::new();
    let cell = match data_set {
        DataSet::ChemGymRL => &CHEMGYMRL,
        DataSet::Corrected => &CORRECTED,
    };
    cell.get_or_init(|| Catalog::builtin(data_set).map(Arc::new).map_err(|e| e.to_string())).clone().map_err(Error::Config)
}

/// The shipped catalog of `data_set`, parsed once per process and shared.
pub fn shared_catalog(data_set: DataSet) -> Result<Arc<Catalog>> {
    catalog(data_set)
}

impl ReactionBench {
    /// One of the original's benches.
    pub fn new(kind: ReactionBenchKind, config: &ReactionBenchConfig) -> Result<ReactionBench> {
        let catalog = catalog(config.data_set)?;
        ReactionBench::with_layout(ReactionBenchLayout::original(kind), &catalog, config)
    }

    /// A bench with a custom layout over any catalog.
    pub fn with_layout(mut layout: ReactionBenchLayout, catalog: &Catalog, config: &ReactionBenchConfig) -> Result<ReactionBench> {
        if let Some(target) = &config.target {
            if !layout.targets.contains(target) {
                return Err(Error::Config(format!("target `{target}` is not one of {}", layout.targets.join(", "))));
            }
            layout.targets = vec![target.clone()];
        }
        if layout.targets.is_empty() || layout.max_steps == 0 {
            return Err(Error::Config("a reaction bench needs at least one target and one step".into()));
        }
        if !(layout.min_temperature > 0.0 && layout.max_temperature >= layout.min_temperature && layout.heat_transfer >= 0.0) {
            return Err(Error::Config(format!("bad heat action {}-{} K, {} J/K", layout.min_temperature, layout.max_temperature, layout.heat_transfer)));
        }
        let set = catalog.reaction_set(&layout.reaction_set)?.clone();
        for target in &layout.targets {
            catalog.material(target)?;
        }
        let integrator = config.integrator.build(config.tolerances)?;
        let quirks = VesselQuirks { pour_reverts_to_class: config.data_set == DataSet::ChemGymRL };
        let make = |label: &str, name: &str, mol: f64| -> Result<Vessel> {
            let mut v = Vessel::new(label, 1.0);
            v.ignore_layout = true;
            v.quirks = quirks;
            v.add(catalog.material(name)?, mol)?;
            Ok(v)
        };
        let mut template = vec![make("Reaction Vessel", &layout.solvent.0, layout.solvent.1)?];
        for (name, mol) in &layout.reagents {
            template.push(make(&format!("{name} Vessel"), name, *mol)?);
        }
        let n_obs = 3 + SPECTRUM_POINTS + layout.targets.len();
        let n_act = 1 + layout.reagents.len();
        let spectra = SpectralBasis::new(set.species.iter().chain(template.iter().flat_map(|v| v.portions().iter().map(|p| &p.material))));
        Ok(ReactionBench {
            reactor: Reactor::new(set, integrator),
            spectra,
            vessels: template.clone(),
            template,
            target: 0,
            steps: 0,
            initial_reward: 0.0,
            rng: LegacyRng::new(0),
            obs_space: Space::uniform_box(n_obs, 0.0, 1.0)?,
            act_space: Space::uniform_box(n_act, 0.0, 1.0)?,
            layout,
        })
    }

    /// The layout.
    #[must_use]
    pub fn layout(&self) -> &ReactionBenchLayout {
        &self.layout
    }

    /// The vessels: index 0 is the reaction vessel, then one per reagent.
    #[must_use]
    pub fn vessels(&self) -> &[Vessel] {
        &self.vessels
    }

    /// Name of the current target.
    #[must_use]
    pub fn target(&self) -> &str {
        &self.layout.targets[self.target]
    }

    /// Index of the current target in the one-hot.
    #[must_use]
    pub fn target_index(&self) -> usize {
        self.target
    }

    /// Steps taken in this episode.
    #[must_use]
    pub fn steps(&self) -> u32 {
        self.steps
    }

    /// R = mol(target) in the reaction vessel, minus the penalized material's mol when that is
    /// not the target (docs/chemgymrl-reference.md §3).
    #[must_use]
    pub fn reward_value(&self) -> f64 {
        let vessel = &self.vessels[0];
        let target = self.target();
        let mut r = vessel.mol(target);
        if let Some(p) = self.layout.penalized.as_ref().filter(|p| *p != target) {
            r -= vessel.mol(p);
        }
        r
    }

    fn observe(&self, obs: &mut [f32]) {
        let vessel = &self.vessels[0];
        obs[..3].copy_from_slice(&Spectrometer.pvt(vessel));
        self.spectra.measure_into(vessel, &mut obs[3..3 + SPECTRUM_POINTS]);
        let hot = &mut obs[3 + SPECTRUM_POINTS..];
        hot.iter_mut().for_each(|x| *x = 0.0);
        hot[self.target] = 1.0;
    }

    /// Validates an action: the right length, finite, inside [0, 1].
    fn check_action<'a>(&self, action: &'a Action) -> Result<&'a [f32]> {
        self.act_space.check(action)?;
        match action {
            Action::Continuous(a) => Ok(a),
            _ => Err(Error::Core(gomdp_core::Error::ActionOutOfSpace { action: format!("{action:?}"), space: self.act_space.to_string() })),
        }
    }

    /// Applies one step's actions and the reaction (docs/chemgymrl-reference.md §1 step, continuous branch).
    fn apply(&mut self, action: &[f32]) -> Result<()> {
        let a0 = f64::from(action[0]);
        let activ = if a0 > 0.0 { a0 } else { 0.0 };
        let tf = activ * (self.layout.max_temperature - self.layout.min_temperature) + self.layout.min_temperature;
        self.vessels[0].heat_contact(tf, self.layout.heat_transfer, None)?;
        for (idx, value) in action.iter().enumerate().skip(1) {
            let v = f64::from(*value);
            let fraction = if v > self.layout.pour_threshold { v } else { 0.0 };
            if fraction > 0.0 {
                let (head, tail) = self.vessels.split_at_mut(idx);
                tail[0].pour_by_fraction(&mut head[0], fraction)?;
            }
        }
        let dt = self.vessels[0].default_dt;
        self.reactor.react(&mut self.vessels[0], dt)?;
        Ok(())
    }

    fn reset_state(&mut self, seed: Option<u64>) {
        if let Some(seed) = seed {
            self.rng.reseed(seed);
        }
        self.target = self.rng.choice(self.layout.targets.len());
        self.vessels.clone_from(&self.template);
        self.steps = 0;
        self.initial_reward = self.reward_value();
    }

    fn final_info(&self) -> Info {
        let reward = self.reward_value() - self.initial_reward;
        Info::new()
            .with("outcome", InfoValue::Text(if reward > 0.0 { "success" } else { "failure" }.into()))
            .with("target", InfoValue::Text(self.target().to_owned()))
            .with("target_mol", InfoValue::Float(self.vessels[0].mol(self.target())))
    }
}

impl Env for ReactionBench {
    fn observation_space(&self) -> &Space {
        &self.obs_space
    }

    fn action_space(&self) -> &Space {
        &self.act_space
    }

    fn reset_into(&mut self, seed: Option<u64>, obs: &mut [f32]) -> gomdp_core::Result<Info> {
        self.reset_state(seed);
        self.observe(obs);
        Ok(Info::new().with("target", InfoValue::Text(self.target().to_owned())))
    }

    fn step_into(&mut self, action: &Action, obs: &mut [f32]) -> gomdp_core::Result<StepResult> {
        if self.steps >= self.layout.max_steps {
            return Err(gomdp_core::Error::StepAfterEnd);
        }
        let action = self.check_action(action)?;
        self.apply(action)?;
        self.steps += 1;
        self.observe(obs);
        let done = self.steps >= self.layout.max_steps;
        if done {
            let reward = self.reward_value() - self.initial_reward;
            Ok(StepResult { reward, terminated: true, truncated: false, info: self.final_info() })
        } else {
            Ok(StepResult { reward: 0.0, terminated: false, truncated: false, info: Info::new() })
        }
    }
}

/// FictReactBandit-v0/-v1: the whole 20-step FictReact episode as one bandit pull.
///
/// # Description
/// docs/chemgymrl-reference.md §3: the observation is the target one-hot only; one `step` runs the full episode.
///
/// # Action Space
/// `Box(0, 1, (9,))`: a0..a4 as FictReact-v2's action, applied every step (a0 held constant);
/// a5..a8 are gates g_i: reagent i is poured (fraction a_i) exactly once, at the first step
/// s > 20·g_i − 0.5 (never when g_i ≥ 0.975).
///
/// # Observation Space
/// `Box(0, 1, (n_targets,))`: the target one-hot (5 for v0, 1 for v1, whose only target is fict_I).
///
/// # Rewards
/// FictReact-v2's episode return, R(final) − R(initial).
///
/// # Starting State
/// As FictReact-v2.
///
/// # Episode End
/// 1. Termination: after the single step.
///
/// # Arguments
/// `data`, `rtol`, `atol` as [`ReactionBench`].
///
/// # Vectorized
/// Through `gomdp_core::VecEnv`.
///
/// # Version History
/// - v1: target fixed to fict_I.
/// - v0: port of ChemGymRL@ab8227b's `FictReactBandit_v0`.
#[derive(Debug, Clone)]
pub struct ReactionBandit {
    bench: ReactionBench,
    done: bool,
    obs_space: Space,
    act_space: Space,
}

impl ReactionBandit {
    /// The bandit over `bench` (FictReact-v2's layout in the original).
    pub fn new(bench: ReactionBench) -> Result<ReactionBandit> {
        let n_targets = bench.layout.targets.len();
        let n_act = bench.act_space.flat_dim() + bench.layout.reagents.len();
        Ok(ReactionBandit {
            obs_space: Space::uniform_box(n_targets, 0.0, 1.0)?,
            act_space: Space::uniform_box(n_act, 0.0, 1.0)?,
            bench,
            done: false,
        })
    }

    /// The underlying bench (vessels after the last pull).
    #[must_use]
    pub fn bench(&self) -> &ReactionBench {
        &self.bench
    }
}

impl Env for ReactionBandit {
    fn observation_space(&self) -> &Space {
        &self.obs_space
    }

    fn action_space(&self) -> &Space {
        &self.act_space
    }

    fn reset_into(&mut self, seed: Option<u64>, obs: &mut [f32]) -> gomdp_core::Result<Info> {
        self.bench.reset_state(seed);
        self.done = false;
        obs.iter_mut().for_each(|x| *x = 0.0);
        obs[self.bench.target] = 1.0;
        Ok(Info::new().with("target", InfoValue::Text(self.bench.target().to_owned())))
    }

    fn step_into(&mut self, action: &Action, obs: &mut [f32]) -> gomdp_core::Result<StepResult> {
        if self.done {
            return Err(gomdp_core::Error::StepAfterEnd);
        }
        self.act_space.check(action)?;
        let Action::Continuous(a) = action else {
            return Err(gomdp_core::Error::ActionOutOfSpace { action: format!("{action:?}"), space: self.act_space.to_string() });
        };
        let n_pour = self.bench.layout.reagents.len();
        let base = &a[..a.len() - n_pour];
        let max_steps = f64::from(self.bench.layout.max_steps);
        let mut gates: Vec<f64> = a[a.len() - n_pour..].iter().map(|g| f64::from(*g) * max_steps - 0.5).collect();
        while self.bench.steps < self.bench.layout.max_steps {
            let step = f64::from(self.bench.steps);
            let mut act = base.to_vec();
            for (i, gate) in gates.iter().enumerate() {
                if *gate >= step {
                    act[1 + i] = 0.0;
                }
            }
            self.bench.apply(&act)?;
            self.bench.steps += 1;
            for gate in &mut gates {
                if *gate < step {
                    *gate = max_steps;
                }
            }
        }
        self.done = true;
        obs.iter_mut().for_each(|x| *x = 0.0);
        obs[self.bench.target] = 1.0;
        let reward = self.bench.reward_value() - self.bench.initial_reward;
        Ok(StepResult { reward, terminated: true, truncated: false, info: self.bench.final_info() })
    }
}
#[cfg(test)]
mod tests {
    use super::*;
    use crate::heuristics::ReactionPolicy;

    fn bench(kind: ReactionBenchKind, integrator: IntegratorKind) -> ReactionBench {
        let config = ReactionBenchConfig { integrator, ..ReactionBenchConfig::new(DataSet::ChemGymRL) };
        ReactionBench::new(kind, &config).unwrap()
    }

    /// The first reset seed whose target is `target`.
    fn seed_of(env: &mut ReactionBench, target: &str) -> u64 {
        let mut obs = vec![0.0f32; env.observation_space().flat_dim()];
        (0..200).find(|seed| env.reset_into(Some(*seed), &mut obs).is_ok() && env.target() == target).unwrap()
    }

    /// Runs one episode from `seed` with `policy`; returns the return and the reaction vessel's
    /// amounts (in portion order) after every step.
    fn episode(env: &mut ReactionBench, seed: u64, policy: &mut ReactionPolicy) -> (f64, Vec<Vec<(String, f64)>>) {
        let mut obs = vec![0.0f32; env.observation_space().flat_dim()];
        env.reset_into(Some(seed), &mut obs).unwrap();
        let mut ret = 0.0;
        let mut amounts = Vec::new();
        for _ in 0..env.layout().max_steps {
            let step = env.step_into(&policy.act(&obs), &mut obs).unwrap();
            ret += step.reward;
            amounts.push(env.vessels()[0].portions().iter().map(|p| (p.material.name.clone(), p.mol)).collect());
        }
        (ret, amounts)
    }

    #[test]
    fn both_integrators_reproduce_the_originals_heuristic_returns() {
        // docs/chemgymrl-reference.md §9 reference returns; the tolerance is 2e-5 (the references are printed to 6 decimals), and the two Dormand-Prince
        // implementations must agree with each other to 1e-9.
        let wurtz = ReactionPolicy::WurtzHeuristic { n_targets: 7 };
        let cases = [
            (ReactionBenchKind::GenWurtzV2, wurtz.clone(), "dodecane", 0.449358),
            (ReactionBenchKind::GenWurtzV2, wurtz.clone(), "5-methylundecane", 0.270060),
            (ReactionBenchKind::GenWurtzV2, wurtz.clone(), "4-ethyldecane", 0.270394),
            (ReactionBenchKind::GenWurtzV2, wurtz.clone(), "5,6-dimethyldecane", 0.449440),
            (ReactionBenchKind::GenWurtzV2, wurtz.clone(), "4-ethyl-5-methylnonane", 0.270388),
            (ReactionBenchKind::GenWurtzV2, wurtz.clone(), "4,5-diethyloctane", 0.449917),
            (ReactionBenchKind::GenWurtzV2, wurtz, "NaCl", 2.079276),
            (ReactionBenchKind::FictV2, ReactionPolicy::FictHeuristic, "fict_E", 0.855762),
            (ReactionBenchKind::FictV2, ReactionPolicy::FictHeuristic, "fict_F", 0.996951),
            (ReactionBenchKind::FictV2, ReactionPolicy::FictHeuristic, "fict_G", 0.997040),
            (ReactionBenchKind::FictV2, ReactionPolicy::FictHeuristic, "fict_H", 0.997040),
            (ReactionBenchKind::FictV2, ReactionPolicy::FictHeuristic, "fict_I", 0.286320),
        ];
        for (kind, policy, target, expect) in cases {
            let returns: Vec<f64> = IntegratorKind::ALL
                .iter()
                .map(|integrator| {
                    let mut env = bench(kind, *integrator);
                    let seed = seed_of(&mut env, target);
                    let (ret, _) = episode(&mut env, seed, &mut policy.clone());
                    assert!((ret - expect).abs() <= 2e-5, "{target} on {}: {ret:.7} vs {expect}", integrator.name());
                    ret
                })
                .collect();
            assert!((returns[0] - returns[1]).abs() <= 1e-9, "{target}: rk45 {} vs ode crate {}", returns[0], returns[1]);
        }
    }

    #[test]
    fn both_integrators_follow_the_same_trajectory_under_random_actions() {
        // Every material's amount after every step of random episodes, within a thousandth of
        // the integrators' absolute tolerance (1e-6 mol/L in a vessel of at most 1 L).
        for kind in [ReactionBenchKind::GenWurtzV2, ReactionBenchKind::FictV2] {
            for seed in 0..4 {
                let fast = episode(&mut bench(kind, IntegratorKind::Rk45), seed, &mut ReactionPolicy::random(5, seed));
                let reference = episode(&mut bench(kind, IntegratorKind::OdeCrate), seed, &mut ReactionPolicy::random(5, seed));
                assert!((fast.0 - reference.0).abs() <= 1e-9);
                for (step, (a, b)) in fast.1.iter().zip(&reference.1).enumerate() {
                    assert_eq!(a.len(), b.len(), "step {step}");
                    for ((name, x), (other, y)) in a.iter().zip(b) {
                        assert_eq!(name, other);
                        assert!(*x >= 0.0, "{name} = {x} after step {step}");
                        assert!((x - y).abs() <= 1e-9, "{kind:?} seed {seed} step {step} {name}: rk45 {x} vs ode crate {y}");
                    }
                }
            }
        }
    }
}
