//! The learning-run runner of the thesis's deep RL experiments (chapters 4 and 6).
//!
//! One run is a [`RunSpec`]: (environment id, algorithm, preset, seed, steps, environments,
//! steps per environment between updates). [`run_one`] trains it into its own directory,
//! `<root>/<key>/`, which holds the trainer's `curve.csv`, `config.json` and checkpoint, and last of
//! all `record.json`, a [`RunRecord`] with the learning curve and the evaluations of the trained
//! deterministic policy. The record is written atomically (temporary file and rename), so a run
//! killed part way leaves no record, and [`read_record`] accepts a record only when it parses and
//! its spec equals the one asked for: a half-written or stale run is never read as complete.
//!
//! A list of runs is split across processes or machines by [`ShardSelection`] (run `i` belongs to
//! shard `i mod K`), like `gomdp nav sweep`; [`run_specs`] with `resume` skips finished runs, so
//! the shards' union, merged in one directory, equals the unsharded run.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use gomdp_agents::{OffPolicyPolicy, Policy, Preset, RunOptions, checkpoint_path};
use gomdp_core::{Action, AutoresetMode, EnvOptions, InfoValue, VecEnv};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::report::save;

/// Version of [`RunRecord`]'s layout; a record of another version is rerun.
pub const RECORD_VERSION: u32 = 1;

/// The algorithms of the thesis's experiments.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Algo {
    /// PPO (thesis §4.3.2).
    Ppo,
    /// PPO with more environments in parallel (thesis §6.6.2, which gives no count; `num_envs` sets it).
    PpoXl,
    /// Advantage actor-critic.
    A2c,
    /// Deep Q-network.
    Dqn,
    /// Soft actor-critic.
    Sac,
    /// Twin delayed DDPG.
    Td3,
}

impl Algo {
    /// The name used in file names and reports.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Algo::Ppo => "PPO",
            Algo::PpoXl => "PPO-XL",
            Algo::A2c => "A2C",
            Algo::Dqn => "DQN",
            Algo::Sac => "SAC",
            Algo::Td3 => "TD3",
        }
    }

    /// Whether gomdp-agents has this algorithm yet; runs of the others are reported as not run.
    #[must_use]
    pub fn available(self) -> bool {
        true
    }

    /// Whether it learns off-policy from a replay buffer (DQN, SAC, TD3).
    #[must_use]
    pub fn off_policy(self) -> bool {
        matches!(self, Algo::Dqn | Algo::Sac | Algo::Td3)
    }

    /// Why a run of this algorithm cannot be made, if it cannot.
    #[must_use]
    pub fn unavailable_reason(self) -> Option<String> {
        (!self.available()).then(|| format!("{} is not yet in gomdp-agents on this branch", self.name()))
    }

    /// A stable colour per algorithm for every plot.
    #[must_use]
    pub fn color(self) -> usize {
        match self {
            Algo::Ppo => 0,
            Algo::PpoXl => 5,
            Algo::A2c => 1,
            Algo::Dqn => 2,
            Algo::Sac => 3,
            Algo::Td3 => 4,
        }
    }
}

/// One learning run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSpec {
    /// Registered environment id.
    pub env_id: String,
    /// Registry options (a JSON object; `null` for none).
    pub env_options: serde_json::Value,
    /// The algorithm.
    pub algo: Algo,
    /// Whose defaults the algorithm starts from.
    pub preset: Preset,
    /// Seed of the run (environments, initialisation, sampling).
    pub seed: u64,
    /// Environment steps, all environments together.
    pub steps: u64,
    /// Environments in parallel.
    pub num_envs: usize,
    /// Steps per environment between updates (SB3 `n_steps`).
    pub num_steps: usize,
    /// Hidden layer widths of the policy and value networks.
    pub hidden: Vec<usize>,
    /// Reset seeds of the evaluation episodes of the deterministic policy.
    pub eval_seeds: Vec<u64>,
    /// Evaluate every this many updates as well as at the end (none: only at the end).
    pub eval_every: Option<u64>,
}

/// One evaluation episode of the deterministic policy.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvalEpisode {
    /// Reset seed.
    pub seed: u64,
    /// The reset info's `target`, when the environment names one.
    pub target: Option<String>,
    /// The reset info's `salt`, when the environment reports it.
    pub salt: Option<bool>,
    /// Undiscounted return.
    pub episodic_return: f64,
    /// The actions taken, each flattened to numbers (a discrete action is its index).
    pub actions: Vec<Vec<f32>>,
    /// The numeric entries of the last step's info (e.g. the heat engine's work and heat).
    pub final_info: BTreeMap<String, f64>,
}

/// The evaluation after some number of environment steps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvalPoint {
    /// Environment steps trained so far.
    pub global_step: u64,
    /// The episodes.
    pub episodes: Vec<EvalEpisode>,
}

impl EvalPoint {
    /// Mean return of the episodes.
    #[must_use]
    pub fn mean_return(&self) -> f64 {
        self.episodes.iter().map(|e| e.episodic_return).sum::<f64>() / self.episodes.len().max(1) as f64
    }
}

/// One row of the learning curve: the mean return of the training episodes that ended in an
/// update's rollout.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CurvePoint {
    /// Environment steps after the rollout.
    pub global_step: u64,
    /// Mean episodic return of the episodes that ended in it (none ended: `None`).
    pub episodic_return: Option<f64>,
    /// How many ended.
    pub n_episodes: usize,
}

/// A finished run as stored in `<root>/<key>/record.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// [`RECORD_VERSION`].
    pub format_version: u32,
    /// What was run.
    pub spec: RunSpec,
    /// Environment steps taken.
    pub global_step: u64,
    /// Wall-clock seconds of training and evaluation.
    pub wall_s: f64,
    /// The learning curve, one point per update.
    pub curve: Vec<CurvePoint>,
    /// Evaluations of the deterministic policy, in step order; the last is the final one.
    pub evals: Vec<EvalPoint>,
}

impl RunRecord {
    /// The final evaluation.
    #[must_use]
    pub fn final_eval(&self) -> Option<&EvalPoint> {
        self.evals.last()
    }
}

impl RunSpec {
    /// The run's directory name: environment, algorithm and seed, filesystem-safe.
    #[must_use]
    pub fn key(&self) -> String {
        let env: String = self.env_id.strip_prefix("gomdp/").unwrap_or(&self.env_id).chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' { c } else { '_' }).collect();
        format!("{env}__{}__seed{}", self.algo.name(), self.seed)
    }

    /// Checks the spec before any work.
    pub fn check(&self) -> Result<()> {
        if let Some(reason) = self.algo.unavailable_reason() {
            return Err(Error::Config(reason));
        }
        if self.num_envs == 0 || self.num_steps == 0 || self.steps == 0 {
            return Err(Error::Config(format!(
                "run {}: num_envs ({}), num_steps ({}) and steps ({}) must be at least 1",
                self.key(),
                self.num_envs,
                self.num_steps,
                self.steps
            )));
        }
        if self.eval_every == Some(0) {
            return Err(Error::Config(format!("run {}: eval_every must be at least 1", self.key())));
        }
        if self.eval_every.is_some() && self.algo.off_policy() {
            return Err(Error::Config(format!("run {}: periodic evaluation is for PPO and A2C runs; {} is evaluated at the end", self.key(), self.algo.name())));
        }
        if self.hidden.is_empty() || self.hidden.contains(&0) {
            return Err(Error::Config(format!("run {}: hidden widths {:?} must be non-empty and positive", self.key(), self.hidden)));
        }
        Ok(())
    }

    fn options(&self) -> Result<EnvOptions> {
        match &self.env_options {
            serde_json::Value::Null => Ok(EnvOptions::new()),
            v => Ok(EnvOptions::from_json(v.clone())?),
        }
    }

    /// Updates (rollouts) the run makes.
    #[must_use]
    pub fn n_updates(&self) -> u64 {
        self.steps.div_ceil((self.num_steps * self.num_envs) as u64)
    }
}

/// Which runs of a list a process makes: those whose index is `index` modulo `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ShardSelection {
    /// This worker's residue.
    pub index: usize,
    /// Number of workers.
    pub count: usize,
}

impl ShardSelection {
    /// Every run.
    #[must_use]
    pub fn all() -> Self {
        ShardSelection { index: 0, count: 1 }
    }

    /// Shard `index` of `count`, checked.
    pub fn new(index: usize, count: usize) -> Result<Self> {
        if count == 0 {
            return Err(Error::Config("shard count must be at least 1, got 0".into()));
        }
        if index >= count {
            return Err(Error::Config(format!("shard index {index} is not in 0..{count}")));
        }
        Ok(ShardSelection { index, count })
    }

    /// Whether run `i` belongs to this shard.
    #[must_use]
    pub fn contains(&self, i: usize) -> bool {
        i % self.count == self.index
    }
}

/// The record file of a run under `root`.
#[must_use]
pub fn record_path(root: &Path, spec: &RunSpec) -> PathBuf {
    root.join(spec.key()).join("record.json")
}

/// The finished record of `spec` under `root`, if there is one: it must parse, have this format
/// version and the same spec. Anything else (missing, half written, another spec) is `None`.
#[must_use]
pub fn read_record(root: &Path, spec: &RunSpec) -> Option<RunRecord> {
    let bytes = std::fs::read(record_path(root, spec)).ok()?;
    let record: RunRecord = serde_json::from_slice(&bytes).ok()?;
    (record.format_version == RECORD_VERSION && record.spec == *spec).then_some(record)
}

fn make_envs(spec: &RunSpec) -> Result<VecEnv> {
    let registry = crate::registry();
    let options = spec.options()?;
    let envs = (0..spec.num_envs).map(|_| registry.make(&spec.env_id, &options)).collect::<gomdp_core::Result<Vec<_>>>()?;
    Ok(VecEnv::new(envs, AutoresetMode::SameStep)?)
}

/// Plays the deterministic policy in `dir`'s checkpoint for each of `spec.eval_seeds`.
pub fn evaluate(spec: &RunSpec, dir: &Path, global_step: u64) -> Result<EvalPoint> {
    let path = checkpoint_path(dir);
    let mut actor = if spec.algo.off_policy() { Actor::OffPolicy(Box::new(OffPolicyPolicy::load(&path)?)) } else { Actor::OnPolicy(Box::new(Policy::load(&path)?)) };
    let registry = crate::registry();
    let options = spec.options()?;
    let mut env = registry.make(&spec.env_id, &options)?;
    let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
    let mut episodes = Vec::with_capacity(spec.eval_seeds.len());
    for &seed in &spec.eval_seeds {
        let (mut obs, info) = env.reset(Some(seed))?;
        let target = match info.get("target") {
            Some(InfoValue::Text(t)) => Some(t.clone()),
            _ => None,
        };
        let salt = match info.get("salt") {
            Some(InfoValue::Bool(b)) => Some(*b),
            _ => None,
        };
        let (mut total, mut actions, mut final_info) = (0.0, Vec::new(), BTreeMap::new());
        // Every registered environment ends its episodes; the cap guards against one that does not.
        for _ in 0..1_000_000 {
            let action = match &mut actor {
                Actor::OnPolicy(p) => p.act(&obs, true, &mut rng)?,
                Actor::OffPolicy(p) => p.act(&obs)?,
            };
            actions.push(flatten(&action));
            let (next, reward, terminated, truncated, info) = env.step(&action)?;
            total += reward;
            obs = next;
            if terminated || truncated {
                final_info = info.iter().filter_map(|(k, v)| info_number(v).map(|x| (k.to_owned(), x))).collect();
                break;
            }
        }
        episodes.push(EvalEpisode { seed, target, salt, episodic_return: total, actions, final_info });
    }
    Ok(EvalPoint { global_step, episodes })
}

/// A trained policy of either family.
enum Actor {
    OnPolicy(Box<Policy>),
    OffPolicy(Box<OffPolicyPolicy>),
}

fn info_number(v: &InfoValue) -> Option<f64> {
    match v {
        InfoValue::Float(x) => Some(*x),
        InfoValue::Int(i) => Some(*i as f64),
        _ => None,
    }
}

/// An action as numbers.
#[must_use]
pub fn flatten(action: &Action) -> Vec<f32> {
    match action {
        Action::Discrete(a) => vec![*a as f32],
        Action::MultiDiscrete(v) => v.iter().map(|&a| a as f32).collect(),
        Action::Continuous(v) => v.clone(),
    }
}

/// Trains `spec` into `root/<key>/` (cleared first) and writes its record last, atomically.
/// `progress(done, total)` is called after each update.
pub fn run_one(spec: &RunSpec, root: &Path, progress: &mut dyn FnMut(u64, u64)) -> Result<RunRecord> {
    spec.check()?;
    let dir = root.join(spec.key());
    if dir.exists() {
        std::fs::remove_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
    }
    std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
    let started = std::time::Instant::now();
    let n_updates = spec.n_updates();
    let mut curve = Vec::new();
    let mut evals = Vec::new();
    let mut global_step = 0;
    // Segments of `eval_every` updates, each resumed from the last one's checkpoint.
    let every = spec.eval_every.unwrap_or(n_updates).min(n_updates);
    let mut done = 0;
    while done < n_updates {
        let stop = (done + every).min(n_updates);
        let options = RunOptions {
            out_dir: Some(dir.clone()),
            checkpoint_every: (spec.eval_every.is_some()).then_some(every),
            resume: done > 0,
            stop_after: (stop < n_updates).then_some(stop),
        };
        let mut on_log = |point: CurvePoint| {
            curve.push(point);
            progress(point.global_step, spec.steps);
        };
        let envs = make_envs(spec)?;
        let outcome = train(spec, envs, &options, &mut on_log)?;
        global_step = outcome;
        done = stop;
        evals.push(evaluate(spec, &dir, global_step)?);
    }
    let record = RunRecord { format_version: RECORD_VERSION, spec: spec.clone(), global_step, wall_s: started.elapsed().as_secs_f64(), curve, evals };
    let path = dir.join("record.json");
    let json = serde_json::to_vec(&record).map_err(|e| Error::Json { path: path.clone(), source: e })?;
    save(&path, &json)?;
    Ok(record)
}

/// Dispatches one training segment to the algorithm; returns the global step reached.
///
/// Off-policy runs keep their preset's replay settings except that learning starts after at most
/// a quarter of the run, so that a short run learns at all.
fn train(spec: &RunSpec, envs: VecEnv, options: &RunOptions, on_point: &mut dyn FnMut(CurvePoint)) -> Result<u64> {
    let continuous = matches!(envs.single_action_space(), gomdp_core::Space::Box { .. });
    let on_log = &mut |log: &gomdp_agents::IterationLog| on_point(CurvePoint { global_step: log.global_step, episodic_return: log.episodic_return, n_episodes: log.n_episodes });
    let env_id = Some(spec.env_id.as_str());
    let outcome = match spec.algo {
        Algo::Ppo | Algo::PpoXl => {
            let mut config = gomdp_agents::ppo::PpoConfig::preset(spec.preset, spec.num_envs, continuous);
            config.seed = spec.seed;
            config.total_timesteps = spec.steps;
            config.num_steps = spec.num_steps;
            config.network.hidden.clone_from(&spec.hidden);
            gomdp_agents::ppo::train(envs, &config, options, Some(&spec.env_id), on_log)?
        }
        Algo::A2c => {
            let mut config = gomdp_agents::a2c::A2cConfig::preset(spec.preset);
            config.seed = spec.seed;
            config.total_timesteps = spec.steps;
            config.num_steps = spec.num_steps;
            config.network.hidden.clone_from(&spec.hidden);
            gomdp_agents::a2c::train(envs, &config, options, Some(&spec.env_id), on_log)?
        }
        Algo::Dqn => {
            let mut config = gomdp_agents::dqn::DqnConfig::preset(spec.preset);
            config.seed = spec.seed;
            config.total_timesteps = spec.steps;
            config.hidden.clone_from(&spec.hidden);
            config.learning_starts = config.learning_starts.min(spec.steps / 4);
            return Ok(gomdp_agents::dqn::train(envs, &config, options, env_id, &mut |log: &gomdp_agents::OffPolicyLog| on_point(CurvePoint { global_step: log.global_step, episodic_return: log.episodic_return, n_episodes: log.n_episodes }))?.global_step);
        }
        Algo::Sac => {
            let mut config = gomdp_agents::sac::SacConfig::preset(spec.preset);
            config.seed = spec.seed;
            config.total_timesteps = spec.steps;
            config.hidden.clone_from(&spec.hidden);
            config.learning_starts = config.learning_starts.min(spec.steps / 4);
            return Ok(gomdp_agents::sac::train(envs, &config, options, env_id, &mut |log: &gomdp_agents::OffPolicyLog| on_point(CurvePoint { global_step: log.global_step, episodic_return: log.episodic_return, n_episodes: log.n_episodes }))?.global_step);
        }
        Algo::Td3 => {
            let mut config = gomdp_agents::td3::Td3Config::preset(spec.preset);
            config.seed = spec.seed;
            config.total_timesteps = spec.steps;
            config.actor_hidden.clone_from(&spec.hidden);
            config.critic_hidden.clone_from(&spec.hidden);
            config.learning_starts = config.learning_starts.min(spec.steps / 4);
            return Ok(gomdp_agents::td3::train(envs, &config, options, env_id, &mut |log: &gomdp_agents::OffPolicyLog| on_point(CurvePoint { global_step: log.global_step, episodic_return: log.episodic_return, n_episodes: log.n_episodes }))?.global_step);
        }
    };
    Ok(outcome.global_step)
}

/// Runs the specs of `selection` under `root` in order (skipping finished ones with `resume`);
/// returns how many it ran. `progress(label, done, total)` reports each run's updates.
pub fn run_specs(specs: &[RunSpec], root: &Path, selection: ShardSelection, resume: bool, progress: &(dyn Fn(&str, u64, u64) + Sync)) -> Result<usize> {
    let mut ran = 0;
    for (i, spec) in specs.iter().enumerate() {
        if !selection.contains(i) || !spec.algo.available() {
            continue;
        }
        if resume && read_record(root, spec).is_some() {
            continue;
        }
        let label = format!("{} {}", spec.env_id.strip_prefix("gomdp/").unwrap_or(&spec.env_id), spec.algo.name());
        run_one(spec, root, &mut |d, t| progress(&label, d, t))?;
        ran += 1;
    }
    Ok(ran)
}

/// The finished records of `specs` under `root`, in spec order (`None` where not finished).
#[must_use]
pub fn read_records(specs: &[RunSpec], root: &Path) -> Vec<Option<RunRecord>> {
    specs.iter().map(|s| read_record(root, s)).collect()
}

/// A learning curve aggregated over runs of the same settings: at each update, the mean and
/// standard deviation over runs of each run's mean return over a trailing window of
/// `window` updates (episodes that ended in them).
#[derive(Debug, Clone, PartialEq)]
pub struct AggregateCurve {
    /// Environment steps.
    pub x: Vec<f64>,
    /// Mean over runs.
    pub mean: Vec<f64>,
    /// Standard deviation over runs (population).
    pub std: Vec<f64>,
    /// Minimum over runs.
    pub min: Vec<f64>,
    /// Maximum over runs.
    pub max: Vec<f64>,
}

/// Smooths one run's curve: at update `k`, the episode-weighted mean return of updates
/// `k + 1 - window ..= k` (NaN until an episode has ended).
#[must_use]
pub fn smoothed(curve: &[CurvePoint], window: usize) -> Vec<f64> {
    let window = window.max(1);
    (0..curve.len())
        .map(|k| {
            let lo = (k + 1).saturating_sub(window);
            let (sum, n) = curve[lo..=k].iter().fold((0.0, 0usize), |(s, n), p| match p.episodic_return {
                Some(r) => (s + r * p.n_episodes as f64, n + p.n_episodes),
                None => (s, n),
            });
            if n > 0 { sum / n as f64 } else { f64::NAN }
        })
        .collect()
}

/// Aggregates the curves of `records` (runs of one setting, so their updates fall on the same
/// steps; a shorter run ends the aggregate there).
#[must_use]
pub fn aggregate(records: &[&RunRecord], window: usize) -> AggregateCurve {
    let curves: Vec<Vec<f64>> = records.iter().map(|r| smoothed(&r.curve, window)).collect();
    let len = curves.iter().map(Vec::len).min().unwrap_or(0);
    let mut out = AggregateCurve { x: Vec::new(), mean: Vec::new(), std: Vec::new(), min: Vec::new(), max: Vec::new() };
    for k in 0..len {
        let vals: Vec<f64> = curves.iter().map(|c| c[k]).filter(|v| v.is_finite()).collect();
        if vals.is_empty() {
            continue;
        }
        let n = vals.len() as f64;
        let mean = vals.iter().sum::<f64>() / n;
        let var = vals.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
        out.x.push(records[0].curve[k].global_step as f64);
        out.mean.push(mean);
        out.std.push(var.sqrt());
        out.min.push(vals.iter().copied().fold(f64::INFINITY, f64::min));
        out.max.push(vals.iter().copied().fold(f64::NEG_INFINITY, f64::max));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(seed: u64, algo: Algo) -> RunSpec {
        RunSpec {
            env_id: "gomdp/CartPole-v1".into(),
            env_options: serde_json::Value::Null,
            algo,
            preset: Preset::Sb3,
            seed,
            steps: 256,
            num_envs: 2,
            num_steps: 32,
            hidden: vec![8],
            eval_seeds: vec![0, 1],
            eval_every: None,
        }
    }

    fn temp(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("gomdp-learn-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    #[test]
    fn a_partial_or_stale_record_is_not_complete() {
        let root = temp("partial");
        let s = spec(3, Algo::Ppo);
        let record = run_one(&s, &root, &mut |_, _| {}).unwrap();
        assert_eq!(record.global_step, 256);
        assert_eq!(record.curve.len(), 4);
        assert_eq!(record.evals.len(), 1);
        assert_eq!(read_record(&root, &s), Some(record.clone()));
        assert!(root.join(s.key()).join("curve.csv").is_file());
        // A record truncated by a kill is not read as complete.
        let path = record_path(&root, &s);
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
        assert_eq!(read_record(&root, &s), None);
        // A temporary file alone (the rename never happened) is not a record either.
        std::fs::rename(&path, path.with_extension("tmp")).unwrap();
        assert_eq!(read_record(&root, &s), None);
        // A record of another spec (more steps asked now) is stale.
        std::fs::write(&path, &bytes).unwrap();
        assert!(read_record(&root, &s).is_some());
        assert_eq!(read_record(&root, &RunSpec { steps: 512, ..s.clone() }), None);
        // Resuming reruns exactly the incomplete runs, and a rerun reproduces the record.
        std::fs::write(&path, &bytes[..10]).unwrap();
        let ran = run_specs(std::slice::from_ref(&s), &root, ShardSelection::all(), true, &|_, _, _| {}).unwrap();
        assert_eq!(ran, 1);
        let again = read_record(&root, &s).unwrap();
        assert_eq!((again.curve.clone(), again.evals.clone()), (record.curve, record.evals));
        assert_eq!(run_specs(std::slice::from_ref(&s), &root, ShardSelection::all(), true, &|_, _, _| {}).unwrap(), 0);
        std::fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn shards_union_equals_the_unsharded_run() {
        let specs: Vec<RunSpec> = vec![spec(0, Algo::Ppo), spec(1, Algo::Ppo), spec(0, Algo::A2c), spec(0, Algo::Dqn), spec(2, Algo::A2c)];
        let whole = temp("whole");
        assert_eq!(run_specs(&specs, &whole, ShardSelection::all(), false, &|_, _, _| {}).unwrap(), 5);
        let sharded = temp("sharded");
        let mut ran = 0;
        for i in 0..3 {
            ran += run_specs(&specs, &sharded, ShardSelection::new(i, 3).unwrap(), true, &|_, _, _| {}).unwrap();
        }
        assert_eq!(ran, 5);
        let strip = |r: Option<RunRecord>| r.map(|r| (r.curve, r.evals, r.global_step));
        for s in &specs {
            assert_eq!(strip(read_record(&whole, s)), strip(read_record(&sharded, s)), "{}", s.key());
        }
        // SAC on a discrete action space fails with a clear error and leaves no record.
        let sac = spec(0, Algo::Sac);
        let err = run_one(&sac, &whole, &mut |_, _| {}).unwrap_err().to_string();
        assert!(err.to_lowercase().contains("sac"), "{err}");
        assert!(read_record(&whole, &sac).is_none());
        // Off-policy runs are evaluated at the end only.
        assert!(run_one(&RunSpec { eval_every: Some(1), ..spec(0, Algo::Dqn) }, &whole, &mut |_, _| {}).is_err());
        assert!(ShardSelection::new(3, 3).is_err() && ShardSelection::new(0, 0).is_err());
        std::fs::remove_dir_all(&whole).unwrap();
        std::fs::remove_dir_all(&sharded).unwrap();
    }

    #[test]
    fn periodic_evaluation_resumes_between_segments() {
        let root = temp("segments");
        let s = RunSpec { eval_every: Some(2), steps: 320, ..spec(5, Algo::Ppo) };
        // 320 steps of 64 per update: 5 updates, evaluated after 2, 4 and 5.
        let record = run_one(&s, &root, &mut |_, _| {}).unwrap();
        let steps: Vec<u64> = record.evals.iter().map(|e| e.global_step).collect();
        assert_eq!(steps, vec![128, 256, 320]);
        assert_eq!(record.curve.iter().map(|p| p.global_step).collect::<Vec<_>>(), vec![64, 128, 192, 256, 320]);
        let ep = &record.evals[0].episodes[0];
        assert_eq!(ep.actions.len() as f64, ep.episodic_return, "CartPole pays 1 per step");
        std::fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn curves_smooth_and_aggregate() {
        let p = |s, r: Option<f64>, n| CurvePoint { global_step: s, episodic_return: r, n_episodes: n };
        let a = vec![p(10, None, 0), p(20, Some(1.0), 1), p(30, Some(4.0), 3)];
        let sm = smoothed(&a, 2);
        assert!(sm[0].is_nan());
        assert_eq!(sm[1], 1.0);
        assert_eq!(sm[2], (1.0 + 12.0) / 4.0);
        let b = vec![p(10, Some(2.0), 1), p(20, Some(3.0), 1), p(30, Some(0.0), 1)];
        let rec = |curve| RunRecord { format_version: 1, spec: spec(0, Algo::Ppo), global_step: 30, wall_s: 0.0, curve, evals: vec![] };
        let (ra, rb) = (rec(a), rec(b));
        let agg = aggregate(&[&ra, &rb], 1);
        assert_eq!(agg.x, vec![10.0, 20.0, 30.0]);
        assert_eq!(agg.mean, vec![2.0, 2.0, 2.0]);
        assert_eq!(agg.std, vec![0.0, 1.0, 2.0]);
        assert_eq!((agg.min[2], agg.max[2]), (0.0, 4.0));
    }
}
