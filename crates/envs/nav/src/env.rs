//! `gomdp/NauticalNav-v1` (and the earlier `-v0`): the navigation problem behind the
//! [`gomdp_core::Env`] contract.

use gomdp_core::{Action, Env, EnvOptions, EnvRng, EnvSpec, Info, InfoValue, Registry, Space, StepResult};

use crate::chart::wrap;
use crate::config::{CrashCheck, NavConfig};
use crate::error::{Error, Result};
use crate::scenario::Scenario;
use crate::voyage::{NavOutcome, Sea};

/// Registered id of the current version.
pub const NAUTICAL_NAV_ID: &str = "gomdp/NauticalNav-v1";
/// Registered id of version 0: targets and starts reachable under the cell-centre crash check
/// ([`CrashCheck::CellCentre`]), as first released.
pub const NAUTICAL_NAV_V0_ID: &str = "gomdp/NauticalNav-v0";
/// Entries of the observation before the island parameters.
pub const OBS_HEADER: usize = 10;
/// Parameters per island in the observation: A, x0, y0, a, b, c.
pub const OBS_PER_ISLAND: usize = 6;

/// The environment's parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct NauticalNavConfig {
    /// The navigation MDP's constants (thesis or paper preset).
    pub nav: NavConfig,
    /// Seed of the chart (ignored when `new_chart_each_reset`).
    pub chart_seed: u64,
    /// Number of islands N.
    pub islands: usize,
    /// Maximum water current w_max.
    pub w_max: f64,
    /// Draw a new chart and target from the reset seed at every reset (slow: one value function
    /// per reset) instead of keeping the chart of `chart_seed`.
    pub new_chart_each_reset: bool,
}

/// Submarine navigation through a chart of islands with unknown currents (thesis chapter 5).
///
/// ## Description
/// A submarine crosses a periodic 10 x 10 chart of Gaussian islands (eqs. 8.1-8.2) towards a
/// circular target, pushed by a water current W (eqs. 8.3-8.5) that it does not know, and may pay
/// for a GPS fix or a current profile (§5.2). Motion follows d' = M + W(d) (eq. 5.1), integrated
/// by Euler sub-steps each checked for a crash.
///
/// ## Action Space
/// `Discrete(n_moves + 2)`: actions `0..n_moves` are movements, index = speed_index * 16 +
/// heading_index with speeds 0, 0.2, ..., 1 (throttle = speed^2, figure 5.1b) and headings
/// 2 pi k / 16 (96 movements in the thesis preset, 80 in the paper preset); `n_moves` is the GPS
/// and `n_moves + 1` the current profiler. Measurements take no time (P(a) = I).
///
/// ## Observation Space
/// `Box` of 10 + 6 N entries (what the thesis's agent sees: the chart always, the true position
/// after a GPS fix, the current after a profile):
///
/// | Index | Name | Unit | Min | Max |
/// |---|---|---|---|---|
/// | 0, 1 | position at the last GPS fix (or the start) | chart units | 0 | 10 |
/// | 2 | movement actions since that fix | steps | 0 | 25 |
/// | 3, 4 | current at the last profile (or the start) | units/step | -w_max | w_max |
/// | 5 | movement actions since that profile | steps | 0 | 25 |
/// | 6, 7 | target centre | chart units | 0 | 10 |
/// | 8 | target radius | chart units | r | r |
/// | 9 | movement actions taken | steps | 0 | 25 |
/// | 10 + 6 i .. 16 + 6 i | island i: A, x0, y0, a, b, c | - | ranges of [`crate::ChartParams`] | |
///
/// ## Rewards
/// r = r_p + r_f + r_m (§5.3.1): r_p = +1 on ending a movement inside the target, -100 on a crash;
/// r_f = -0.01 ‖M‖ per movement; r_m = -0.45 per GPS fix, -0.1 per profile (paper preset: -0.01).
///
/// ## Starting State
/// A start drawn uniformly in water outside the target whose grid cell reaches the target within
/// 25 moves under the W = 0 value function, with the preset's crash check
/// ([`NavConfig::crash_check`]: the whole cell in v1, the cell centre in v0).
///
/// ## Episode End
/// 1. Termination: a movement ends inside the target (`info["outcome"] = "success"`).
/// 2. Termination: the submarine hits land part-way along a movement (`"crash"`).
/// 3. Truncation: 25 movement actions without either (`"timeout"`, thesis §5.5).
/// 4. Truncation: 75 env steps (the registry's `max_episode_steps`: 25 moves each preceded by at
///    most one reading of each instrument; also `"timeout"`).
///
/// ## Arguments
/// | Option | Default | Purpose |
/// |---|---|---|
/// | `preset` | `"thesis"` | `"thesis"` (96 moves, profiler 0.1) or `"paper"` (80 moves, profiler 0.01) |
/// | `chart_seed` | 0 | seed of the chart |
/// | `islands` | 10 | number of islands N |
/// | `w_max` | 0.3 | maximum current, in [0, 2] |
/// | `new_chart_each_reset` | false | new chart and target from each reset seed |
///
/// ```
/// let mut reg = gomdp_core::Registry::new();
/// gomdp_nav::register(&mut reg);
/// let opts = gomdp_core::EnvOptions::new().with("islands", 4).with("w_max", 0.2);
/// let mut env = reg.make("gomdp/NauticalNav-v1", &opts).unwrap();
/// let (obs, _) = env.reset(Some(1)).unwrap();
/// assert_eq!(obs.len(), 10 + 6 * 4);
/// ```
///
/// ## Vectorized
/// Through [`gomdp_core::VecEnv`]; each environment solves its chart's value function at
/// construction (about 0.3 s).
///
/// ## Version History
/// - v1: the W = 0 value function checks crashes from the whole grid cell
///   ([`CrashCheck::WholeCell`]), so the targets and starts it finds reachable differ near coasts
///   ([#4](https://github.com/gomdp/gomdp/issues/4)); v0 stays registered.
/// - v0: initial release.
pub struct NauticalNav {
    config: NauticalNavConfig,
    scenario: Scenario,
    obs_space: Space,
    act_space: Space,
    rng: EnvRng,
    pos: [f64; 2],
    moves: usize,
    env_steps: usize,
    fix: [f64; 2],
    since_fix: usize,
    profile: [f64; 2],
    since_profile: usize,
    measurement_cost: f64,
    scratch: Vec<[f64; 2]>,
}

impl NauticalNav {
    /// The environment on the chart of (`chart_seed`, `islands`).
    pub fn new(config: NauticalNavConfig) -> Result<Self> {
        config.nav.check()?;
        if !(config.w_max.is_finite() && (0.0..=2.0).contains(&config.w_max)) {
            return Err(Error::Config(format!("w_max must be in [0, 2], got {}", config.w_max)));
        }
        let scenario = Scenario::sample(&config.nav, config.chart_seed, config.islands)?;
        let (obs_space, act_space) = spaces(&config)?;
        Ok(NauticalNav {
            scenario,
            obs_space,
            act_space,
            rng: EnvRng::default(),
            pos: [0.0; 2],
            moves: 0,
            env_steps: 0,
            fix: [0.0; 2],
            since_fix: 0,
            profile: [0.0; 2],
            since_profile: 0,
            measurement_cost: 0.0,
            scratch: Vec::new(),
            config,
        })
    }

    /// The scenario of the current episode (chart, target, value function).
    #[must_use]
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The true position (unwrapped).
    #[must_use]
    pub fn position(&self) -> [f64; 2] {
        self.pos
    }

    fn write_obs(&self, obs: &mut [f32]) {
        let size = self.scenario.chart().size();
        let t = self.scenario.target();
        let header = [
            wrap(self.fix[0], size),
            wrap(self.fix[1], size),
            self.since_fix as f64,
            self.profile[0],
            self.profile[1],
            self.since_profile as f64,
            t.x,
            t.y,
            t.radius,
            self.moves as f64,
        ];
        for (o, v) in obs.iter_mut().zip(header) {
            *o = v as f32;
        }
        for (i, isl) in self.scenario.chart().islands().iter().enumerate() {
            let base = OBS_HEADER + OBS_PER_ISLAND * i;
            for (j, v) in [isl.amplitude, isl.x0, isl.y0, isl.a, isl.b, isl.c].into_iter().enumerate() {
                obs[base + j] = v as f32;
            }
        }
    }
}

impl Env for NauticalNav {
    fn observation_space(&self) -> &Space {
        &self.obs_space
    }

    fn action_space(&self) -> &Space {
        &self.act_space
    }

    fn reset_into(&mut self, seed: Option<u64>, obs: &mut [f32]) -> gomdp_core::Result<Info> {
        self.rng.reseed(seed);
        if self.config.new_chart_each_reset {
            let chart_seed: u64 = rand::RngExt::random(self.rng.rng());
            self.scenario = Scenario::sample(&self.config.nav, chart_seed, self.config.islands)?;
        }
        self.pos = self.scenario.sample_start(self.rng.rng())?;
        self.moves = 0;
        self.env_steps = 0;
        self.fix = self.pos;
        self.since_fix = 0;
        self.profile = Sea::new(&self.scenario, self.config.w_max).current(self.pos, &mut self.scratch);
        self.since_profile = 0;
        self.measurement_cost = 0.0;
        self.write_obs(obs);
        Ok(Info::new().with("start", InfoValue::Vector(self.pos.to_vec())))
    }

    fn step_into(&mut self, action: &Action, obs: &mut [f32]) -> gomdp_core::Result<StepResult> {
        let a = self.act_space.check_discrete(action)?;
        let cfg = &self.config.nav;
        let n_moves = cfg.n_moves();
        let sea = Sea::new(&self.scenario, self.config.w_max);
        self.env_steps += 1;
        let mut reward = 0.0;
        let mut outcome = None;
        if a == n_moves {
            reward -= cfg.gps_cost;
            self.measurement_cost += cfg.gps_cost;
            self.fix = self.pos;
            self.since_fix = 0;
        } else if a == n_moves + 1 {
            reward -= cfg.profiler_cost;
            self.measurement_cost += cfg.profiler_cost;
            self.profile = sea.current(self.pos, &mut self.scratch);
            self.since_profile = 0;
        } else {
            let motion = sea.advance(self.pos, a, &mut self.scratch);
            self.pos = motion.end;
            self.moves += 1;
            self.since_fix += 1;
            self.since_profile += 1;
            reward += cfg.fuel_reward(a);
            if motion.crashed {
                reward += cfg.crash_reward;
                outcome = Some(NavOutcome::Crash);
            } else if self.scenario.in_target(self.pos) {
                reward += cfg.target_reward;
                outcome = Some(NavOutcome::Success);
            }
        }
        let terminated = outcome.is_some();
        let truncated = !terminated && (self.moves >= cfg.max_moves || self.env_steps >= 3 * cfg.max_moves);
        if truncated {
            outcome = Some(NavOutcome::Timeout);
        }
        self.write_obs(obs);
        let mut info = Info::new();
        if let Some(o) = outcome {
            info.insert("outcome", InfoValue::Text(o.label().into()));
            info.insert("moves", InfoValue::Int(self.moves as i64));
            info.insert("measurement_cost", InfoValue::Float(self.measurement_cost));
            info.insert("position", InfoValue::Vector(self.pos.to_vec()));
        }
        Ok(StepResult { reward, terminated, truncated, info })
    }
}

fn spaces(config: &NauticalNavConfig) -> Result<(Space, Space)> {
    let nav = &config.nav;
    let size = nav.chart.size;
    let steps = nav.max_moves as f64;
    let w = config.w_max;
    let r = nav.target_radius;
    let mut low = vec![0.0, 0.0, 0.0, -w, -w, 0.0, 0.0, 0.0, r, 0.0];
    let mut high = vec![size, size, steps, w, w, steps, size, size, r, steps];
    let (amp, width) = (nav.chart.amplitude, nav.chart.inverse_width);
    for _ in 0..config.islands {
        low.extend([amp.0, 0.0, 0.0, width.0, -width.1, width.0]);
        high.extend([amp.1, size, size, width.1, width.1, width.1]);
    }
    let obs = Space::boxed(low, high)?;
    let act = Space::Discrete { n: (nav.n_moves() + 2) as u64 };
    Ok((obs, act))
}

fn construct(options: &EnvOptions) -> gomdp_core::Result<Box<dyn Env>> {
    construct_version(options, NAUTICAL_NAV_ID, CrashCheck::WholeCell)
}

fn construct_v0(options: &EnvOptions) -> gomdp_core::Result<Box<dyn Env>> {
    construct_version(options, NAUTICAL_NAV_V0_ID, CrashCheck::CellCentre)
}

fn construct_version(options: &EnvOptions, id: &str, crash_check: CrashCheck) -> gomdp_core::Result<Box<dyn Env>> {
    options.reject_unknown(id, &["preset", "chart_seed", "islands", "w_max", "new_chart_each_reset"])?;
    let nav = NavConfig { crash_check, ..NavConfig::preset(&options.str_or(id, "preset", "thesis")?)? };
    let islands = options.u64_or(id, "islands", 10)?;
    if islands > 200 {
        return Err(gomdp_core::Error::InvalidOption { env: id.into(), message: format!("`islands` must be at most 200, got {islands}") });
    }
    let config = NauticalNavConfig {
        nav,
        chart_seed: options.u64_or(id, "chart_seed", 0)?,
        islands: islands as usize,
        w_max: options.f64_or(id, "w_max", 0.3)?,
        new_chart_each_reset: options.bool_or(id, "new_chart_each_reset", false)?,
    };
    Ok(Box::new(NauticalNav::new(config)?))
}

/// Registers `gomdp/NauticalNav-v1` and `gomdp/NauticalNav-v0` (max_episode_steps 75 = 25 moves
/// x 3 actions).
pub fn register(reg: &mut Registry) {
    reg.register(EnvSpec {
        id: NAUTICAL_NAV_ID,
        description: "Submarine navigation with unknown currents, GPS and current profiler (thesis ch. 5)",
        max_episode_steps: Some(75),
        constructor: construct,
    });
    reg.register(EnvSpec {
        id: NAUTICAL_NAV_V0_ID,
        description: "NauticalNav-v1 with starts reachable under the cell-centre crash check (thesis ch. 5)",
        max_episode_steps: Some(75),
        constructor: construct_v0,
    });
}
