//! What PPO and A2C share: separate policy and value MLPs (SB3's `MlpPolicy`), the action
//! distributions, the rollout storage `(num_steps, num_envs, ..)`, rollout collection with
//! same-step autoreset, GAE, the learning-curve CSV and the checkpointed run state.

use std::io::Write;
use std::path::{Path, PathBuf};

use gomdp_core::{Action, AutoresetMode, Space, VecEnv, derive_seed};
use gomdp_nn::{
    Activation, Checkpoint, Mlp, Tape, categorical_entropy, categorical_entropy_grad, categorical_log_prob,
    categorical_log_prob_grad, gaussian_entropy, gaussian_log_prob, gaussian_log_prob_grad, softmax,
};
use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use crate::deep_error::{TrainError, TrainResult};
use crate::normalize::{RewardNormalizer, RunningMeanStd};

/// The action distribution a policy head parameterises.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ActionKind {
    /// A categorical over `n` actions (the head outputs `n` logits).
    Discrete {
        /// Number of actions.
        n: usize,
    },
    /// Independent categoricals, one per component (the head outputs `sum(nvec)` logits); the
    /// log-probabilities and entropies add up.
    MultiDiscrete {
        /// Number of choices of each component.
        nvec: Vec<usize>,
    },
    /// A diagonal Gaussian with a state-independent log standard deviation (the head outputs
    /// the mean); samples are clipped to the box only when sent to the environment.
    Box {
        /// Lower bounds.
        low: Vec<f32>,
        /// Upper bounds.
        high: Vec<f32>,
    },
}

impl ActionKind {
    /// The distribution for an action space.
    pub fn from_space(space: &Space) -> TrainResult<Self> {
        let too_big = |n: u64| usize::try_from(n).map_err(|_| TrainError::Unsupported { algo: "actor-critic", what: format!("{n} actions") });
        Ok(match space {
            Space::Discrete { n } => ActionKind::Discrete { n: too_big(*n)? },
            Space::MultiDiscrete { nvec } => {
                ActionKind::MultiDiscrete { nvec: nvec.iter().map(|n| too_big(*n)).collect::<TrainResult<_>>()? }
            }
            Space::Box { low, high } => {
                ActionKind::Box { low: low.iter().map(|&v| v as f32).collect(), high: high.iter().map(|&v| v as f32).collect() }
            }
        })
    }

    /// Number of policy-head outputs.
    #[must_use]
    pub fn n_outputs(&self) -> usize {
        match self {
            ActionKind::Discrete { n } => *n,
            ActionKind::MultiDiscrete { nvec } => nvec.iter().sum(),
            ActionKind::Box { low, .. } => low.len(),
        }
    }

    /// Number of f32 slots one stored action takes.
    #[must_use]
    pub fn action_dim(&self) -> usize {
        match self {
            ActionKind::Discrete { .. } => 1,
            ActionKind::MultiDiscrete { nvec } => nvec.len(),
            ActionKind::Box { low, .. } => low.len(),
        }
    }
}

/// Which library's documented defaults a preset reproduces.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Preset {
    /// CleanRL's single-file defaults (`ppo.py`, `ppo_continuous_action.py`).
    CleanRl,
    /// Stable-Baselines3 2.x defaults.
    Sb3,
    /// The thesis's PPO settings (thesis §4.3.3) over SB3's defaults.
    Thesis,
}

/// Gradients of the loss with respect to every trainable parameter of an [`ActorCritic`].
#[derive(Debug, Clone, PartialEq)]
pub struct Grads {
    /// Of the policy network's parameters.
    pub policy: Vec<f32>,
    /// Of the value network's parameters.
    pub value: Vec<f32>,
    /// Of the log standard deviation.
    pub log_std: Vec<f32>,
}

impl Grads {
    /// Zero gradients shaped like `ac`.
    #[must_use]
    pub fn zeros(ac: &ActorCritic) -> Self {
        Grads { policy: vec![0.0; ac.policy.n_params()], value: vec![0.0; ac.value.n_params()], log_std: vec![0.0; ac.log_std.len()] }
    }

    /// Sets every gradient to zero.
    pub fn fill_zero(&mut self) {
        self.policy.fill(0.0);
        self.value.fill(0.0);
        self.log_std.fill(0.0);
    }
}

/// Multiply-adds of one forward and backward pass of `net` on `m` rows, times 2.
pub(crate) fn train_flops(net: &Mlp, m: usize) -> f64 {
    let sizes = net.sizes();
    let mut macs = 0usize;
    for l in 0..net.n_layers() {
        let w = sizes[l] * sizes[l + 1];
        macs += if l == 0 { 2 * w } else { 3 * w };
    }
    2.0 * (macs * m) as f64
}

/// The network shapes of an actor-critic.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NetworkConfig {
    /// Hidden layer widths of both the policy and the value network (SB3 and CleanRL: 64, 64).
    pub hidden: Vec<usize>,
    /// Hidden activation (both libraries: tanh).
    pub activation: Activation,
    /// Orthogonal initialisation with gains sqrt(2), 0.01 (policy head), 1 (value head); else
    /// PyTorch's default.
    pub ortho_init: bool,
    /// Initial log standard deviation of box actions (SB3 and CleanRL: 0).
    pub log_std_init: f32,
}

/// Separate policy and value networks and, for box actions, the log standard deviation.
#[derive(Debug, Clone, PartialEq)]
pub struct ActorCritic {
    /// The action distribution.
    pub kind: ActionKind,
    /// Observation -> logits (discrete) or mean (box).
    pub policy: Mlp,
    /// Observation -> V(s).
    pub value: Mlp,
    /// State-independent log standard deviation (box actions; empty otherwise).
    pub log_std: Vec<f32>,
}

impl ActorCritic {
    /// Networks for `obs_dim` inputs, initialised from `rng`.
    pub fn new<R: Rng + ?Sized>(obs_dim: usize, kind: ActionKind, net: &NetworkConfig, rng: &mut R) -> TrainResult<Self> {
        let mut sizes = vec![obs_dim];
        sizes.extend(&net.hidden);
        let mut policy_sizes = sizes.clone();
        policy_sizes.push(kind.n_outputs());
        sizes.push(1);
        let mut policy = Mlp::new(&policy_sizes, net.activation)?;
        let mut value = Mlp::new(&sizes, net.activation)?;
        if net.ortho_init {
            policy.init_orthogonal(2f32.sqrt(), 0.01, rng);
            value.init_orthogonal(2f32.sqrt(), 1.0, rng);
        } else {
            policy.init_default(rng);
            value.init_default(rng);
        }
        let log_std = match &kind {
            ActionKind::Box { low, .. } => vec![net.log_std_init; low.len()],
            _ => Vec::new(),
        };
        Ok(ActorCritic { kind, policy, value, log_std })
    }

    /// Draws an action from the distribution with head outputs `out` into `action`; returns its
    /// log-probability.
    pub fn sample<R: Rng + ?Sized>(&self, out: &[f32], rng: &mut R, action: &mut [f32]) -> f32 {
        match &self.kind {
            ActionKind::Discrete { .. } => {
                let a = sample_categorical(out, rng);
                action[0] = a as f32;
                categorical_log_prob(out, a)
            }
            ActionKind::MultiDiscrete { nvec } => {
                let mut start = 0;
                let mut log_prob = 0.0;
                for (k, &n) in nvec.iter().enumerate() {
                    let logits = &out[start..start + n];
                    let a = sample_categorical(logits, rng);
                    action[k] = a as f32;
                    log_prob += categorical_log_prob(logits, a);
                    start += n;
                }
                log_prob
            }
            ActionKind::Box { .. } => {
                for ((a, m), s) in action.iter_mut().zip(out).zip(&self.log_std) {
                    let z: f32 = rng.sample(StandardNormal);
                    *a = m + s.exp() * z;
                }
                gaussian_log_prob(out, &self.log_std, action)
            }
        }
    }

    /// The most likely action (argmax per component, or the mean) into `action`.
    pub fn mode(&self, out: &[f32], action: &mut [f32]) {
        match &self.kind {
            ActionKind::Discrete { .. } => action[0] = argmax(out) as f32,
            ActionKind::MultiDiscrete { nvec } => {
                let mut start = 0;
                for (k, &n) in nvec.iter().enumerate() {
                    action[k] = argmax(&out[start..start + n]) as f32;
                    start += n;
                }
            }
            ActionKind::Box { .. } => action.copy_from_slice(out),
        }
    }

    /// Log-probability of the stored `action` and the entropy, under head outputs `out`.
    #[must_use]
    pub fn log_prob_entropy(&self, out: &[f32], action: &[f32]) -> (f32, f32) {
        match &self.kind {
            ActionKind::Discrete { .. } => (categorical_log_prob(out, action[0] as usize), categorical_entropy(out)),
            ActionKind::MultiDiscrete { nvec } => {
                let (mut lp, mut ent, mut start) = (0.0, 0.0, 0);
                for (k, &n) in nvec.iter().enumerate() {
                    let logits = &out[start..start + n];
                    lp += categorical_log_prob(logits, action[k] as usize);
                    ent += categorical_entropy(logits);
                    start += n;
                }
                (lp, ent)
            }
            ActionKind::Box { .. } => (gaussian_log_prob(out, &self.log_std, action), gaussian_entropy(&self.log_std)),
        }
    }

    /// Adds `d_log_prob * dlogp/dout + d_entropy * dH/dout` to `grad_out` and the log-std part to
    /// `grad_log_std`.
    pub fn grad_row(&self, out: &[f32], action: &[f32], d_log_prob: f32, d_entropy: f32, grad_out: &mut [f32], grad_log_std: &mut [f32]) {
        match &self.kind {
            ActionKind::Discrete { .. } => {
                categorical_log_prob_grad(out, action[0] as usize, d_log_prob, grad_out);
                categorical_entropy_grad(out, d_entropy, grad_out);
            }
            ActionKind::MultiDiscrete { nvec } => {
                let mut start = 0;
                for (k, &n) in nvec.iter().enumerate() {
                    let (logits, g) = (&out[start..start + n], &mut grad_out[start..start + n]);
                    categorical_log_prob_grad(logits, action[k] as usize, d_log_prob, g);
                    categorical_entropy_grad(logits, d_entropy, g);
                    start += n;
                }
            }
            ActionKind::Box { .. } => {
                gaussian_log_prob_grad(out, &self.log_std, action, d_log_prob, grad_out, grad_log_std);
                for g in grad_log_std.iter_mut() {
                    *g += d_entropy;
                }
            }
        }
    }

    /// The environment action for a stored action (box samples clipped to the bounds).
    #[must_use]
    pub fn env_action(&self, action: &[f32]) -> Action {
        match &self.kind {
            ActionKind::Discrete { .. } => Action::Discrete(action[0] as usize),
            ActionKind::MultiDiscrete { .. } => Action::MultiDiscrete(action.iter().map(|&a| a as usize).collect()),
            ActionKind::Box { low, high } => {
                Action::Continuous(action.iter().zip(low.iter().zip(high)).map(|(a, (l, h))| a.clamp(*l, *h)).collect())
            }
        }
    }

    /// Stores the networks as `policy.*`, `value.*` and `log_std`.
    pub fn save_into(&self, checkpoint: &mut Checkpoint) -> TrainResult<()> {
        self.policy.save_into("policy", checkpoint)?;
        self.value.save_into("value", checkpoint)?;
        checkpoint.insert_tensor("log_std", &[self.log_std.len()], &self.log_std)?;
        checkpoint.set_metadata_json("action_kind", &self.kind)?;
        Ok(())
    }

    /// Restores what [`ActorCritic::save_into`] stored (shapes must match).
    pub fn load_from(&mut self, checkpoint: &Checkpoint) -> TrainResult<()> {
        let kind: ActionKind = checkpoint.metadata_json("action_kind")?;
        if kind != self.kind {
            return Err(TrainError::Checkpoint(format!("action distribution {kind:?}, this run has {:?}", self.kind)));
        }
        self.policy.load_from("policy", checkpoint)?;
        self.value.load_from("value", checkpoint)?;
        self.log_std = checkpoint.tensor("log_std", &[self.log_std.len()])?.to_vec();
        Ok(())
    }
}

fn argmax(x: &[f32]) -> usize {
    let mut best = 0;
    for (i, v) in x.iter().enumerate() {
        if *v > x[best] {
            best = i;
        }
    }
    best
}

/// Inverse-CDF sampling of softmax(logits) from one uniform draw.
fn sample_categorical<R: Rng + ?Sized>(logits: &[f32], rng: &mut R) -> usize {
    let mut p = [0.0f32; 64];
    let mut heap;
    let probs: &mut [f32] = if logits.len() <= 64 {
        &mut p[..logits.len()]
    } else {
        heap = vec![0.0; logits.len()];
        &mut heap
    };
    softmax(logits, probs);
    let u: f32 = rng.random();
    let mut acc = 0.0;
    for (i, q) in probs.iter().enumerate() {
        acc += q;
        if u < acc {
            return i;
        }
    }
    // Rounding left the total a little below 1: the last action with mass.
    probs.iter().rposition(|q| *q > 0.0).unwrap_or(0)
}

/// Generalized advantage estimation (Schulman et al.), CleanRL's loop in f32.
///
/// Storage is `(num_steps, num_envs)`; `dones[t]` is 1 when the observation of step t began a new
/// episode (the previous step ended one), `next_value`/`next_done` describe the observation after
/// the last step. With `d' = dones[t + 1]` (or `next_done`) and `V'` likewise:
/// `delta = r + gamma V' (1 - d') - V`, `A = delta + gamma lambda (1 - d') A'`, `returns = A + V`.
#[allow(clippy::too_many_arguments)]
pub fn gae(
    rewards: &[f32],
    values: &[f32],
    dones: &[f32],
    next_value: &[f32],
    next_done: &[f32],
    gamma: f32,
    gae_lambda: f32,
    advantages: &mut [f32],
    returns: &mut [f32],
) {
    let num_envs = next_value.len();
    let num_steps = rewards.len() / num_envs.max(1);
    for e in 0..num_envs {
        let mut last = 0.0f32;
        for t in (0..num_steps).rev() {
            let (next_nonterminal, next_v) = if t + 1 == num_steps {
                (1.0 - next_done[e], next_value[e])
            } else {
                (1.0 - dones[(t + 1) * num_envs + e], values[(t + 1) * num_envs + e])
            };
            let i = t * num_envs + e;
            let delta = rewards[i] + gamma * next_v * next_nonterminal - values[i];
            last = delta + gamma * gae_lambda * next_nonterminal * last;
            advantages[i] = last;
        }
    }
    for ((r, a), v) in returns.iter_mut().zip(advantages.iter()).zip(values) {
        *r = a + v;
    }
}

/// `1 - Var(returns - values) / Var(returns)` (population variances), NaN when returns are constant.
#[must_use]
pub fn explained_variance(values: &[f32], returns: &[f32]) -> f64 {
    let n = returns.len() as f64;
    let var = |xs: &mut dyn Iterator<Item = f64>| {
        let v: Vec<f64> = xs.collect();
        let m = v.iter().sum::<f64>() / n;
        v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / n
    };
    let var_y = var(&mut returns.iter().map(|&r| f64::from(r)));
    if var_y == 0.0 {
        return f64::NAN;
    }
    1.0 - var(&mut returns.iter().zip(values).map(|(&r, &v)| f64::from(r) - f64::from(v))) / var_y
}

/// How rollouts treat rewards, observations and time limits.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RolloutConfig {
    /// Steps per environment between updates.
    pub num_steps: usize,
    /// Discount factor gamma.
    pub gamma: f64,
    /// On truncation add gamma V(final observation) to the reward (SB3); else truncation is an
    /// ordinary episode end (CleanRL).
    pub bootstrap_truncation: bool,
    /// Normalise observations by running statistics, clipped to +-10.
    pub normalize_obs: bool,
    /// Normalise rewards by the running std of the discounted return, clipped to +-10.
    pub normalize_reward: bool,
}

/// Rollout storage, every array `(num_steps, num_envs, ..)` row-major.
#[derive(Debug, Clone)]
pub(crate) struct Rollout {
    pub obs: Vec<f32>,
    pub actions: Vec<f32>,
    pub logprobs: Vec<f32>,
    pub rewards: Vec<f32>,
    pub dones: Vec<f32>,
    pub values: Vec<f32>,
    pub advantages: Vec<f32>,
    pub returns: Vec<f32>,
}

impl Rollout {
    pub fn new(num_steps: usize, num_envs: usize, obs_dim: usize, act_dim: usize) -> Self {
        let n = num_steps * num_envs;
        Rollout {
            obs: vec![0.0; n * obs_dim],
            actions: vec![0.0; n * act_dim],
            logprobs: vec![0.0; n],
            rewards: vec![0.0; n],
            dones: vec![0.0; n],
            values: vec![0.0; n],
            advantages: vec![0.0; n],
            returns: vec![0.0; n],
        }
    }
}

/// Wall-clock seconds spent in each phase (for the speed breakdown).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Timing {
    /// Stepping the environments.
    pub env_s: f64,
    /// Policy and value inference during rollouts.
    pub inference_s: f64,
    /// Gradient updates.
    pub update_s: f64,
    /// Multiply-adds of the update's matrix products, times 2 (for GFLOP/s).
    pub update_flops: f64,
}

/// One finished episode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpisodeRecord {
    /// Environment steps taken (all environments) when it ended.
    pub global_step: u64,
    /// Undiscounted sum of raw rewards.
    pub episodic_return: f64,
    /// Steps.
    pub episodic_length: u64,
}

/// The environments, their normalisers, the sampling stream and the step counter: everything
/// a checkpoint must restore besides the networks and the optimizer.
pub(crate) struct Runner {
    pub envs: VecEnv,
    pub num_envs: usize,
    pub obs_dim: usize,
    pub act_dim: usize,
    pub next_obs: Vec<f32>,
    pub next_done: Vec<f32>,
    pub obs_rms: Option<RunningMeanStd>,
    pub reward_norm: Option<RewardNormalizer>,
    ep_return: Vec<f64>,
    ep_length: Vec<u64>,
    tape_policy: Tape,
    tape_value: Tape,
    env_actions: Vec<Action>,
    scratch: Vec<f32>,
    pub rng: ChaCha8Rng,
    pub global_step: u64,
    pub seed: u64,
}

/// Seed stream of the environment resets; segment `k` (after the k-th checkpoint) resets with
/// `derive_seed(derive_seed(seed, ENV_STREAM), k)`.
const ENV_STREAM: u64 = 1;
/// Seed stream of network initialisation.
pub(crate) const INIT_STREAM: u64 = 2;
/// Seed stream of action sampling and minibatch shuffling.
const AGENT_STREAM: u64 = 3;

impl Runner {
    pub fn new(algo: &'static str, envs: VecEnv, kind: &ActionKind, rollout: &RolloutConfig, seed: u64) -> TrainResult<Self> {
        if envs.autoreset_mode() != AutoresetMode::SameStep {
            return Err(TrainError::Unsupported { algo, what: "a VecEnv with next-step autoreset (build it with AutoresetMode::SameStep)".into() });
        }
        match envs.single_observation_space() {
            Space::Box { .. } => {}
            other => return Err(TrainError::Unsupported { algo, what: format!("the observation space {other}") }),
        }
        let num_envs = envs.num_envs();
        let obs_dim = envs.single_observation_space().flat_dim();
        let mut runner = Runner {
            num_envs,
            obs_dim,
            act_dim: kind.action_dim(),
            next_obs: vec![0.0; num_envs * obs_dim],
            next_done: vec![0.0; num_envs],
            obs_rms: rollout.normalize_obs.then(|| RunningMeanStd::new(obs_dim)),
            reward_norm: rollout.normalize_reward.then(|| RewardNormalizer::new(num_envs, rollout.gamma, 10.0)),
            ep_return: vec![0.0; num_envs],
            ep_length: vec![0; num_envs],
            tape_policy: Tape::new(),
            tape_value: Tape::new(),
            env_actions: vec![Action::Discrete(0); num_envs],
            scratch: Vec::new(),
            rng: ChaCha8Rng::seed_from_u64(derive_seed(seed, AGENT_STREAM)),
            global_step: 0,
            seed,
            envs,
        };
        runner.reset_segment(0)?;
        Ok(runner)
    }

    /// Resets every environment for segment `segment` and forgets unfinished episodes.
    pub fn reset_segment(&mut self, segment: u64) -> TrainResult<()> {
        let seed = derive_seed(derive_seed(self.seed, ENV_STREAM), segment);
        self.envs.reset(Some(seed))?;
        self.observe();
        self.next_done.fill(0.0);
        self.ep_return.fill(0.0);
        self.ep_length.fill(0);
        if let Some(norm) = &mut self.reward_norm {
            norm.reset_returns();
        }
        Ok(())
    }

    /// Copies the environments' observations into `next_obs`, normalising them if asked.
    fn observe(&mut self) {
        let raw = self.envs.observations();
        match &mut self.obs_rms {
            Some(rms) => {
                rms.update(raw, self.num_envs);
                rms.normalize(raw, &mut self.next_obs, 10.0);
            }
            None => self.next_obs.copy_from_slice(raw),
        }
    }

    /// Fills `buf` with `rollout.num_steps` steps of every environment.
    pub fn collect(
        &mut self,
        ac: &ActorCritic,
        buf: &mut Rollout,
        rollout: &RolloutConfig,
        episodes: &mut Vec<EpisodeRecord>,
        timing: &mut Timing,
    ) -> TrainResult<()> {
        let (n, obs_dim, act_dim) = (self.num_envs, self.obs_dim, self.act_dim);
        let n_out = ac.kind.n_outputs();
        let gamma = rollout.gamma as f32;
        if self.scratch.len() < ac.value.scratch_len() + obs_dim {
            self.scratch.resize(ac.value.scratch_len() + obs_dim, 0.0);
        }
        for step in 0..rollout.num_steps {
            self.global_step += n as u64;
            let row = step * n;
            buf.obs[row * obs_dim..(row + n) * obs_dim].copy_from_slice(&self.next_obs);
            buf.dones[row..row + n].copy_from_slice(&self.next_done);

            let start = std::time::Instant::now();
            let out = ac.policy.forward(&self.next_obs, n, &mut self.tape_policy)?;
            let values = ac.value.forward(&self.next_obs, n, &mut self.tape_value)?;
            buf.values[row..row + n].copy_from_slice(values);
            for e in 0..n {
                let action = &mut buf.actions[(row + e) * act_dim..(row + e + 1) * act_dim];
                buf.logprobs[row + e] = ac.sample(&out[e * n_out..(e + 1) * n_out], &mut self.rng, action);
                self.env_actions[e] = ac.env_action(action);
            }
            timing.inference_s += start.elapsed().as_secs_f64();

            let start = std::time::Instant::now();
            self.envs.step(&self.env_actions)?;
            timing.env_s += start.elapsed().as_secs_f64();

            let rewards = &mut buf.rewards[row..row + n];
            let mut dones = Vec::with_capacity(n);
            for (e, reward) in rewards.iter_mut().enumerate() {
                let raw = self.envs.rewards()[e];
                *reward = raw as f32;
                self.ep_return[e] += raw;
                self.ep_length[e] += 1;
                let done = self.envs.terminated()[e] || self.envs.truncated()[e];
                if done {
                    episodes.push(EpisodeRecord {
                        global_step: self.global_step,
                        episodic_return: self.ep_return[e],
                        episodic_length: self.ep_length[e],
                    });
                    self.ep_return[e] = 0.0;
                    self.ep_length[e] = 0;
                }
                dones.push(done);
                self.next_done[e] = if done { 1.0 } else { 0.0 };
            }
            if let Some(norm) = &mut self.reward_norm {
                norm.normalize(rewards, &dones);
            }
            self.observe();
            if rollout.bootstrap_truncation {
                for (e, reward) in rewards.iter_mut().enumerate() {
                    if self.envs.truncated()[e] && !self.envs.terminated()[e] {
                        let start = std::time::Instant::now();
                        let (obs, scratch) = self.scratch.split_at_mut(obs_dim);
                        let final_obs = &self.envs.final_observations()[e * obs_dim..(e + 1) * obs_dim];
                        match &self.obs_rms {
                            Some(rms) => rms.normalize(final_obs, obs, 10.0),
                            None => obs.copy_from_slice(final_obs),
                        }
                        let mut v = [0.0f32];
                        ac.value.forward_one(obs, &mut v, scratch)?;
                        *reward += gamma * v[0];
                        timing.inference_s += start.elapsed().as_secs_f64();
                    }
                }
            }
        }
        Ok(())
    }

    /// V of the observation after the last stored step.
    pub fn next_values(&mut self, ac: &ActorCritic) -> TrainResult<Vec<f32>> {
        Ok(ac.value.forward(&self.next_obs, self.num_envs, &mut self.tape_value)?.to_vec())
    }

    /// Stores the step counter, the sampling stream and the normalisers.
    pub fn save_into(&self, checkpoint: &mut Checkpoint) -> TrainResult<()> {
        checkpoint.set_metadata("global_step", &self.global_step.to_string());
        let seed: String = self.rng.get_seed().iter().map(|b| format!("{b:02x}")).collect();
        checkpoint.set_metadata("rng.seed", &seed);
        checkpoint.set_metadata("rng.stream", &self.rng.get_stream().to_string());
        checkpoint.set_metadata("rng.word_pos", &self.rng.get_word_pos().to_string());
        if let Some(rms) = &self.obs_rms {
            rms.save_into("obs_rms", checkpoint)?;
        }
        if let Some(norm) = &self.reward_norm {
            norm.save_into("reward_norm", checkpoint)?;
        }
        Ok(())
    }

    /// Restores what [`Runner::save_into`] stored and resets the environments for `segment`.
    pub fn load_from(&mut self, checkpoint: &Checkpoint, segment: u64) -> TrainResult<()> {
        self.global_step = checkpoint.metadata_parse("global_step")?;
        let hex = checkpoint.metadata("rng.seed")?;
        let mut seed = [0u8; 32];
        if hex.len() != 64 {
            return Err(TrainError::Checkpoint(format!("rng.seed {hex:?} is not 64 hex digits")));
        }
        for (i, b) in seed.iter_mut().enumerate() {
            *b = u8::from_str_radix(&hex[2 * i..2 * i + 2], 16)
                .map_err(|e| TrainError::Checkpoint(format!("rng.seed {hex:?}: {e}")))?;
        }
        let mut rng = ChaCha8Rng::from_seed(seed);
        rng.set_stream(checkpoint.metadata_parse("rng.stream")?);
        rng.set_word_pos(checkpoint.metadata_parse("rng.word_pos")?);
        if let Some(rms) = &mut self.obs_rms {
            rms.load_from("obs_rms", checkpoint)?;
        }
        if let Some(norm) = &mut self.reward_norm {
            norm.load_from("reward_norm", checkpoint)?;
        }
        // Resetting observes the reset batch, which updates the observation statistics, exactly
        // as the uninterrupted run did at this boundary.
        self.reset_segment(segment)?;
        self.rng = rng;
        Ok(())
    }
}

/// The learning-curve CSV, written row by row with CleanRL's metric names.
pub(crate) struct CurveWriter {
    file: Option<(PathBuf, std::fs::File)>,
}

/// Column names of the learning-curve CSV.
pub const CURVE_COLUMNS: [&str; 13] = [
    "global_step",
    "charts/episodic_return",
    "charts/episodic_length",
    "charts/SPS",
    "charts/learning_rate",
    "losses/value_loss",
    "losses/policy_loss",
    "losses/entropy",
    "losses/old_approx_kl",
    "losses/approx_kl",
    "losses/clipfrac",
    "losses/explained_variance",
    "charts/episodes",
];

impl CurveWriter {
    /// Opens `path` (appending when `append`, else truncating and writing the header).
    pub fn open(path: Option<&Path>, append: bool) -> TrainResult<Self> {
        let Some(path) = path else { return Ok(CurveWriter { file: None }) };
        let io = |source| TrainError::Io { path: path.to_owned(), source };
        let exists = path.exists();
        let mut file = std::fs::OpenOptions::new().create(true).append(append).write(true).truncate(!append).open(path).map_err(io)?;
        if !append || !exists {
            writeln!(file, "{}", CURVE_COLUMNS.join(",")).map_err(io)?;
        }
        Ok(CurveWriter { file: Some((path.to_owned(), file)) })
    }

    /// Appends one row.
    pub fn write(&mut self, log: &IterationLog) -> TrainResult<()> {
        let Some((path, file)) = &mut self.file else { return Ok(()) };
        let opt = |x: Option<f64>| x.map(|v| format!("{v}")).unwrap_or_default();
        let row = [
            log.global_step.to_string(),
            opt(log.episodic_return),
            opt(log.episodic_length),
            format!("{:.0}", log.sps),
            format!("{}", log.learning_rate),
            format!("{}", log.value_loss),
            format!("{}", log.policy_loss),
            format!("{}", log.entropy),
            opt(log.old_approx_kl),
            opt(log.approx_kl),
            opt(log.clipfrac),
            format!("{}", log.explained_variance),
            log.n_episodes.to_string(),
        ];
        writeln!(file, "{}", row.join(",")).map_err(|source| TrainError::Io { path: path.clone(), source })
    }
}

/// What one iteration (rollout plus update) reports to the progress callback and the CSV.
#[derive(Debug, Clone, PartialEq)]
pub struct IterationLog {
    /// Iteration number, from 1.
    pub iteration: u64,
    /// Total iterations of the run.
    pub n_iterations: u64,
    /// Environment steps so far (`global_step`).
    pub global_step: u64,
    /// Mean return of the episodes that ended in this rollout (`charts/episodic_return`).
    pub episodic_return: Option<f64>,
    /// Their mean length (`charts/episodic_length`).
    pub episodic_length: Option<f64>,
    /// Episodes that ended in this rollout.
    pub n_episodes: usize,
    /// Environment steps per second since the run (or resume) started (`charts/SPS`).
    pub sps: f64,
    /// Learning rate of this update (`charts/learning_rate`).
    pub learning_rate: f64,
    /// Value loss of the last minibatch (`losses/value_loss`).
    pub value_loss: f64,
    /// Policy loss of the last minibatch (`losses/policy_loss`).
    pub policy_loss: f64,
    /// Mean entropy of the last minibatch (`losses/entropy`).
    pub entropy: f64,
    /// `mean(-log r)` of the last minibatch (PPO only, `losses/old_approx_kl`).
    pub old_approx_kl: Option<f64>,
    /// `mean((r - 1) - log r)` of the last minibatch (PPO only, `losses/approx_kl`).
    pub approx_kl: Option<f64>,
    /// Mean over all minibatches of the fraction of clipped ratios (PPO only, `losses/clipfrac`).
    pub clipfrac: Option<f64>,
    /// `1 - Var(returns - values) / Var(returns)` over the rollout (`losses/explained_variance`).
    pub explained_variance: f64,
    /// Time spent so far in each phase.
    pub timing: Timing,
}

/// Where a training run writes and whether it resumes.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunOptions {
    /// Directory for `curve.csv`, `config.json` and `checkpoint.safetensors` (none: nothing written).
    pub out_dir: Option<PathBuf>,
    /// Save a checkpoint every this many iterations (and at the end). Each checkpoint ends a
    /// segment: the environments are reset from seed `(seed, segment)`, in an uninterrupted run
    /// and in a resumed one alike, so a resumed run equals the uninterrupted run bit for bit.
    pub checkpoint_every: Option<u64>,
    /// Continue from `out_dir/checkpoint.safetensors`.
    pub resume: bool,
    /// Stop after this many iterations in total (a run interrupted on purpose; for tests).
    pub stop_after: Option<u64>,
}

/// What a finished run returns.
#[derive(Debug, Clone)]
pub struct TrainOutcome {
    /// The trained networks.
    pub actor_critic: ActorCritic,
    /// Observation statistics, when observations were normalised.
    pub obs_rms: Option<RunningMeanStd>,
    /// Every episode that ended during this invocation.
    pub episodes: Vec<EpisodeRecord>,
    /// Environment steps taken in total.
    pub global_step: u64,
    /// Time per phase in this invocation.
    pub timing: Timing,
}

/// A trained policy loaded from a checkpoint, for evaluation.
#[derive(Debug, Clone)]
pub struct Policy {
    /// The networks.
    pub actor_critic: ActorCritic,
    /// Observation statistics the policy was trained with.
    pub obs_rms: Option<RunningMeanStd>,
    /// Which algorithm wrote the checkpoint (`ppo`, `a2c`).
    pub algo: String,
    /// The environment id recorded in the checkpoint, if any.
    pub env_id: Option<String>,
    scratch: Vec<f32>,
}

impl Policy {
    /// Loads the policy part of a PPO or A2C checkpoint.
    pub fn load(path: &Path) -> TrainResult<Self> {
        let checkpoint = Checkpoint::load(path)?;
        let algo = checkpoint.metadata("algo")?.to_owned();
        let obs_dim: usize = checkpoint.metadata_parse("obs_dim")?;
        let kind: ActionKind = checkpoint.metadata_json("action_kind")?;
        let net: NetworkConfig = checkpoint.metadata_json("network")?;
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let mut actor_critic = ActorCritic::new(obs_dim, kind, &net, &mut rng)?;
        actor_critic.load_from(&checkpoint)?;
        let obs_rms = if checkpoint.metadata("normalize_obs").is_ok_and(|v| v == "true") {
            let mut rms = RunningMeanStd::new(obs_dim);
            rms.load_from("obs_rms", &checkpoint)?;
            Some(rms)
        } else {
            None
        };
        let env_id = checkpoint.metadata("env_id").ok().map(str::to_owned);
        let scratch = vec![0.0; actor_critic.policy.scratch_len() + obs_dim + actor_critic.kind.n_outputs() + actor_critic.kind.action_dim()];
        Ok(Policy { actor_critic, obs_rms, algo, env_id, scratch })
    }

    /// The action for raw observation `obs`: the mode when `deterministic`, else a sample.
    pub fn act<R: Rng + ?Sized>(&mut self, obs: &[f32], deterministic: bool, rng: &mut R) -> TrainResult<Action> {
        let ac = &self.actor_critic;
        let obs_dim = ac.policy.n_inputs();
        if obs.len() != obs_dim {
            return Err(TrainError::Nn(gomdp_nn::Error::BufferLength { what: "observation", expected: obs_dim, got: obs.len() }));
        }
        let (x, rest) = self.scratch.split_at_mut(obs_dim);
        let (out, rest) = rest.split_at_mut(ac.kind.n_outputs());
        let (action, scratch) = rest.split_at_mut(ac.kind.action_dim());
        match &self.obs_rms {
            Some(rms) => rms.normalize(obs, x, 10.0),
            None => x.copy_from_slice(obs),
        }
        ac.policy.forward_one(x, out, scratch)?;
        if deterministic {
            ac.mode(out, action);
        } else {
            ac.sample(out, rng, action);
        }
        Ok(ac.env_action(action))
    }
}

/// Metadata every PPO/A2C checkpoint carries so [`Policy::load`] can rebuild the networks.
pub(crate) fn save_policy_metadata(
    checkpoint: &mut Checkpoint,
    algo: &str,
    obs_dim: usize,
    net: &NetworkConfig,
    normalize_obs: bool,
    env_id: Option<&str>,
) -> TrainResult<()> {
    checkpoint.set_metadata("algo", algo);
    checkpoint.set_metadata("format_version", "1");
    checkpoint.set_metadata("obs_dim", &obs_dim.to_string());
    checkpoint.set_metadata_json("network", net)?;
    checkpoint.set_metadata("normalize_obs", if normalize_obs { "true" } else { "false" });
    if let Some(id) = env_id {
        checkpoint.set_metadata("env_id", id);
    }
    Ok(())
}

/// The checkpoint file inside an output directory.
#[must_use]
pub fn checkpoint_path(out_dir: &Path) -> PathBuf {
    out_dir.join("checkpoint.safetensors")
}

pub(crate) fn create_dir(dir: &Path) -> TrainResult<()> {
    std::fs::create_dir_all(dir).map_err(|source| TrainError::Io { path: dir.to_owned(), source })
}

pub(crate) fn write_json<T: Serialize>(path: &Path, value: &T) -> TrainResult<()> {
    let text = serde_json::to_string_pretty(value).map_err(|e| TrainError::Io { path: path.to_owned(), source: std::io::Error::other(e) })?;
    std::fs::write(path, text).map_err(|source| TrainError::Io { path: path.to_owned(), source })
}
