//! Soft actor-critic (Haarnoja et al. 2018, with automatic entropy tuning) for box actions,
//! written top to bottom in CleanRL's manner (`vwxyzjn/cleanrl`,
//! `cleanrl/sac_continuous_action.py`), with Stable-Baselines3's defaults
//! (`DLR-RM/stable-baselines3`, `stable_baselines3/sac/sac.py`) as a preset.
//!
//! Implementation details:
//! 1. a Gaussian actor whose network outputs the mean and a raw log standard deviation per
//!    action component, the log-std bounded (CleanRL: `-5 + 3.5 (tanh(raw) + 1)`; SB3: clamped to
//!    [-20, 2]), twin critics `Q1, Q2` on `[s, a]` and their Polyak-averaged targets (ReLU MLPs,
//!    PyTorch's default init);
//! 2. reparameterised, tanh-squashed actions `a = scale tanh(mean + std eps) + bias`, eps
//!    standard normal, with the change-of-variables correction
//!    `log pi(a|s) = sum_j [log N(x_j; mean_j, std_j) - log(k_j (1 - tanh(x_j)^2) + 1e-6)]`,
//!    `k = scale` (CleanRL: the density of the box action) or `k = 1` (SB3: of the `[-1, 1]` one);
//! 3. before `learning_starts` steps, uniform random actions;
//! 4. every vector step, a minibatch: the soft target
//!    `y = r + gamma (1 - terminated) (min(Q1_target, Q2_target)(s', a') - alpha log pi(a'|s'))`
//!    with `a'` drawn from the actor at `s'`, loss `c (mean((Q1 - y)^2) + mean((Q2 - y)^2))`, c 1
//!    (CleanRL) or 1/2 (SB3);
//! 5. every `policy_frequency` steps, `policy_frequency` actor updates (CleanRL's compensation
//!    for the delay) of `mean(alpha log pi(a|s) - min(Q1, Q2)(s, a))`, the critic's input
//!    gradient `dQ/da` carrying the gradient into the actor, each followed by an entropy
//!    temperature step on a fresh sample: CleanRL's `mean(-alpha (log pi + target_entropy))`
//!    or SB3's `mean(-log(alpha) (log pi + target_entropy))`, target entropy `-dim(A)`;
//! 6. every `target_network_frequency` steps, Polyak updates of the critic targets with `tau`;
//! 7. logged: `losses/qf1_values`, `qf2_values`, `qf1_loss`, `qf2_loss`, `qf_loss` (the sum
//!    halved, as CleanRL logs it), `actor_loss`, `alpha`, `alpha_loss`.
//!
//! Where the libraries differ in order (SB3 takes the temperature step before the critic step),
//! this file follows CleanRL.

use gomdp_core::{Action, VecEnv};
use gomdp_nn::{Activation, Adam, AdamConfig, Checkpoint, Mlp, Tape};
use rand::{Rng, RngExt};
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use crate::actor_critic::{EpisodeRecord, Preset, RunOptions, checkpoint_path};
use crate::deep_error::{TrainError, TrainResult};
use crate::offpolicy::{
    ActionBox, CriticScratch, EnvLoop, OffPolicyCurve, OffPolicyLog, add_action_gradient, agent_rng, default_mlp,
    episode_means, forward_flops, init_rng, is_boundary, layer_sizes, load_rng, open_run, polyak_update, save_rng,
    save_run_metadata, twin_q_values, update_critics,
};
use crate::replay::{ReplayBatch, ReplayBuffer};

/// `ln(2 pi) / 2`.
const HALF_LN_2PI: f32 = 0.918_938_5;

/// How the actor's raw log-std output is bounded.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum LogStdBound {
    /// `min + (max - min) (tanh(raw) + 1) / 2` (CleanRL: -5, 2).
    Tanh {
        /// Lower bound.
        min: f32,
        /// Upper bound.
        max: f32,
    },
    /// `clamp(raw, min, max)` (SB3: -20, 2).
    Clamp {
        /// Lower bound.
        min: f32,
        /// Upper bound.
        max: f32,
    },
}

impl LogStdBound {
    /// The bounded log-std and its derivative with respect to `raw`.
    #[must_use]
    pub fn apply(self, raw: f32) -> (f32, f32) {
        match self {
            LogStdBound::Tanh { min, max } => {
                let t = raw.tanh();
                (min + 0.5 * (max - min) * (t + 1.0), 0.5 * (max - min) * (1.0 - t * t))
            }
            LogStdBound::Clamp { min, max } => {
                if raw < min {
                    (min, 0.0)
                } else if raw > max {
                    (max, 0.0)
                } else {
                    (raw, 1.0)
                }
            }
        }
    }
}

/// The squashed Gaussian's settings: the log-std bound and the units of the tanh correction.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Squash {
    /// How the raw log-std output is bounded.
    pub bound: LogStdBound,
    /// Measure the density in the environment's action units, `log(scale (1 - y^2) + 1e-6)`
    /// (CleanRL), rather than in `[-1, 1]`, `log(1 - y^2 + 1e-6)` (SB3); the two differ by
    /// `sum log(scale)`, which shifts the entropy the temperature aims at.
    pub env_units: bool,
}

/// The temperature's loss.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum AlphaLoss {
    /// `mean(-alpha (log pi + target_entropy))`, differentiated through `alpha = exp(log_alpha)` (CleanRL).
    Alpha,
    /// `mean(-log_alpha (log pi + target_entropy))` (SB3).
    LogAlpha,
}

/// SAC's hyper-parameters, CleanRL's names.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SacConfig {
    /// Seed of the run: environments, initialisation, exploration, sampling and replay.
    pub seed: u64,
    /// Environment steps to train for (all environments together).
    pub total_timesteps: u64,
    /// Replay buffer capacity in transitions.
    pub buffer_size: usize,
    /// Discount factor gamma.
    pub gamma: f64,
    /// Polyak rate of the target critics.
    pub tau: f64,
    /// Transitions per minibatch.
    pub batch_size: usize,
    /// Environment steps of uniform random actions before the first update.
    pub learning_starts: u64,
    /// Adam's learning rate of the actor.
    pub policy_lr: f64,
    /// Adam's learning rate of the critics and of the temperature.
    pub q_lr: f64,
    /// Vector steps between actor updates (each time, this many updates).
    pub policy_frequency: u64,
    /// Vector steps between target-critic updates.
    pub target_network_frequency: u64,
    /// The entropy temperature: fixed when `autotune` is off, else its initial value.
    pub alpha: f64,
    /// Tune the temperature towards `target_entropy`.
    pub autotune: bool,
    /// Target entropy (none: `-dim(A)`).
    pub target_entropy: Option<f64>,
    /// Which temperature loss.
    pub alpha_loss: AlphaLoss,
    /// The log-std bound and the units of the tanh correction.
    pub squash: Squash,
    /// Halve the twin critic loss (SB3).
    pub half_critic_loss: bool,
    /// Hidden layer widths of the actor and of each critic.
    pub hidden: Vec<usize>,
    /// Vector steps between learning-curve rows.
    pub log_frequency: u64,
}

impl SacConfig {
    /// A library's documented defaults. CleanRL: policy lr 3e-4, q lr 1e-3, learning starts at 5k
    /// steps, actor updated twice every second step. SB3: lr 3e-4 everywhere, learning starts at
    /// 100, actor updated every step, the halved critic loss and the log-alpha loss. Both: 256x256,
    /// batch 256, tau 0.005, buffer 1M, initial alpha 1 tuned towards `-dim(A)`. `Thesis` is SB3's.
    #[must_use]
    pub fn preset(preset: Preset) -> Self {
        let cleanrl = SacConfig {
            seed: 1,
            total_timesteps: 1_000_000,
            buffer_size: 1_000_000,
            gamma: 0.99,
            tau: 0.005,
            batch_size: 256,
            learning_starts: 5_000,
            policy_lr: 3e-4,
            q_lr: 1e-3,
            policy_frequency: 2,
            target_network_frequency: 1,
            alpha: 1.0,
            autotune: true,
            target_entropy: None,
            alpha_loss: AlphaLoss::Alpha,
            squash: Squash { bound: LogStdBound::Tanh { min: -5.0, max: 2.0 }, env_units: true },
            half_critic_loss: false,
            hidden: vec![256, 256],
            log_frequency: 100,
        };
        match preset {
            Preset::CleanRl => cleanrl,
            Preset::Sb3 | Preset::Thesis => SacConfig {
                learning_starts: 100,
                q_lr: 3e-4,
                policy_frequency: 1,
                alpha_loss: AlphaLoss::LogAlpha,
                squash: Squash { bound: LogStdBound::Clamp { min: -20.0, max: 2.0 }, env_units: false },
                half_critic_loss: true,
                ..cleanrl
            },
        }
    }

    /// Checks every field's range.
    pub fn check(&self) -> TrainResult<()> {
        let bad = |name: &'static str, value: String, reason: &'static str| Err(TrainError::InvalidConfig { name, value, reason });
        for (name, v) in [("buffer_size", self.buffer_size), ("batch_size", self.batch_size)] {
            if v == 0 {
                return bad(name, v.to_string(), "must be at least 1");
            }
        }
        for (name, v) in [
            ("total_timesteps", self.total_timesteps),
            ("policy_frequency", self.policy_frequency),
            ("target_network_frequency", self.target_network_frequency),
            ("log_frequency", self.log_frequency),
        ] {
            if v == 0 {
                return bad(name, v.to_string(), "must be at least 1");
            }
        }
        if !(0.0..=1.0).contains(&self.gamma) {
            return bad("gamma", self.gamma.to_string(), "must lie in [0, 1]");
        }
        if !(self.tau > 0.0 && self.tau <= 1.0) {
            return bad("tau", self.tau.to_string(), "must lie in (0, 1]");
        }
        for (name, v) in [("policy_lr", self.policy_lr), ("q_lr", self.q_lr)] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(name, v.to_string(), "must be finite and at least 0");
            }
        }
        if !(self.alpha.is_finite() && self.alpha > 0.0) {
            return bad("alpha", self.alpha.to_string(), "must be finite and positive");
        }
        let (LogStdBound::Tanh { min, max } | LogStdBound::Clamp { min, max }) = self.squash.bound;
        if !(min.is_finite() && max.is_finite() && min < max) {
            return bad("log_std_bound", format!("[{min}, {max}]"), "must be finite with min < max");
        }
        Ok(())
    }
}

/// Draws the squashed Gaussian action of one row: `out` holds the actor's `2 d` outputs (means,
/// then raw log-stds), `eps` `d` standard-normal draws; writes `a = scale tanh(mean + std eps) +
/// bias` to `action` and returns `log pi(a|s)` with the tanh correction.
#[must_use]
pub fn squashed_gaussian(out: &[f32], eps: &[f32], scale: &[f32], bias: &[f32], squash: Squash, action: &mut [f32]) -> f32 {
    let bound = squash.bound;
    let d = eps.len();
    let mut log_prob = 0.0f32;
    for j in 0..d {
        let (log_std, _) = bound.apply(out[d + j]);
        let x = out[j] + log_std.exp() * eps[j];
        let y = x.tanh();
        action[j] = scale[j] * y + bias[j];
        let k = if squash.env_units { scale[j] } else { 1.0 };
        log_prob += -0.5 * eps[j] * eps[j] - log_std - HALF_LN_2PI - (k * (1.0 - y * y) + 1e-6).ln();
    }
    log_prob
}

/// ADDS to `grad_out` (the row's `2 d` actor outputs) the gradient of
/// `L = sum_j d_action_j a_j + d_log_prob log pi(a|s)` through [`squashed_gaussian`] with the
/// same noise: the reparameterised path `x = mean + std eps`.
pub fn squashed_gaussian_grad(out: &[f32], eps: &[f32], scale: &[f32], squash: Squash, d_action: &[f32], d_log_prob: f32, grad_out: &mut [f32]) {
    let (d, bound) = (eps.len(), squash.bound);
    for j in 0..d {
        let (log_std, d_log_std_d_raw) = bound.apply(out[d + j]);
        let std = log_std.exp();
        let x = out[j] + std * eps[j];
        let y = x.tanh();
        let one_minus_y2 = 1.0 - y * y;
        let k = if squash.env_units { scale[j] } else { 1.0 };
        let c = k * one_minus_y2 + 1e-6;
        // dL/dx: through a = scale tanh(x) + bias and through -log(k (1 - tanh(x)^2) + 1e-6).
        let d_x = d_action[j] * scale[j] * one_minus_y2 + d_log_prob * 2.0 * k * y * one_minus_y2 / c;
        grad_out[j] += d_x;
        // dx/dlog_std = std eps; log N(x) = -eps^2/2 - log_std - ln(2 pi)/2 contributes -1.
        grad_out[d + j] += (d_x * std * eps[j] - d_log_prob) * d_log_std_d_raw;
    }
}

/// `y_i = r_i + gamma (1 - terminated_i) (min(q1_i, q2_i) - alpha next_log_prob_i)`, the soft
/// clipped double-Q target.
#[allow(clippy::too_many_arguments)]
pub fn sac_targets(rewards: &[f32], terminated: &[f32], q1_next: &[f32], q2_next: &[f32], next_log_prob: &[f32], alpha: f32, gamma: f32, out: &mut [f32]) {
    for (i, y) in out.iter_mut().enumerate() {
        *y = rewards[i] + (1.0 - terminated[i]) * gamma * (q1_next[i].min(q2_next[i]) - alpha * next_log_prob[i]);
    }
}

/// The actor loss `mean(alpha log_prob - min(q1, q2))`; writes its derivatives with respect to
/// each row's log-probability and the two critics' values.
pub fn sac_actor_objective(log_prob: &[f32], q1: &[f32], q2: &[f32], alpha: f32, d_log_prob: &mut [f32], d_q1: &mut [f32], d_q2: &mut [f32]) -> f64 {
    let m = log_prob.len();
    let inv_m = 1.0 / m as f32;
    let mut total = 0.0f64;
    for i in 0..m {
        let first = q1[i] <= q2[i];
        let min = if first { q1[i] } else { q2[i] };
        total += f64::from(alpha * log_prob[i] - min);
        d_log_prob[i] = alpha * inv_m;
        d_q1[i] = if first { -inv_m } else { 0.0 };
        d_q2[i] = if first { 0.0 } else { -inv_m };
    }
    total / m as f64
}

/// The temperature loss and its derivative with respect to `log_alpha`.
#[must_use]
pub fn alpha_loss(log_alpha: f32, log_prob: &[f32], target_entropy: f32, kind: AlphaLoss) -> (f64, f32) {
    let m = log_prob.len() as f64;
    let mean_gap = log_prob.iter().map(|&lp| f64::from(lp + target_entropy)).sum::<f64>() / m;
    match kind {
        AlphaLoss::Alpha => {
            let alpha = f64::from(log_alpha.exp());
            (-alpha * mean_gap, (-alpha * mean_gap) as f32)
        }
        AlphaLoss::LogAlpha => (-f64::from(log_alpha) * mean_gap, -mean_gap as f32),
    }
}

/// Reusable buffers of SAC's updates.
#[derive(Debug, Clone, Default)]
pub struct SacScratch {
    batch: ReplayBatch,
    actor_tape: Tape,
    critic: CriticScratch,
    eps: Vec<f32>,
    actions: Vec<f32>,
    log_prob: Vec<f32>,
    targets: Vec<f32>,
    d_log_prob: Vec<f32>,
    d_q1: Vec<f32>,
    d_q2: Vec<f32>,
    d_action: Vec<f32>,
    grad_out: Vec<f32>,
    grads: Vec<f32>,
    grad_in2: Vec<f32>,
}

/// Samples actions and log-probabilities for every row of `obs` from `actor` with noise `eps`
/// (`m x d`), into `actions` and `log_prob`; the actor's pass stays on `tape`.
#[allow(clippy::too_many_arguments)]
fn sample_batch(actor: &Mlp, obs: &[f32], eps: &[f32], bounds: &ActionBox, squash: Squash, tape: &mut Tape, actions: &mut Vec<f32>, log_prob: &mut Vec<f32>) -> TrainResult<()> {
    let d = bounds.dim();
    let m = eps.len() / d;
    let out = actor.forward(obs, m, tape)?;
    actions.resize(m * d, 0.0);
    log_prob.resize(m, 0.0);
    for i in 0..m {
        log_prob[i] = squashed_gaussian(&out[i * 2 * d..(i + 1) * 2 * d], &eps[i * d..(i + 1) * d], &bounds.scale, &bounds.bias, squash, &mut actions[i * d..(i + 1) * d]);
    }
    Ok(())
}

fn draw_normal<R: Rng + ?Sized>(rng: &mut R, n: usize, out: &mut Vec<f32>) {
    out.clear();
    for _ in 0..n {
        out.push(rng.sample(StandardNormal));
    }
}

/// The actor loss of `obs` with noise `eps` (`m x d`), ADDING its gradient with respect to the
/// actor's parameters to `grads`; returns the loss and the log-probabilities' mean.
#[allow(clippy::too_many_arguments)]
pub fn sac_actor_loss(
    actor: &Mlp,
    qf1: &Mlp,
    qf2: &Mlp,
    obs: &[f32],
    eps: &[f32],
    low: &[f32],
    high: &[f32],
    squash: Squash,
    alpha: f32,
    grads: &mut [f32],
    scratch: &mut SacScratch,
) -> TrainResult<f64> {
    let bounds = ActionBox::from_space("SAC", &gomdp_core::Space::Box { low: low.iter().map(|&v| f64::from(v)).collect(), high: high.iter().map(|&v| f64::from(v)).collect() })?;
    actor_loss_with(actor, qf1, qf2, obs, eps, &bounds, squash, alpha, grads, scratch)
}

#[allow(clippy::too_many_arguments)]
fn actor_loss_with(
    actor: &Mlp,
    qf1: &Mlp,
    qf2: &Mlp,
    obs: &[f32],
    eps: &[f32],
    bounds: &ActionBox,
    squash: Squash,
    alpha: f32,
    grads: &mut [f32],
    scratch: &mut SacScratch,
) -> TrainResult<f64> {
    let (obs_dim, d) = (actor.n_inputs(), bounds.dim());
    let m = eps.len() / d;
    sample_batch(actor, obs, eps, bounds, squash, &mut scratch.actor_tape, &mut scratch.actions, &mut scratch.log_prob)?;
    let out = scratch.actor_tape.output().to_vec();
    twin_q_values(qf1, qf2, obs, obs_dim, &scratch.actions, d, &mut scratch.critic)?;
    for buf in [&mut scratch.d_log_prob, &mut scratch.d_q1, &mut scratch.d_q2] {
        buf.resize(m, 0.0);
    }
    let loss = sac_actor_objective(&scratch.log_prob, &scratch.critic.q1, &scratch.critic.q2, alpha, &mut scratch.d_log_prob, &mut scratch.d_q1, &mut scratch.d_q2);
    scratch.d_action.clear();
    scratch.d_action.resize(m * d, 0.0);
    let critic = &mut scratch.critic;
    add_action_gradient(qf1, &mut critic.tape1, &scratch.d_q1, d, &mut critic.grads1, &mut critic.grad_in, &mut scratch.d_action)?;
    add_action_gradient(qf2, &mut critic.tape2, &scratch.d_q2, d, &mut critic.grads2, &mut scratch.grad_in2, &mut scratch.d_action)?;
    scratch.grad_out.clear();
    scratch.grad_out.resize(m * 2 * d, 0.0);
    for i in 0..m {
        squashed_gaussian_grad(
            &out[i * 2 * d..(i + 1) * 2 * d],
            &eps[i * d..(i + 1) * d],
            &bounds.scale,
            squash,
            &scratch.d_action[i * d..(i + 1) * d],
            scratch.d_log_prob[i],
            &mut scratch.grad_out[i * 2 * d..(i + 1) * 2 * d],
        );
    }
    actor.backward(&mut scratch.actor_tape, &scratch.grad_out, grads, None)?;
    Ok(loss)
}

/// What a finished SAC run returns.
#[derive(Debug, Clone)]
pub struct SacOutcome {
    /// The trained actor (means, then raw log-stds; act deterministically with
    /// `scale tanh(mean) + bias`).
    pub actor: Mlp,
    /// The first critic.
    pub qf1: Mlp,
    /// The second critic.
    pub qf2: Mlp,
    /// The final temperature.
    pub alpha: f64,
    /// Every episode that ended during this invocation.
    pub episodes: Vec<EpisodeRecord>,
    /// Environment steps taken in total.
    pub global_step: u64,
    /// Seconds spent in gradient updates in this invocation.
    pub update_s: f64,
    /// Multiply-adds of the updates' matrix products, times 2.
    pub update_flops: f64,
}

/// Column names of SAC's learning-curve metrics.
pub const SAC_METRICS: [&str; 8] = [
    "losses/qf1_values",
    "losses/qf2_values",
    "losses/qf1_loss",
    "losses/qf2_loss",
    "losses/qf_loss",
    "losses/actor_loss",
    "losses/alpha",
    "losses/alpha_loss",
];

/// Trains SAC on `envs` (built with same-step autoreset, a bounded box action space); `env_id`
/// is recorded in checkpoints. Checkpoints and resuming work as in [`crate::dqn::train`].
pub fn train(
    envs: VecEnv,
    config: &SacConfig,
    options: &RunOptions,
    env_id: Option<&str>,
    progress: &mut dyn FnMut(&OffPolicyLog),
) -> TrainResult<SacOutcome> {
    config.check()?;
    // Environment setup.
    let bounds = ActionBox::from_space("SAC", envs.single_action_space())?;
    let mut env_loop = EnvLoop::new("SAC", envs, config.seed)?;
    let (num_envs, obs_dim, d) = (env_loop.num_envs, env_loop.obs_dim, bounds.dim());
    let target_entropy = config.target_entropy.unwrap_or(-(d as f64)) as f32;

    // Networks, optimizers, temperature, replay buffer.
    let mut init = init_rng(config.seed);
    let actor_sizes = layer_sizes(obs_dim, &config.hidden, 2 * d);
    let mut actor = default_mlp(&actor_sizes, Activation::Relu, &mut init)?;
    let critic_sizes = layer_sizes(obs_dim + d, &config.hidden, 1);
    let mut qf1 = default_mlp(&critic_sizes, Activation::Relu, &mut init)?;
    let mut qf2 = default_mlp(&critic_sizes, Activation::Relu, &mut init)?;
    let (mut qf1_target, mut qf2_target) = (qf1.clone(), qf2.clone());
    let mut opt_actor = Adam::new(AdamConfig::torch(config.policy_lr), actor.n_params())?;
    let mut opt_q1 = Adam::new(AdamConfig::torch(config.q_lr), qf1.n_params())?;
    let mut opt_q2 = Adam::new(AdamConfig::torch(config.q_lr), qf2.n_params())?;
    let mut log_alpha = [config.alpha.ln() as f32];
    let mut opt_alpha = Adam::new(AdamConfig::torch(config.q_lr), 1)?;
    let mut rb = ReplayBuffer::new(config.buffer_size, obs_dim, d)?;
    let mut rng = agent_rng(config.seed);

    // Resume or start.
    let mut first_step = 0u64;
    if let Some(ckpt) = open_run("sac", config, options, |c: &SacConfig| SacConfig { total_timesteps: config.total_timesteps, ..c.clone() })? {
        for (net, name) in [(&mut actor, "actor"), (&mut qf1, "qf1"), (&mut qf2, "qf2"), (&mut qf1_target, "qf1_target"), (&mut qf2_target, "qf2_target")] {
            net.load_from(name, &ckpt)?;
        }
        opt_actor.load_from("optim.actor", &ckpt)?;
        opt_q1.load_from("optim.qf1", &ckpt)?;
        opt_q2.load_from("optim.qf2", &ckpt)?;
        opt_alpha.load_from("optim.log_alpha", &ckpt)?;
        log_alpha.copy_from_slice(ckpt.tensor("log_alpha", &[1])?);
        rb.load_from("replay", &ckpt)?;
        rng = load_rng(&ckpt, "rng")?;
        first_step = ckpt.metadata_parse("vector_step")?;
        env_loop.reset_segment(first_step)?;
    }
    let mut alpha = if config.autotune { log_alpha[0].exp() } else { config.alpha as f32 };
    let mut curve = OffPolicyCurve::open(options.out_dir.as_ref().map(|d| d.join("curve.csv")).as_deref(), options.resume, &SAC_METRICS)?;

    let n_steps = config.total_timesteps.div_ceil(num_envs as u64);
    let last_step = options.stop_after.map_or(n_steps, |s| s.min(n_steps));
    let mut scratch = SacScratch::default();
    let (mut act_tape, mut act_eps, mut act_logp) = (Tape::new(), Vec::new(), Vec::new());
    let (mut actions, mut env_actions) = (vec![0.0f32; num_envs * d], vec![Action::Continuous(Vec::new()); num_envs]);
    let (mut critic_stats, mut actor_loss, mut last_alpha_loss) = (None, None, None);
    let (mut all_episodes, mut update_s, mut update_flops) = (Vec::new(), 0.0, 0.0);
    let started = std::time::Instant::now();
    for t in first_step..last_step {
        let global_step = t * num_envs as u64;
        // Actions: uniform before learning starts, then samples of the actor.
        if global_step < config.learning_starts {
            for (k, a) in actions.iter_mut().enumerate() {
                let j = k % d;
                *a = rng.random_range(bounds.low[j]..=bounds.high[j]);
            }
        } else {
            draw_normal(&mut rng, num_envs * d, &mut act_eps);
            sample_batch(&actor, &env_loop.obs, &act_eps, &bounds, config.squash, &mut act_tape, &mut actions, &mut act_logp)?;
        }
        for (e, a) in env_actions.iter_mut().enumerate() {
            *a = Action::Continuous(actions[e * d..(e + 1) * d].to_vec());
        }

        // Step and store.
        env_loop.envs.step(&env_actions)?;
        let done_steps = global_step + num_envs as u64;
        env_loop.record_episodes(done_steps);
        rb.push_vec_step(&env_loop.obs, &actions, &env_loop.envs)?;
        env_loop.advance();

        // Learn.
        if global_step > config.learning_starts {
            let start = std::time::Instant::now();
            let m = config.batch_size;
            rb.sample(m, &mut rng, &mut scratch.batch)?;
            let batch = std::mem::take(&mut scratch.batch);
            // Soft critic target from the actor's sample at s'.
            draw_normal(&mut rng, m * d, &mut scratch.eps);
            sample_batch(&actor, &batch.next_obs, &scratch.eps, &bounds, config.squash, &mut scratch.actor_tape, &mut scratch.actions, &mut scratch.log_prob)?;
            twin_q_values(&qf1_target, &qf2_target, &batch.next_obs, obs_dim, &scratch.actions, d, &mut scratch.critic)?;
            scratch.targets.resize(m, 0.0);
            sac_targets(&batch.rewards, &batch.terminated, &scratch.critic.q1, &scratch.critic.q2, &scratch.log_prob, alpha, config.gamma as f32, &mut scratch.targets);
            let scale = if config.half_critic_loss { 0.5 } else { 1.0 };
            let targets = std::mem::take(&mut scratch.targets);
            critic_stats = Some(update_critics(&mut qf1, &mut qf2, &mut opt_q1, &mut opt_q2, &batch.obs, &batch.actions, &targets, (obs_dim, d), scale, &mut scratch.critic)?);
            scratch.targets = targets;
            update_flops += forward_flops(&actor_sizes, m) + 2.0 * forward_flops(&critic_sizes, m) + 6.0 * forward_flops(&critic_sizes, m);

            // Actor and temperature.
            if t % config.policy_frequency == 0 {
                for _ in 0..config.policy_frequency {
                    draw_normal(&mut rng, m * d, &mut scratch.eps);
                    let eps = std::mem::take(&mut scratch.eps);
                    let mut grads = std::mem::take(&mut scratch.grads);
                    grads.clear();
                    grads.resize(actor.n_params(), 0.0);
                    actor_loss = Some(actor_loss_with(&actor, &qf1, &qf2, &batch.obs, &eps, &bounds, config.squash, alpha, &mut grads, &mut scratch)?);
                    opt_actor.step(actor.params_mut(), &grads)?;
                    (scratch.grads, scratch.eps) = (grads, eps);
                    update_flops += 3.0 * forward_flops(&actor_sizes, m) + 6.0 * forward_flops(&critic_sizes, m);
                    if config.autotune {
                        draw_normal(&mut rng, m * d, &mut scratch.eps);
                        let eps = std::mem::take(&mut scratch.eps);
                        sample_batch(&actor, &batch.obs, &eps, &bounds, config.squash, &mut scratch.actor_tape, &mut scratch.actions, &mut scratch.log_prob)?;
                        scratch.eps = eps;
                        let (loss, grad) = alpha_loss(log_alpha[0], &scratch.log_prob, target_entropy, config.alpha_loss);
                        opt_alpha.step(&mut log_alpha, &[grad])?;
                        alpha = log_alpha[0].exp();
                        last_alpha_loss = Some(loss);
                        update_flops += forward_flops(&actor_sizes, m);
                    }
                }
            }
            if t % config.target_network_frequency == 0 {
                polyak_update(qf1_target.params_mut(), qf1.params(), config.tau as f32);
                polyak_update(qf2_target.params_mut(), qf2.params(), config.tau as f32);
            }
            scratch.batch = batch;
            update_s += start.elapsed().as_secs_f64();
        }

        // Log.
        let step = t + 1;
        let boundary = is_boundary(options, step);
        if step % config.log_frequency == 0 || boundary || step == last_step {
            let episodes = env_loop.take_episodes();
            let (episodic_return, episodic_length) = episode_means(&episodes);
            let c = critic_stats;
            let log = OffPolicyLog {
                algo: "sac",
                global_step: done_steps,
                total_timesteps: config.total_timesteps,
                episodic_return,
                episodic_length,
                n_episodes: episodes.len(),
                sps: ((step - first_step) * num_envs as u64) as f64 / started.elapsed().as_secs_f64().max(1e-9),
                metrics: vec![
                    ("losses/qf1_values", c.map(|c| c.q1_mean)),
                    ("losses/qf2_values", c.map(|c| c.q2_mean)),
                    ("losses/qf1_loss", c.map(|c| c.q1_loss)),
                    ("losses/qf2_loss", c.map(|c| c.q2_loss)),
                    ("losses/qf_loss", c.map(|c| (c.q1_loss + c.q2_loss) / 2.0)),
                    ("losses/actor_loss", actor_loss),
                    ("losses/alpha", Some(f64::from(alpha))),
                    ("losses/alpha_loss", last_alpha_loss),
                ],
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
            save_run_metadata(&mut ckpt, "sac", config, step, env_id)?;
            ckpt.set_metadata("obs_dim", &obs_dim.to_string());
            ckpt.set_metadata("action_dim", &bounds.dim().to_string());
            ckpt.insert_tensor("action_low", &[bounds.dim()], &bounds.low)?;
            ckpt.insert_tensor("action_high", &[bounds.dim()], &bounds.high)?;
            for (net, name) in [(&actor, "actor"), (&qf1, "qf1"), (&qf2, "qf2"), (&qf1_target, "qf1_target"), (&qf2_target, "qf2_target")] {
                net.save_into(name, &mut ckpt)?;
            }
            opt_actor.save_into("optim.actor", &mut ckpt)?;
            opt_q1.save_into("optim.qf1", &mut ckpt)?;
            opt_q2.save_into("optim.qf2", &mut ckpt)?;
            opt_alpha.save_into("optim.log_alpha", &mut ckpt)?;
            ckpt.insert_tensor("log_alpha", &[1], &log_alpha)?;
            rb.save_into("replay", &mut ckpt)?;
            save_rng(&mut ckpt, "rng", &rng);
            ckpt.save(&checkpoint_path(dir))?;
        }
        if boundary && step < last_step {
            env_loop.reset_segment(step)?;
            (critic_stats, actor_loss, last_alpha_loss) = (None, None, None);
        }
    }
    Ok(SacOutcome { actor, qf1, qf2, alpha: f64::from(alpha), episodes: all_episodes, global_step: last_step * num_envs as u64, update_s, update_flops })
}

/// The deterministic action `scale tanh(mean) + bias` of an actor's outputs for one row.
pub fn sac_mean_action(out: &[f32], low: &[f32], high: &[f32], action: &mut [f32]) {
    for j in 0..action.len() {
        let (scale, bias) = ((high[j] - low[j]) / 2.0, (high[j] + low[j]) / 2.0);
        action[j] = scale * out[j].tanh() + bias;
    }
}
