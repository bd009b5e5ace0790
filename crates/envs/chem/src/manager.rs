//! The lab manager (thesis §6.8, left there as future work): an agent that sends vessels to
//! benches, where bench agents (the heuristics) operate, pays for measurements (requested in the original's
//! tracker, https://github.com/chemgymrl/chemgymrl/issues/210, "measurement actions with costs") and is rewarded with the lab's final
//! product.
//!
//! Deviation: nothing of this exists in the original's `main` (its `lab/manager.py` does not
//! run); spaces follow the benches' Gymnasium style (Box observation, Discrete actions).

use gomdp_core::{Action, Env, Info, InfoValue, Space, StepResult, derive_seed};

use crate::catalog::DataSet;
use crate::error::{Error, Result};
use crate::lab::{Driver, LabConfig, run_distillation, run_extraction, run_reaction};
use crate::layers::LayeredVessel;

/// Observation entries per vessel slot.
pub const SLOT_FEATURES: usize = 7;

/// Configuration of the lab manager.
#[derive(Debug, Clone, PartialEq)]
pub struct ManagerConfig {
    /// Data set of every bench.
    pub data_set: DataSet,
    /// The product the lab must deliver.
    pub target: String,
    /// Number of vessel slots on the manager's shelf.
    pub slots: usize,
    /// Episode length in manager decisions.
    pub max_steps: u32,
    /// Cost of sending a vessel to a bench (time and reagents).
    pub bench_cost: f64,
    /// Cost of one purity measurement (assay of the target's amount and purity).
    pub measure_cost: f64,
    /// Heuristic level of the extraction bench's agent.
    pub extract_level: u8,
    /// Heuristic level of the distillation bench's agent.
    pub distill_level: u8,
}

impl ManagerConfig {
    /// Dodecane, 3 slots, 12 decisions, bench cost 0.01, measurement cost 0.02.
    #[must_use]
    pub fn new(data_set: DataSet) -> ManagerConfig {
        ManagerConfig { data_set, target: "dodecane".into(), slots: 3, max_steps: 12, bench_cost: 0.01, measure_cost: 0.02, extract_level: 2, distill_level: 3 }
    }
}

/// What a manager action does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ManagerAction {
    /// Run the reaction bench; its vessel goes to the first free slot.
    React,
    /// Send the vessel in a slot to the extraction bench (the output replaces it).
    Extract(usize),
    /// Send the vessel in a slot to the distillation bench (the output replaces it).
    Distill(usize),
    /// Measure the target's amount and purity in a slot (costs `measure_cost`).
    Measure(usize),
    /// Deliver the vessel in a slot as the lab's product (ends the episode).
    Submit(usize),
}

impl ManagerAction {
    /// Decodes a flat index: 0 = React, then 4 actions per slot.
    #[must_use]
    pub fn decode(index: usize) -> ManagerAction {
        if index == 0 {
            return ManagerAction::React;
        }
        let (slot, kind) = ((index - 1) / 4, (index - 1) % 4);
        match kind {
            0 => ManagerAction::Extract(slot),
            1 => ManagerAction::Distill(slot),
            2 => ManagerAction::Measure(slot),
            _ => ManagerAction::Submit(slot),
        }
    }

    /// The flat index.
    #[must_use]
    pub fn index(self) -> usize {
        match self {
            ManagerAction::React => 0,
            ManagerAction::Extract(s) => 1 + 4 * s,
            ManagerAction::Distill(s) => 2 + 4 * s,
            ManagerAction::Measure(s) => 3 + 4 * s,
            ManagerAction::Submit(s) => 4 + 4 * s,
        }
    }
}

#[derive(Debug, Clone)]
struct Slot {
    vessel: LayeredVessel,
    extractions: u32,
    distillations: u32,
    measured: Option<(f64, f64)>,
}

/// `gomdp/LabManager-v0`.
///
/// # Observation
/// Box(0, 1, (7·slots + 1,)): per slot [occupied, extractions/3, distillations/3, filled
/// fraction, measured?, measured purity, measured target mol (clipped at 1)], then
/// steps/max_steps. Purity is only known after a (paid) measurement of the current vessel.
///
/// # Action
/// Discrete(1 + 4·slots): 0 react; for slot i: 1+4i extract, 2+4i distill, 3+4i measure, 4+4i
/// submit. Acting on an empty slot, or reacting with no free slot, costs 0.1 and does nothing.
///
/// # Reward
/// −bench_cost per bench visit, −measure_cost per measurement, and on submission the product's
/// amount·purity = n_target²/n_total (the benches' purity-weighted amount).
#[derive(Debug, Clone)]
pub struct LabManager {
    config: ManagerConfig,
    slots: Vec<Option<Slot>>,
    steps: u32,
    seed: u64,
    started: bool,
    obs_space: Space,
    act_space: Space,
}

impl LabManager {
    /// A new manager env.
    pub fn new(config: &ManagerConfig) -> Result<LabManager> {
        if config.slots == 0 || config.max_steps == 0 {
            return Err(Error::Config(format!("lab manager needs slots ≥ 1 and max_steps ≥ 1, got {} and {}", config.slots, config.max_steps)));
        }
        for (name, cost) in [("bench_cost", config.bench_cost), ("measure_cost", config.measure_cost)] {
            if !(cost.is_finite() && cost >= 0.0) {
                return Err(Error::Config(format!("{name} must be a finite non-negative number, got {cost}")));
            }
        }
        Ok(LabManager {
            obs_space: Space::uniform_box(SLOT_FEATURES * config.slots + 1, 0.0, 1.0)?,
            act_space: Space::Discrete { n: (1 + 4 * config.slots) as u64 },
            config: config.clone(),
            slots: vec![None; config.slots],
            steps: 0,
            seed: 0,
            started: false,
        })
    }

    /// The vessel in `slot`, if any.
    #[must_use]
    pub fn vessel(&self, slot: usize) -> Option<&LayeredVessel> {
        self.slots.get(slot).and_then(|s| s.as_ref()).map(|s| &s.vessel)
    }

    fn lab(&self) -> LabConfig {
        LabConfig { data_set: self.config.data_set, target: self.config.target.clone(), seed: self.seed }
    }

    fn observe(&self, obs: &mut [f32]) {
        obs.iter_mut().for_each(|x| *x = 0.0);
        for (i, slot) in self.slots.iter().enumerate() {
            let Some(s) = slot else { continue };
            let o = &mut obs[i * SLOT_FEATURES..(i + 1) * SLOT_FEATURES];
            o[0] = 1.0;
            o[1] = (s.extractions as f32 / 3.0).min(1.0);
            o[2] = (s.distillations as f32 / 3.0).min(1.0);
            o[3] = ((s.vessel.vessel.filled_volume() / s.vessel.vessel.volume) as f32).clamp(0.0, 1.0);
            if let Some((purity, mol)) = s.measured {
                o[4] = 1.0;
                o[5] = purity as f32;
                o[6] = (mol as f32).min(1.0);
            }
        }
        obs[SLOT_FEATURES * self.config.slots] = self.steps as f32 / self.config.max_steps as f32;
    }

    fn product_value(&self, v: &LayeredVessel) -> f64 {
        let total = v.vessel.total_mol();
        let n = v.vessel.mol(&self.config.target);
        if total > 0.0 { n * n / total } else { 0.0 }
    }

    /// Applies a decoded action; returns (reward, submitted product value).
    fn apply(&mut self, action: ManagerAction) -> Result<(f64, Option<f64>)> {
        let lab = self.lab();
        let seed = derive_seed(self.seed, u64::from(self.steps));
        let occupied = |s: usize, slots: &[Option<Slot>]| slots.get(s).is_some_and(Option::is_some);
        match action {
            ManagerAction::React => {
                let Some(free) = self.slots.iter().position(Option::is_none) else { return Ok((-0.1, None)) };
                let (vessel, _) = run_reaction(&lab, &mut Driver::Heuristic { level: 2 }, seed)?;
                self.slots[free] = Some(Slot { vessel, extractions: 0, distillations: 0, measured: None });
                Ok((-self.config.bench_cost, None))
            }
            ManagerAction::Extract(s) | ManagerAction::Distill(s) => {
                if !occupied(s, &self.slots) {
                    return Ok((-0.1, None));
                }
                let Some(mut slot) = self.slots[s].take() else { return Ok((-0.1, None)) };
                let out = if let ManagerAction::Extract(_) = action {
                    slot.extractions += 1;
                    run_extraction(&lab, slot.vessel, &mut Driver::Heuristic { level: self.config.extract_level }, seed)?.0
                } else {
                    slot.distillations += 1;
                    run_distillation(&lab, slot.vessel, &mut Driver::Heuristic { level: self.config.distill_level }, seed)?.0
                };
                slot.vessel = out;
                slot.measured = None;
                self.slots[s] = Some(slot);
                Ok((-self.config.bench_cost, None))
            }
            ManagerAction::Measure(s) => {
                let target = self.config.target.clone();
                match self.slots.get_mut(s).and_then(|x| x.as_mut()) {
                    Some(slot) => {
                        let v = &slot.vessel.vessel;
                        let total = v.total_mol();
                        let n = v.mol(&target);
                        slot.measured = Some((if total > 0.0 { n / total } else { 0.0 }, n));
                        Ok((-self.config.measure_cost, None))
                    }
                    None => Ok((-0.1, None)),
                }
            }
            ManagerAction::Submit(s) => match self.slots.get(s).and_then(|x| x.as_ref()) {
                Some(slot) => {
                    let value = self.product_value(&slot.vessel);
                    Ok((value, Some(value)))
                }
                None => Ok((-0.1, None)),
            },
        }
    }
}

impl Env for LabManager {
    fn observation_space(&self) -> &Space {
        &self.obs_space
    }

    fn action_space(&self) -> &Space {
        &self.act_space
    }

    fn reset_into(&mut self, seed: Option<u64>, obs: &mut [f32]) -> gomdp_core::Result<Info> {
        self.seed = seed.unwrap_or_else(|| derive_seed(self.seed, 1 << 32));
        self.slots = vec![None; self.config.slots];
        self.steps = 0;
        self.started = true;
        self.observe(obs);
        Ok(Info::new().with("target", InfoValue::Text(self.config.target.clone())))
    }

    fn step_into(&mut self, action: &Action, obs: &mut [f32]) -> gomdp_core::Result<StepResult> {
        if !self.started {
            return Err(gomdp_core::Error::StepBeforeReset);
        }
        if self.steps >= self.config.max_steps {
            return Err(gomdp_core::Error::StepAfterEnd);
        }
        let index = self.act_space.check_discrete(action)?;
        let (reward, submitted) = self.apply(ManagerAction::decode(index))?;
        self.steps += 1;
        let timeout = submitted.is_none() && self.steps >= self.config.max_steps;
        if submitted.is_some() {
            self.steps = self.config.max_steps;
        }
        self.observe(obs);
        let mut info = Info::new();
        if let Some(value) = submitted {
            info = info.with("outcome", InfoValue::Text(if value > 0.0 { "success" } else { "failure" }.into())).with("product", InfoValue::Float(value));
        } else if timeout {
            info = info.with("outcome", InfoValue::Text("timeout".into()));
        }
        Ok(StepResult { reward, terminated: submitted.is_some(), truncated: timeout, info })
    }
}

fn option_err(id: &str, e: impl std::fmt::Display) -> gomdp_core::Error {
    gomdp_core::Error::InvalidOption { env: id.into(), message: e.to_string() }
}

fn data_and_target(id: &str, options: &gomdp_core::EnvOptions, known: &[&str]) -> gomdp_core::Result<(DataSet, Option<String>)> {
    options.reject_unknown(id, known)?;
    let data = DataSet::from_name(&options.str_or(id, "data", "chemgymrl")?).map_err(|e| option_err(id, e))?;
    let target = match options.get("target") {
        None => None,
        Some(_) => Some(options.str_or(id, "target", "")?),
    };
    Ok((data, target))
}

fn make_extract(id: &str, kind: crate::extract::ExtractKind, options: &gomdp_core::EnvOptions) -> gomdp_core::Result<Box<dyn Env>> {
    let (data_set, target) = data_and_target(id, options, &["data", "target"])?;
    let env = crate::extract::ExtractBench::new(kind, &crate::extract::ExtractConfig { data_set, target }).map_err(|e| option_err(id, e))?;
    Ok(Box::new(env))
}

fn make_wurtz_extract(options: &gomdp_core::EnvOptions) -> gomdp_core::Result<Box<dyn Env>> {
    make_extract("gomdp/GenWurtzExtract-v2", crate::extract::ExtractKind::WurtzV2, options)
}

fn make_water_oil(options: &gomdp_core::EnvOptions) -> gomdp_core::Result<Box<dyn Env>> {
    make_extract("gomdp/WaterOilExtract-v0", crate::extract::ExtractKind::WaterOilV0, options)
}

fn make_distill(options: &gomdp_core::EnvOptions) -> gomdp_core::Result<Box<dyn Env>> {
    let id = "gomdp/GenWurtzDistill-v2";
    let (data_set, target) = data_and_target(id, options, &["data", "target"])?;
    let env = crate::distill::DistillBench::new(&crate::distill::DistillConfig { target, ..crate::distill::DistillConfig::new(data_set) }).map_err(|e| option_err(id, e))?;
    Ok(Box::new(env))
}

fn make_manager(options: &gomdp_core::EnvOptions) -> gomdp_core::Result<Box<dyn Env>> {
    let id = "gomdp/LabManager-v0";
    let (data_set, target) = data_and_target(id, options, &["data", "target", "slots", "max_steps", "bench_cost", "measure_cost"])?;
    let d = ManagerConfig::new(data_set);
    let config = ManagerConfig {
        target: target.unwrap_or(d.target.clone()),
        slots: usize::try_from(options.u64_or(id, "slots", d.slots as u64)?).map_err(|e| option_err(id, e))?,
        max_steps: u32::try_from(options.u64_or(id, "max_steps", u64::from(d.max_steps))?).map_err(|e| option_err(id, e))?,
        bench_cost: options.f64_or(id, "bench_cost", d.bench_cost)?,
        measure_cost: options.f64_or(id, "measure_cost", d.measure_cost)?,
        ..d
    };
    Ok(Box::new(LabManager::new(&config).map_err(|e| option_err(id, e))?))
}

/// Ids of the part-2 environments: extraction, distillation and the lab manager.
pub const LAB_ENV_IDS: [&str; 4] = ["gomdp/GenWurtzExtract-v2", "gomdp/WaterOilExtract-v0", "gomdp/GenWurtzDistill-v2", "gomdp/LabManager-v0"];

/// Registers the extraction and distillation benches and the lab manager.
///
/// Options: `data` (`chemgymrl` | `corrected`) and `target` for all; the manager also takes
/// `slots`, `max_steps`, `bench_cost`, `measure_cost`. Episodes end inside the envs (50 bench
/// steps; the manager's `max_steps`), so no registry time limit is set.
pub fn register_lab(reg: &mut gomdp_core::Registry) {
    use gomdp_core::EnvSpec;
    reg.register(EnvSpec { id: LAB_ENV_IDS[0], description: "ChemGymRL extraction bench: Wurtz product from ether with Na+/Cl-", max_episode_steps: None, constructor: make_wurtz_extract });
    reg.register(EnvSpec { id: LAB_ENV_IDS[1], description: "ChemGymRL extraction bench: NaCl from hexane into water", max_episode_steps: None, constructor: make_water_oil });
    reg.register(EnvSpec { id: LAB_ENV_IDS[2], description: "ChemGymRL distillation bench: boil hexane off a Wurtz product", max_episode_steps: None, constructor: make_distill });
    reg.register(EnvSpec { id: LAB_ENV_IDS[3], description: "Lab manager: send vessels to RxN/ExT/DiT, pay for measurements", max_episode_steps: None, constructor: make_manager });
}
