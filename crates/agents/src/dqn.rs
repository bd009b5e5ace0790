//! Deep Q-learning (Mnih et al. 2015) for discrete actions, written top to bottom in CleanRL's
//! manner (`vwxyzjn/cleanrl`, `cleanrl/dqn.py`), with Stable-Baselines3's options
//! (`DLR-RM/stable-baselines3`, `stable_baselines3/dqn/dqn.py`) as config fields.
//!
//! Implementation details:
//! 1. a Q network `obs -> Q(s, .)` (ReLU MLP, PyTorch's default initialisation) and a target
//!    network, updated as `target = tau Q + (1 - tau) target` every `target_network_frequency`
//!    environment steps (tau 1: a copy);
//! 2. epsilon-greedy exploration, epsilon linear from `start_e` to `end_e` over
//!    `exploration_fraction` of the run or `exploration_steps` steps, drawn per environment;
//! 3. a replay buffer; truncated transitions bootstrap from the final observation, terminated
//!    ones do not ([`crate::replay`]);
//! 4. after `learning_starts` steps, every `train_frequency` vector steps, `gradient_steps`
//!    updates on minibatches of `batch_size`: target `y = r + gamma (1 - terminated) max_a
//!    Q_target(s', a)`, loss `mean((Q(s, a) - y)^2)` (CleanRL) or the Huber loss (SB3's
//!    `smooth_l1_loss`, beta 1), Adam (eps 1e-8), the gradient clipped to a global norm (SB3 10);
//! 5. logged: `losses/td_loss`, `losses/q_values` (mean `Q(s, a)` of the minibatch) and
//!    `charts/epsilon`.

use gomdp_core::{Action, Space, VecEnv};
use gomdp_nn::{Activation, Adam, AdamConfig, Checkpoint, Mlp, Tape, clip_grad_norm};
use rand::RngExt;
use serde::{Deserialize, Serialize};

use crate::actor_critic::{EpisodeRecord, Preset, RunOptions, checkpoint_path};
use crate::deep_error::{TrainError, TrainResult};
use crate::offpolicy::{
    EnvLoop, OffPolicyCurve, OffPolicyLog, agent_rng, episode_means, forward_flops, init_rng, is_boundary,
    linear_schedule, load_rng, open_run, polyak_update, save_rng, save_run_metadata,
};
use crate::replay::{ReplayBatch, ReplayBuffer};

/// The regression loss of the TD error.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum TdLoss {
    /// `mean(d^2)` (CleanRL's `F.mse_loss`).
    Mse,
    /// `mean(d^2 / 2)` where `|d| < 1`, else `mean(|d| - 1/2)` (SB3's `F.smooth_l1_loss`).
    Huber,
}

/// DQN's hyper-parameters, CleanRL's names.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DqnConfig {
    /// Seed of the run: environments, initialisation, exploration and replay sampling.
    pub seed: u64,
    /// Environment steps to train for (all environments together).
    pub total_timesteps: u64,
    /// Adam's learning rate.
    pub learning_rate: f64,
    /// Replay buffer capacity in transitions.
    pub buffer_size: usize,
    /// Discount factor gamma.
    pub gamma: f64,
    /// Target-network update rate (1: copy the Q network).
    pub tau: f64,
    /// Environment steps between target-network updates.
    pub target_network_frequency: u64,
    /// Transitions per minibatch.
    pub batch_size: usize,
    /// Initial exploration probability.
    pub start_e: f64,
    /// Final exploration probability.
    pub end_e: f64,
    /// Fraction of `total_timesteps` over which epsilon decays (unless `exploration_steps`).
    pub exploration_fraction: f64,
    /// Environment steps over which epsilon decays, overriding the fraction (the thesis: 30k).
    pub exploration_steps: Option<u64>,
    /// Environment steps of pure exploration before the first update.
    pub learning_starts: u64,
    /// Vector steps between updates.
    pub train_frequency: u64,
    /// Gradient steps per update.
    pub gradient_steps: usize,
    /// The TD regression loss.
    pub loss: TdLoss,
    /// Global gradient-norm bound (none: no clipping).
    pub max_grad_norm: Option<f64>,
    /// Hidden layer widths of the Q network.
    pub hidden: Vec<usize>,
    /// Hidden activation.
    pub activation: Activation,
    /// Vector steps between learning-curve rows.
    pub log_frequency: u64,
}

impl DqnConfig {
    /// A library's documented defaults. `Thesis`: SB3's (the thesis ran SB3, §6.4) with epsilon
    /// linear from 1.0 to 0.01 over the first 30k steps and 0.01 after, as §6.4 describes.
    #[must_use]
    pub fn preset(preset: Preset) -> Self {
        let sb3 = DqnConfig {
            seed: 1,
            total_timesteps: 500_000,
            learning_rate: 1e-4,
            buffer_size: 1_000_000,
            gamma: 0.99,
            tau: 1.0,
            target_network_frequency: 10_000,
            batch_size: 32,
            start_e: 1.0,
            end_e: 0.05,
            exploration_fraction: 0.1,
            exploration_steps: None,
            learning_starts: 100,
            train_frequency: 4,
            gradient_steps: 1,
            loss: TdLoss::Huber,
            max_grad_norm: Some(10.0),
            hidden: vec![64, 64],
            activation: Activation::Relu,
            log_frequency: 100,
        };
        match preset {
            Preset::Sb3 => sb3,
            Preset::Thesis => DqnConfig { end_e: 0.01, exploration_steps: Some(30_000), ..sb3 },
            Preset::CleanRl => DqnConfig {
                learning_rate: 2.5e-4,
                buffer_size: 10_000,
                target_network_frequency: 500,
                batch_size: 128,
                exploration_fraction: 0.5,
                learning_starts: 10_000,
                train_frequency: 10,
                loss: TdLoss::Mse,
                max_grad_norm: None,
                hidden: vec![120, 84],
                ..sb3
            },
        }
    }

    /// Checks every field's range.
    pub fn check(&self) -> TrainResult<()> {
        let bad = |name: &'static str, value: String, reason: &'static str| Err(TrainError::InvalidConfig { name, value, reason });
        for (name, v) in [("buffer_size", self.buffer_size), ("batch_size", self.batch_size), ("gradient_steps", self.gradient_steps)] {
            if v == 0 {
                return bad(name, v.to_string(), "must be at least 1");
            }
        }
        for (name, v) in [
            ("total_timesteps", self.total_timesteps),
            ("target_network_frequency", self.target_network_frequency),
            ("train_frequency", self.train_frequency),
            ("log_frequency", self.log_frequency),
        ] {
            if v == 0 {
                return bad(name, v.to_string(), "must be at least 1");
            }
        }
        for (name, v) in [("gamma", self.gamma), ("start_e", self.start_e), ("end_e", self.end_e), ("exploration_fraction", self.exploration_fraction)] {
            if !(0.0..=1.0).contains(&v) {
                return bad(name, v.to_string(), "must lie in [0, 1]");
            }
        }
        if !(self.tau > 0.0 && self.tau <= 1.0) {
            return bad("tau", self.tau.to_string(), "must lie in (0, 1]");
        }
        if !(self.learning_rate.is_finite() && self.learning_rate >= 0.0) {
            return bad("learning_rate", self.learning_rate.to_string(), "must be finite and at least 0");
        }
        if let Some(g) = self.max_grad_norm
            && !(g.is_finite() && g > 0.0)
        {
            return bad("max_grad_norm", g.to_string(), "must be finite and positive");
        }
        Ok(())
    }

    /// Epsilon after `global_step` environment steps.
    #[must_use]
    pub fn epsilon(&self, global_step: u64) -> f64 {
        let duration = match self.exploration_steps {
            Some(n) => n as f64,
            None => self.exploration_fraction * self.total_timesteps as f64,
        };
        linear_schedule(self.start_e, self.end_e, duration, global_step as f64)
    }
}

/// `y_i = r_i + gamma (1 - terminated_i) max_a next_q[i, a]` for `next_q` of `n_actions` columns.
pub fn dqn_targets(rewards: &[f32], terminated: &[f32], next_q: &[f32], n_actions: usize, gamma: f32, out: &mut [f32]) {
    for (i, y) in out.iter_mut().enumerate() {
        let row = &next_q[i * n_actions..(i + 1) * n_actions];
        let max = row.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        *y = rewards[i] + gamma * max * (1.0 - terminated[i]);
    }
}

/// The mean TD loss of `q` (the Q values of the taken actions) against `targets`; writes
/// `dloss/dq_i` to `d_q`.
pub fn td_loss(q: &[f32], targets: &[f32], loss: TdLoss, d_q: &mut [f32]) -> f64 {
    let inv_m = 1.0 / q.len() as f32;
    let mut total = 0.0f64;
    for ((g, &q), &y) in d_q.iter_mut().zip(q).zip(targets) {
        let d = q - y;
        let (value, grad) = match loss {
            TdLoss::Mse => (d * d, 2.0 * d),
            TdLoss::Huber if d.abs() < 1.0 => (0.5 * d * d, d),
            TdLoss::Huber => (d.abs() - 0.5, d.signum()),
        };
        total += f64::from(value);
        *g = grad * inv_m;
    }
    total / q.len() as f64
}

/// The index of the largest value (the first of equal ones, as `torch.argmax`).
#[must_use]
pub fn argmax(values: &[f32]) -> usize {
    let mut best = 0;
    for (i, v) in values.iter().enumerate() {
        if *v > values[best] {
            best = i;
        }
    }
    best
}

/// What a finished DQN run returns.
#[derive(Debug, Clone)]
pub struct DqnOutcome {
    /// The trained Q network (act greedily with [`argmax`] of its output).
    pub q_network: Mlp,
    /// Every episode that ended during this invocation.
    pub episodes: Vec<EpisodeRecord>,
    /// Environment steps taken in total.
    pub global_step: u64,
    /// Seconds spent in gradient updates in this invocation.
    pub update_s: f64,
    /// Multiply-adds of the updates' matrix products, times 2.
    pub update_flops: f64,
}

/// Reusable buffers of one DQN gradient step.
#[derive(Debug, Clone, Default)]
pub struct DqnScratch {
    batch: ReplayBatch,
    tape: Tape,
    target_tape: Tape,
    targets: Vec<f32>,
    q_taken: Vec<f32>,
    d_q: Vec<f32>,
    grad_out: Vec<f32>,
    grads: Vec<f32>,
}

/// The loss of one minibatch through `q_net` against targets from `target_net`, ADDING the
/// gradient to `grads`; returns `(loss, mean Q(s, a))`.
pub fn dqn_batch_loss(
    q_net: &Mlp,
    target_net: &Mlp,
    batch: &ReplayBatch,
    gamma: f32,
    loss: TdLoss,
    grads: &mut [f32],
    scratch: &mut DqnScratch,
) -> TrainResult<(f64, f64)> {
    let m = batch.len();
    let n = q_net.n_outputs();
    scratch.targets.resize(m, 0.0);
    let next_q = target_net.forward(&batch.next_obs, m, &mut scratch.target_tape)?;
    dqn_targets(&batch.rewards, &batch.terminated, next_q, n, gamma, &mut scratch.targets);
    let q = q_net.forward(&batch.obs, m, &mut scratch.tape)?;
    scratch.q_taken.clear();
    for i in 0..m {
        let a = batch.actions[i] as usize;
        scratch.q_taken.push(q[i * n + a]);
    }
    scratch.d_q.resize(m, 0.0);
    let value = td_loss(&scratch.q_taken, &scratch.targets, loss, &mut scratch.d_q);
    scratch.grad_out.clear();
    scratch.grad_out.resize(m * n, 0.0);
    for i in 0..m {
        scratch.grad_out[i * n + batch.actions[i] as usize] = scratch.d_q[i];
    }
    q_net.backward(&mut scratch.tape, &scratch.grad_out, grads, None)?;
    let mean_q = scratch.q_taken.iter().map(|&v| f64::from(v)).sum::<f64>() / m as f64;
    Ok((value, mean_q))
}

/// The Q network's layer sizes for `obs_dim` inputs and `n_actions` outputs.
fn q_sizes(config: &DqnConfig, obs_dim: usize, n_actions: usize) -> Vec<usize> {
    let mut sizes = vec![obs_dim];
    sizes.extend(&config.hidden);
    sizes.push(n_actions);
    sizes
}

/// Column names of DQN's learning-curve metrics.
pub const DQN_METRICS: [&str; 3] = ["losses/td_loss", "losses/q_values", "charts/epsilon"];

/// Trains DQN on `envs` (built with same-step autoreset, a discrete action space); `env_id` is
/// recorded in checkpoints.
///
/// `options.checkpoint_every` and `options.stop_after` count vector steps. Each checkpoint ends
/// a segment: the environments are reset from a seed derived from the run's seed and the step,
/// in the uninterrupted and the resumed run alike, so a resumed run equals the uninterrupted
/// one bit for bit.
pub fn train(
    envs: VecEnv,
    config: &DqnConfig,
    options: &RunOptions,
    env_id: Option<&str>,
    progress: &mut dyn FnMut(&OffPolicyLog),
) -> TrainResult<DqnOutcome> {
    config.check()?;
    // Environment setup.
    let n_actions = match envs.single_action_space() {
        Space::Discrete { n } => usize::try_from(*n).map_err(|_| TrainError::Unsupported { algo: "DQN", what: format!("{n} actions") })?,
        other => {
            return Err(TrainError::Unsupported { algo: "DQN", what: format!("the action space {other} (only discrete actions)") });
        }
    };
    let mut env_loop = EnvLoop::new("DQN", envs, config.seed)?;
    let (num_envs, obs_dim) = (env_loop.num_envs, env_loop.obs_dim);

    // Networks, optimizer, replay buffer.
    let mut init = init_rng(config.seed);
    let mut q_net = Mlp::new(&q_sizes(config, obs_dim, n_actions), config.activation)?;
    q_net.init_default(&mut init);
    let mut target_net = q_net.clone();
    let mut opt = Adam::new(AdamConfig::torch(config.learning_rate), q_net.n_params())?;
    let mut rb = ReplayBuffer::new(config.buffer_size, obs_dim, 1)?;
    let mut rng = agent_rng(config.seed);

    // Resume or start.
    let mut first_step = 0u64;
    if let Some(ckpt) = open_run("dqn", config, options, |c: &DqnConfig| DqnConfig { total_timesteps: config.total_timesteps, ..c.clone() })? {
        q_net.load_from("q_network", &ckpt)?;
        target_net.load_from("target_network", &ckpt)?;
        opt.load_from("optim.q_network", &ckpt)?;
        rb.load_from("replay", &ckpt)?;
        rng = load_rng(&ckpt, "rng")?;
        first_step = ckpt.metadata_parse("vector_step")?;
        env_loop.reset_segment(first_step)?;
    }
    let mut curve = OffPolicyCurve::open(options.out_dir.as_ref().map(|d| d.join("curve.csv")).as_deref(), options.resume, &DQN_METRICS)?;

    let n_steps = config.total_timesteps.div_ceil(num_envs as u64);
    let last_step = options.stop_after.map_or(n_steps, |s| s.min(n_steps));
    let target_every = (config.target_network_frequency / num_envs as u64).max(1);
    let mut scratch = DqnScratch { grads: vec![0.0; q_net.n_params()], ..DqnScratch::default() };
    let (mut act_tape, mut actions, mut env_actions) = (Tape::new(), vec![0.0f32; num_envs], vec![Action::Discrete(0); num_envs]);
    let (mut td, mut q_mean) = (None, None);
    let (mut all_episodes, mut update_s, mut update_flops) = (Vec::new(), 0.0, 0.0);
    let started = std::time::Instant::now();
    for t in first_step..last_step {
        let global_step = t * num_envs as u64;
        // Epsilon-greedy actions.
        let epsilon = config.epsilon(global_step);
        let q = q_net.forward(&env_loop.obs, num_envs, &mut act_tape)?;
        for e in 0..num_envs {
            let a = if rng.random::<f64>() < epsilon {
                rng.random_range(0..n_actions)
            } else {
                argmax(&q[e * n_actions..(e + 1) * n_actions])
            };
            actions[e] = a as f32;
            env_actions[e] = Action::Discrete(a);
        }

        // Step and store.
        env_loop.envs.step(&env_actions)?;
        let done_steps = global_step + num_envs as u64;
        env_loop.record_episodes(done_steps);
        rb.push_vec_step(&env_loop.obs, &actions, &env_loop.envs)?;
        env_loop.advance();

        // Learn.
        if global_step > config.learning_starts {
            if t % config.train_frequency == 0 {
                let start = std::time::Instant::now();
                for _ in 0..config.gradient_steps {
                    rb.sample(config.batch_size, &mut rng, &mut scratch.batch)?;
                    let mut grads = std::mem::take(&mut scratch.grads);
                    grads.fill(0.0);
                    let batch = std::mem::take(&mut scratch.batch);
                    let (loss, mean) = dqn_batch_loss(&q_net, &target_net, &batch, config.gamma as f32, config.loss, &mut grads, &mut scratch)?;
                    scratch.batch = batch;
                    if let Some(max) = config.max_grad_norm {
                        clip_grad_norm(&mut grads, max as f32);
                    }
                    opt.step(q_net.params_mut(), &grads)?;
                    scratch.grads = grads;
                    (td, q_mean) = (Some(loss), Some(mean));
                    update_flops += 3.0 * forward_flops(q_net.sizes(), config.batch_size);
                }
                update_s += start.elapsed().as_secs_f64();
            }
            if t % target_every == 0 {
                polyak_update(target_net.params_mut(), q_net.params(), config.tau as f32);
            }
        }

        // Log.
        let step = t + 1;
        let boundary = is_boundary(options, step);
        if step % config.log_frequency == 0 || boundary || step == last_step {
            let episodes = env_loop.take_episodes();
            let (episodic_return, episodic_length) = episode_means(&episodes);
            let log = OffPolicyLog {
                algo: "dqn",
                global_step: done_steps,
                total_timesteps: config.total_timesteps,
                episodic_return,
                episodic_length,
                n_episodes: episodes.len(),
                sps: ((step - first_step) * num_envs as u64) as f64 / started.elapsed().as_secs_f64().max(1e-9),
                metrics: vec![("losses/td_loss", td), ("losses/q_values", q_mean), ("charts/epsilon", Some(epsilon))],
            };
            curve.write(&log)?;
            progress(&log);
            all_episodes.extend(episodes);
        }

        // Checkpoint.
        if let Some(dir) = &options.out_dir
            && (boundary || step == last_step)
        {
            let mut ckpt = Checkpoint::new();
            save_run_metadata(&mut ckpt, "dqn", config, step, env_id)?;
            ckpt.set_metadata("obs_dim", &obs_dim.to_string());
            ckpt.set_metadata("n_actions", &n_actions.to_string());
            q_net.save_into("q_network", &mut ckpt)?;
            target_net.save_into("target_network", &mut ckpt)?;
            opt.save_into("optim.q_network", &mut ckpt)?;
            rb.save_into("replay", &mut ckpt)?;
            save_rng(&mut ckpt, "rng", &rng);
            ckpt.save(&checkpoint_path(dir))?;
        }
        if boundary && step < last_step {
            env_loop.reset_segment(step)?;
            (td, q_mean) = (None, None);
        }
    }
    Ok(DqnOutcome { q_network: q_net, episodes: all_episodes, global_step: last_step * num_envs as u64, update_s, update_flops })
}
