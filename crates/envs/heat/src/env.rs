//! The two model heat engines on the `Env` contract: the POMDP engine (thesis §4.1) and the MDP
//! engine with work and heat budgets (thesis §4.3.1).

use gomdp_core::{Action, Env, EnvOptions, EnvSpec, Info, InfoValue, Registry, Space, StepResult};

use crate::error::{Error, Result};
use crate::ledger::ThermoLedger;
use crate::physics::{Engine, EngineConfig, Process, Rejection, StepRecord, ThermoState};

/// Id of the POMDP engine.
pub const HEAT_ENGINE_ID: &str = "gomdp/HeatEngine-v0";
/// Id of the MDP engine.
pub const HEAT_ENGINE_MDP_ID: &str = "gomdp/HeatEngineMdp-v0";

/// Default episode length K in steps (authors' code: gym `max_episode_steps = 200`).
pub const THESIS_EPISODE_STEPS: u64 = 200;
/// Default dV in m^3: fine enough that a discretised Carnot cycle reaches η = 0.39999.
pub const THESIS_VOLUME_STEP: f64 = 2e-5;
/// W_0^*, the MDP engine's initial work budget in kJ (authors' code since 2019-08-26).
pub const THESIS_WORK_BUDGET: f64 = 0.3;
/// Q_0^*, the MDP engine's initial heat budget in kJ: five times the heat one ideal full-range
/// Carnot cycle draws, 5 N R T_h ln(V_max (T_c/T_h)^(3/2) / V_min) (authors' code).
pub const THESIS_HEAT_BUDGET: f64 = 0.7824495820293804;

/// Budgets may go this far (kJ) below zero through rounding; they are then set to zero.
const BUDGET_TOLERANCE: f64 = 1e-12;

/// How observations are scaled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObservationScale {
    /// Every component mapped linearly onto [-1, 1] (for learners): V_min -> -1, V_max -> 1;
    /// T_c -> -1, T_h -> 1; W^* = 0 -> -1, W_0^* + η_C Q_0^* -> 1; Q^* = 0 -> -1, Q_0^* -> 1.
    ///
    /// Centred inputs matter: with [0, 1] inputs evolutionary learning (thesis §4.2) reached the
    /// grid optimum for 7 of 10 seeds, with [-1, 1] for 10 of 10 (docs/heat.md).
    Normalized,
    /// Physical values: V in m^3, T in K, W^* and Q^* in kJ.
    Raw,
}

/// Configuration of the POMDP engine [`HeatEngine`].
///
/// | Name | Default | Purpose | Range |
/// |---|---|---|---|
/// | `engine` | [`EngineConfig::thesis`]`(2e-5)` | gas, baths, volumes, dV | see [`EngineConfig`] |
/// | `episode_steps` | 200 | K, steps per episode | >= 1 |
/// | `observation` | `Normalized` | observation scaling | `Normalized`, `Raw` |
#[derive(Debug, Clone, PartialEq)]
pub struct HeatEngineConfig {
    /// The physical engine.
    pub engine: EngineConfig,
    /// Episode length K in steps; the trajectory's score η = max_K η_K is paid at step K.
    pub episode_steps: u64,
    /// Observation scaling.
    pub observation: ObservationScale,
}

/// Configuration of the MDP engine [`HeatEngineMdp`].
///
/// | Name | Default | Purpose | Range |
/// |---|---|---|---|
/// | `engine` | [`EngineConfig::thesis`]`(2e-5)` | gas, baths, volumes, dV | see [`EngineConfig`] |
/// | `episode_steps` | 200 | K, the most steps per episode | >= 1 |
/// | `observation` | `Normalized` | observation scaling | `Normalized`, `Raw` |
/// | `work_budget` | 0.3 kJ | W_0^* | >= 0 |
/// | `heat_budget` | 0.7824495820293804 kJ | Q_0^* | > 0 |
#[derive(Debug, Clone, PartialEq)]
pub struct HeatEngineMdpConfig {
    /// The physical engine.
    pub engine: EngineConfig,
    /// Most steps per episode; the reward W^*_K - W_0^* is paid at the last step.
    pub episode_steps: u64,
    /// Observation scaling.
    pub observation: ObservationScale,
    /// Initial work budget W_0^* in kJ.
    pub work_budget: f64,
    /// Initial heat budget Q_0^* in kJ.
    pub heat_budget: f64,
}

/// The partially observable model heat engine, thesis §4.1.
///
/// ## Description
/// A monatomic ideal gas between a hot bath at T_h = 500 K and a cold bath at T_c = 300 K, driven
/// by the eight reversible processes of thesis Table 4.1 with a fixed volume step dV (figure 4.1).
/// The agent sees only (V, T); the score of a trajectory is its thermal efficiency
/// η = max_K η_K, eqs. (4.1)-(4.2). Adiabatic steps that would leave [T_c, T_h] are rejected and
/// leave the state unchanged; the volume stays within [V_min, V_max].
///
/// ## Action Space
/// `Discrete(8)`: 0 adiabatic compression, 1 adiabatic expansion, 2 isothermal compression at
/// T_h, 3 isothermal expansion at T_h, 4 isothermal compression at T_c, 5 isothermal expansion at
/// T_c, 6 isochoric heating to T_h, 7 isochoric cooling to T_c (see [`Process`]).
///
/// ## Observation Space
/// | Index | Name | Unit | Min | Max |
/// |---|---|---|---|---|
/// | 0 | volume V | m^3 (raw) or 1 (normalized) | V_min = 2e-4 or -1 | V_max = 1e-3 or 1 |
/// | 1 | temperature T | K (raw) or 1 (normalized) | T_c = 300 or -1 | T_h = 500 or 1 |
///
/// ## Rewards
/// 0 on every step but the last; at step K the reward is the trajectory's score
/// η = max_K η_K with η_K = Σ ΔW / Σ ΔQ_in (eq. 4.2), or -1 when no heat was drawn from the hot
/// bath (authors' convention); scores below -1 are reported as -1. The episodic return is
/// therefore the score that evolutionary learning ranks by (thesis §4.2).
///
/// ## Starting State
/// (V_max, T_c) = (1 L, 300 K), deterministic; the engine has no randomness.
///
/// ## Episode End
/// 1. Termination: after K = `episode_steps` steps (default 200).
///
/// ## Arguments
/// See [`HeatEngineConfig`]. Registry options: `dv` (m^3), `episode_steps`, `observation`
/// (`"normalized"` or `"raw"`), `hot_temp`, `cold_temp` (K), `min_volume`, `max_volume` (m^3).
/// ```
/// let mut reg = gomdp_core::Registry::new();
/// gomdp_heat::register(&mut reg);
/// let opts = gomdp_core::EnvOptions::new().with("dv", 2e-4);
/// let mut env = reg.make("gomdp/HeatEngine-v0", &opts).unwrap();
/// let (obs, _) = env.reset(Some(0)).unwrap();
/// assert_eq!(obs, vec![1.0, -1.0]);
/// ```
///
/// ## Vectorized
/// No native batched form; use `gomdp_core::VecEnv` (the engine is deterministic, so seeds do
/// not matter).
///
/// ## Version History
/// - v0: initial release.
///
/// Deviation: the horizon K lives in the environment, not in the registry's time limit, because
/// the reward is paid at step K; the end is a termination (a finite-horizon problem, thesis
/// §2.1.1), so there is nothing to bootstrap.
#[derive(Debug, Clone)]
pub struct HeatEngine {
    core: Core,
}

/// The fully observable model heat engine with work and heat budgets, thesis §4.3.1.
///
/// ## Description
/// The engine of [`HeatEngine`] with a work budget W^*_t = W_0^* + Σ ΔW and a heat budget
/// Q^*_t = Q_0^* - Σ ΔQ_in. A process that would make either budget negative is not performed
/// (the state is unchanged, time advances). An extra no-op action ends the episode.
///
/// ## Action Space
/// `Discrete(9)`: the eight processes of [`HeatEngine`], then 8 = end the episode (no-op).
///
/// ## Observation Space
/// | Index | Name | Unit | Min | Max |
/// |---|---|---|---|---|
/// | 0 | volume V | m^3 (raw) or 1 (normalized) | 2e-4 or -1 | 1e-3 or 1 |
/// | 1 | temperature T | K (raw) or 1 (normalized) | 300 or -1 | 500 or 1 |
/// | 2 | work budget W^* | kJ (raw) or 1 (normalized) | 0 or -1 | W_0^* + η_C Q_0^* or 1 |
/// | 3 | heat budget Q^* | kJ (raw) or 1 (normalized) | 0 or -1 | Q_0^* or 1 |
///
/// W^* never exceeds W_0^* + η_C Q_0^* because no trajectory from (V_max, T_c) beats the Carnot
/// efficiency η_C = 1 - T_c/T_h (thesis Appendix 8.3).
///
/// ## Rewards
/// 0 before the end; at the last step ΔW = W^*_K - W_0^* in kJ (thesis §4.3.1). Its ceiling is
/// η_C Q_0^* = 0.312980 kJ.
///
/// ## Starting State
/// (V_max, T_c, W_0^*, Q_0^*) = (1 L, 300 K, 0.3 kJ, 0.78245 kJ), deterministic.
///
/// ## Episode End
/// 1. Termination: the agent chose the no-op (action 8).
/// 2. Termination: K = `episode_steps` steps were taken (default 200).
///
/// ## Arguments
/// See [`HeatEngineMdpConfig`]. Registry options: those of [`HeatEngine`] plus `work_budget` and
/// `heat_budget` (kJ).
/// ```
/// let mut reg = gomdp_core::Registry::new();
/// gomdp_heat::register(&mut reg);
/// let mut env = reg.make("gomdp/HeatEngineMdp-v0", &gomdp_core::EnvOptions::new()).unwrap();
/// env.reset(Some(0)).unwrap();
/// let (_, reward, terminated, _, _) = env.step(&gomdp_core::Action::Discrete(8)).unwrap();
/// assert_eq!((reward, terminated), (0.0, true));
/// ```
///
/// ## Vectorized
/// No native batched form; use `gomdp_core::VecEnv`.
///
/// ## Version History
/// - v0: initial release.
///
/// Deviation: as for [`HeatEngine`], the horizon K lives in the environment.
#[derive(Debug, Clone)]
pub struct HeatEngineMdp {
    core: Core,
    work_budget_0: f64,
    heat_budget_0: f64,
    work_budget: f64,
    heat_budget: f64,
}

/// State shared by both engines.
#[derive(Debug, Clone)]
struct Core {
    engine: Engine,
    state: ThermoState,
    volume_index: usize,
    steps: u64,
    episode_steps: u64,
    ledger: ThermoLedger,
    observation: ObservationScale,
    obs_space: Space,
    act_space: Space,
}

impl ObservationScale {
    /// Parses `"normalized"` or `"raw"`.
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "normalized" => Ok(ObservationScale::Normalized),
            "raw" => Ok(ObservationScale::Raw),
            other => Err(Error::UnknownName {
                what: "observation scale",
                name: other.to_owned(),
                expected: "normalized, raw",
            }),
        }
    }
}

impl HeatEngineConfig {
    /// The thesis's POMDP engine with dV = `volume_step` m^3, K = 200, normalized observations.
    #[must_use]
    pub fn thesis(volume_step: f64) -> Self {
        HeatEngineConfig {
            engine: EngineConfig::thesis(volume_step),
            episode_steps: THESIS_EPISODE_STEPS,
            observation: ObservationScale::Normalized,
        }
    }
}

impl HeatEngineMdpConfig {
    /// The thesis's MDP engine with dV = `volume_step` m^3, K = 200, W_0^* = 0.3 kJ and
    /// Q_0^* = 0.78245 kJ, normalized observations.
    #[must_use]
    pub fn thesis(volume_step: f64) -> Self {
        HeatEngineMdpConfig {
            engine: EngineConfig::thesis(volume_step),
            episode_steps: THESIS_EPISODE_STEPS,
            observation: ObservationScale::Normalized,
            work_budget: THESIS_WORK_BUDGET,
            heat_budget: THESIS_HEAT_BUDGET,
        }
    }
}

impl HeatEngine {
    /// Builds the engine, validating `config`.
    pub fn new(config: &HeatEngineConfig) -> Result<Self> {
        let engine = config.engine.check()?;
        let obs_space = match config.observation {
            ObservationScale::Normalized => Space::uniform_box(2, -1.0, 1.0)?,
            ObservationScale::Raw => Space::boxed(
                vec![engine.min_volume(), engine.cold_temp()],
                vec![engine.max_volume(), engine.hot_temp()],
            )?,
        };
        let core = Core::new(
            engine,
            config.episode_steps,
            config.observation,
            obs_space,
            8,
        )?;
        Ok(HeatEngine { core })
    }

    // `engine`, `state` and `ledger` repeat on `HeatEngineMdp` on purpose: both are public types,
    // and one-line delegations to `Core` read better than a macro that hides which methods exist.

    /// The physics.
    #[must_use]
    pub fn engine(&self) -> &Engine {
        &self.core.engine
    }

    /// The raw state (V in m^3, T in K).
    #[must_use]
    pub fn state(&self) -> ThermoState {
        self.core.state
    }

    /// Every step of the current episode.
    #[must_use]
    pub fn ledger(&self) -> &ThermoLedger {
        &self.core.ledger
    }

    /// The score so far: max_K η_K, or -1 before any heat was drawn (floored at -1).
    #[must_use]
    pub fn score(&self) -> f64 {
        self.core
            .ledger
            .best_efficiency()
            .map_or(-1.0, |(eta, _)| eta.max(-1.0))
    }

    fn write_obs(&self, obs: &mut [f32]) {
        self.core.write_state(obs);
    }
}

impl Env for HeatEngine {
    fn observation_space(&self) -> &Space {
        &self.core.obs_space
    }

    fn action_space(&self) -> &Space {
        &self.core.act_space
    }

    fn reset_into(&mut self, _seed: Option<u64>, obs: &mut [f32]) -> gomdp_core::Result<Info> {
        self.core.reset();
        self.write_obs(obs);
        Ok(Info::new())
    }

    fn step_into(&mut self, action: &Action, obs: &mut [f32]) -> gomdp_core::Result<StepResult> {
        let index = self.core.act_space.check_discrete(action)?;
        let process =
            Process::from_index(index).ok_or_else(|| gomdp_core::Error::ActionOutOfSpace {
                action: format!("{action:?}"),
                space: self.core.act_space.to_string(),
            })?;
        let (record, volume_index) = self.core.propose(process);
        self.core.commit(record, volume_index);
        self.write_obs(obs);
        if !self.core.horizon_reached() {
            return Ok(running_step());
        }
        let score = self.score();
        let ledger = &self.core.ledger;
        let info = Info::new()
            .with("efficiency", InfoValue::Float(score))
            .with(
                "efficiency_step",
                InfoValue::Int(ledger.best_efficiency().map_or(0, |(_, k)| k as i64)),
            )
            .with("work", InfoValue::Float(ledger.total_work()))
            .with("heat_in", InfoValue::Float(ledger.total_heat_in()))
            .with("outcome", InfoValue::Text(outcome(score).to_owned()));
        Ok(final_step(score, info))
    }
}

impl HeatEngineMdp {
    /// Builds the engine, validating `config`.
    pub fn new(config: &HeatEngineMdpConfig) -> Result<Self> {
        let engine = config.engine.check()?;
        if !(config.work_budget.is_finite() && config.work_budget >= 0.0) {
            return Err(Error::InvalidConfig {
                name: "work_budget",
                value: config.work_budget,
            });
        }
        if !(config.heat_budget.is_finite() && config.heat_budget > 0.0) {
            return Err(Error::InvalidConfig {
                name: "heat_budget",
                value: config.heat_budget,
            });
        }
        let work_max = config.work_budget + carnot_bound(&engine) * config.heat_budget;
        let obs_space = match config.observation {
            ObservationScale::Normalized => Space::uniform_box(4, -1.0, 1.0)?,
            ObservationScale::Raw => Space::boxed(
                vec![engine.min_volume(), engine.cold_temp(), 0.0, 0.0],
                vec![
                    engine.max_volume(),
                    engine.hot_temp(),
                    work_max,
                    config.heat_budget,
                ],
            )?,
        };
        let core = Core::new(
            engine,
            config.episode_steps,
            config.observation,
            obs_space,
            9,
        )?;
        Ok(HeatEngineMdp {
            core,
            work_budget_0: config.work_budget,
            heat_budget_0: config.heat_budget,
            work_budget: config.work_budget,
            heat_budget: config.heat_budget,
        })
    }

    /// The physics.
    #[must_use]
    pub fn engine(&self) -> &Engine {
        &self.core.engine
    }

    /// The raw state (V in m^3, T in K).
    #[must_use]
    pub fn state(&self) -> ThermoState {
        self.core.state
    }

    /// Every step of the current episode (rejected steps included, with zero W and Q).
    #[must_use]
    pub fn ledger(&self) -> &ThermoLedger {
        &self.core.ledger
    }

    /// (W^*, Q^*) in kJ.
    #[must_use]
    pub fn budgets(&self) -> (f64, f64) {
        (self.work_budget, self.heat_budget)
    }

    /// ΔW = W^* - W_0^* in kJ so far.
    #[must_use]
    pub fn net_work(&self) -> f64 {
        self.work_budget - self.work_budget_0
    }

    /// ΔQ = Q_0^* - Q^* in kJ so far.
    #[must_use]
    pub fn heat_used(&self) -> f64 {
        self.heat_budget_0 - self.heat_budget
    }

    fn write_obs(&self, obs: &mut [f32]) {
        self.core.write_state(obs);
        match self.core.observation {
            ObservationScale::Normalized => {
                let work_max =
                    self.work_budget_0 + carnot_bound(&self.core.engine) * self.heat_budget_0;
                obs[2] = (2.0 * (self.work_budget / work_max).min(1.0) - 1.0) as f32;
                obs[3] = (2.0 * self.heat_budget / self.heat_budget_0 - 1.0) as f32;
            }
            ObservationScale::Raw => {
                obs[2] = self.work_budget as f32;
                obs[3] = self.heat_budget as f32;
            }
        }
    }

    fn end_info(&self) -> Info {
        let work = self.net_work();
        let heat = self.heat_used();
        let eta = if heat > 0.0 { work / heat } else { 0.0 };
        Info::new()
            .with("work", InfoValue::Float(work))
            .with("heat_in", InfoValue::Float(heat))
            .with("efficiency", InfoValue::Float(eta))
            .with("outcome", InfoValue::Text(outcome(work).to_owned()))
    }
}

impl Env for HeatEngineMdp {
    fn observation_space(&self) -> &Space {
        &self.core.obs_space
    }

    fn action_space(&self) -> &Space {
        &self.core.act_space
    }

    fn reset_into(&mut self, _seed: Option<u64>, obs: &mut [f32]) -> gomdp_core::Result<Info> {
        self.core.reset();
        self.work_budget = self.work_budget_0;
        self.heat_budget = self.heat_budget_0;
        self.write_obs(obs);
        Ok(Info::new())
    }

    fn step_into(&mut self, action: &Action, obs: &mut [f32]) -> gomdp_core::Result<StepResult> {
        let index = self.core.act_space.check_discrete(action)?;
        let ended_by_agent = index == 8;
        match Process::from_index(index) {
            None => {
                let record = self.core.engine.no_op(self.core.state);
                let volume_index = self.core.volume_index;
                self.core.commit(record, volume_index);
            }
            Some(process) => {
                let (mut record, mut volume_index) = self.core.propose(process);
                // Thesis §4.3.1: W*_{t-1} >= -ΔW and Q*_{t-1} >= ΔQ_in, else not performed.
                let work_after = self.work_budget + record.work;
                let heat_after = self.heat_budget - record.heat_in;
                let rejection = if work_after < -BUDGET_TOLERANCE {
                    Some(Rejection::WorkBudget)
                } else if heat_after < -BUDGET_TOLERANCE {
                    Some(Rejection::HeatBudget)
                } else {
                    None
                };
                if let Some(rejection) = rejection {
                    record = StepRecord {
                        after: record.before,
                        isochoric_temperature: record.before.temperature,
                        work: 0.0,
                        heat: 0.0,
                        heat_in: 0.0,
                        rejection: Some(rejection),
                        ..record
                    };
                    volume_index = self.core.volume_index;
                } else {
                    self.work_budget = work_after.max(0.0);
                    self.heat_budget = heat_after.max(0.0);
                }
                self.core.commit(record, volume_index);
            }
        }
        self.write_obs(obs);
        if !ended_by_agent && !self.core.horizon_reached() {
            return Ok(running_step());
        }
        Ok(final_step(self.net_work(), self.end_info()))
    }
}

impl Core {
    fn new(
        engine: Engine,
        episode_steps: u64,
        observation: ObservationScale,
        obs_space: Space,
        n_actions: u64,
    ) -> Result<Self> {
        if episode_steps == 0 {
            return Err(Error::InvalidConfig {
                name: "episode_steps",
                value: 0.0,
            });
        }
        let state = engine.initial_state();
        Ok(Core {
            engine,
            state,
            volume_index: 0,
            steps: 0,
            episode_steps,
            ledger: ThermoLedger::with_capacity(episode_steps.min(1 << 16) as usize),
            observation,
            obs_space,
            act_space: Space::Discrete { n: n_actions },
        })
    }

    fn reset(&mut self) {
        self.state = self.engine.initial_state();
        self.volume_index = 0;
        self.steps = 0;
        self.ledger.clear();
    }

    /// What `process` would do from the current state, on the dV grid.
    fn propose(&self, process: Process) -> (StepRecord, usize) {
        let volume_index = if process.is_compression() {
            (self.volume_index + 1).min(self.engine.n_volume_steps())
        } else if process.is_expansion() {
            self.volume_index.saturating_sub(1)
        } else {
            self.volume_index
        };
        let record = self
            .engine
            .apply(self.state, process, self.engine.grid_volume(volume_index));
        let volume_index = if record.rejection.is_some() {
            self.volume_index
        } else {
            volume_index
        };
        (record, volume_index)
    }

    fn commit(&mut self, record: StepRecord, volume_index: usize) {
        self.state = record.after;
        self.volume_index = volume_index;
        self.steps += 1;
        self.ledger.push(record);
    }

    /// Whether the K = `episode_steps` steps of the episode are taken.
    fn horizon_reached(&self) -> bool {
        self.steps >= self.episode_steps
    }

    fn write_state(&self, obs: &mut [f32]) {
        let e = &self.engine;
        match self.observation {
            ObservationScale::Normalized => {
                obs[0] = (2.0 * (self.state.volume - e.min_volume())
                    / (e.max_volume() - e.min_volume())
                    - 1.0) as f32;
                obs[1] = (2.0 * (self.state.temperature - e.cold_temp())
                    / (e.hot_temp() - e.cold_temp())
                    - 1.0) as f32;
            }
            ObservationScale::Raw => {
                obs[0] = self.state.volume as f32;
                obs[1] = self.state.temperature as f32;
            }
        }
    }
}

/// η_C = 1 - T_c/T_h, thesis eq. (4.3).
fn carnot_bound(engine: &Engine) -> f64 {
    1.0 - engine.cold_temp() / engine.hot_temp()
}

/// A step before the episode's end: both engines pay their reward only at the end.
fn running_step() -> StepResult {
    StepResult {
        reward: 0.0,
        terminated: false,
        truncated: false,
        info: Info::new(),
    }
}

/// The last step of an episode: a termination (the horizon K is part of the problem, so there is
/// nothing to bootstrap) paying the episode's `reward`.
fn final_step(reward: f64, info: Info) -> StepResult {
    StepResult {
        reward,
        terminated: true,
        truncated: false,
        info,
    }
}

fn outcome(score: f64) -> &'static str {
    if score > 0.0 { "success" } else { "failure" }
}

/// Registers `gomdp/HeatEngine-v0` and `gomdp/HeatEngineMdp-v0`.
pub fn register(reg: &mut Registry) {
    reg.register(EnvSpec {
        id: HEAT_ENGINE_ID,
        description: "model heat engine, POMDP: observe (V, T), score = thermal efficiency (thesis §4.1)",
        max_episode_steps: None,
        constructor: make_pomdp,
    });
    reg.register(EnvSpec {
        id: HEAT_ENGINE_MDP_ID,
        description: "model heat engine, MDP: work and heat budgets, reward = net work (thesis §4.3.1)",
        max_episode_steps: None,
        constructor: make_mdp,
    });
}

const ENGINE_OPTIONS: [&str; 7] = [
    "dv",
    "episode_steps",
    "observation",
    "hot_temp",
    "cold_temp",
    "min_volume",
    "max_volume",
];

fn engine_from_options(
    id: &str,
    opts: &EnvOptions,
) -> gomdp_core::Result<(EngineConfig, u64, ObservationScale)> {
    let base = EngineConfig::thesis(THESIS_VOLUME_STEP);
    let engine = EngineConfig {
        hot_temp: opts.f64_or(id, "hot_temp", base.hot_temp)?,
        cold_temp: opts.f64_or(id, "cold_temp", base.cold_temp)?,
        min_volume: opts.f64_or(id, "min_volume", base.min_volume)?,
        max_volume: opts.f64_or(id, "max_volume", base.max_volume)?,
        moles: base.moles,
        volume_step: opts.f64_or(id, "dv", base.volume_step)?,
    };
    let steps = opts.u64_or(id, "episode_steps", THESIS_EPISODE_STEPS)?;
    let scale =
        ObservationScale::parse(&opts.str_or(id, "observation", "normalized")?).map_err(|e| {
            gomdp_core::Error::InvalidOption {
                env: id.to_owned(),
                message: e.to_string(),
            }
        })?;
    Ok((engine, steps, scale))
}

fn make_pomdp(opts: &EnvOptions) -> gomdp_core::Result<Box<dyn Env>> {
    opts.reject_unknown(HEAT_ENGINE_ID, &ENGINE_OPTIONS)?;
    let (engine, episode_steps, observation) = engine_from_options(HEAT_ENGINE_ID, opts)?;
    Ok(Box::new(HeatEngine::new(&HeatEngineConfig {
        engine,
        episode_steps,
        observation,
    })?))
}

fn make_mdp(opts: &EnvOptions) -> gomdp_core::Result<Box<dyn Env>> {
    let mut known = ENGINE_OPTIONS.to_vec();
    known.extend(["work_budget", "heat_budget"]);
    opts.reject_unknown(HEAT_ENGINE_MDP_ID, &known)?;
    let (engine, episode_steps, observation) = engine_from_options(HEAT_ENGINE_MDP_ID, opts)?;
    let config = HeatEngineMdpConfig {
        engine,
        episode_steps,
        observation,
        work_budget: opts.f64_or(HEAT_ENGINE_MDP_ID, "work_budget", THESIS_WORK_BUDGET)?,
        heat_budget: opts.f64_or(HEAT_ENGINE_MDP_ID, "heat_budget", THESIS_HEAT_BUDGET)?,
    };
    Ok(Box::new(HeatEngineMdp::new(&config)?))
}
