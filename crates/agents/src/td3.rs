//! Twin delayed deep deterministic policy gradient (Fujimoto et al. 2018) for box actions,
//! written top to bottom in CleanRL's manner (`vwxyzjn/cleanrl`,
//! `cleanrl/td3_continuous_action.py`), with Stable-Baselines3's defaults
//! (`DLR-RM/stable-baselines3`, `stable_baselines3/td3/td3.py`) as a preset.
//!
//! Implementation details:
//! 1. a deterministic actor `a = scale tanh(mu(s)) + bias` rescaled to the box, twin critics
//!    `Q1, Q2` on `[s, a]`, and target copies of all three (ReLU MLPs, PyTorch's default init);
//! 2. before `learning_starts` steps, uniform random actions; then `a = mu(s) + N(0, (scale
//!    exploration_noise)^2)`, clipped to the box;
//! 3. every vector step, a minibatch: target policy smoothing `a' = clip(mu_target(s') +
//!    clip(N(0, policy_noise^2), -noise_clip, noise_clip) scale, low, high)`, the clipped double-Q
//!    target `y = r + gamma (1 - terminated) min(Q1_target, Q2_target)(s', a')`, loss
//!    `mean((Q1 - y)^2) + mean((Q2 - y)^2)`;
//! 4. every `policy_frequency` steps (delayed policy updates), the actor loss `-mean Q1(s,
//!    mu(s))`, whose gradient reaches the actor through the critic's input gradient `dQ/da`, and
//!    Polyak updates of the three targets with `tau`;
//! 5. logged: `losses/qf1_values`, `qf2_values`, `qf1_loss`, `qf2_loss`, `qf_loss` (the sum
//!    halved, as CleanRL logs it) and `actor_loss`.

use gomdp_core::{Action, VecEnv};
use gomdp_nn::{Activation, Adam, AdamConfig, Checkpoint, Mlp, Tape};
use rand::RngExt;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use crate::actor_critic::{EpisodeRecord, Preset, RunOptions, checkpoint_path};
use crate::deep_error::{TrainError, TrainResult};
use crate::offpolicy::{
    ActionBox, CriticScratch, EnvLoop, OffPolicyCurve, OffPolicyLog, add_action_gradient, agent_rng, default_mlp, episode_means,
    forward_flops, init_rng, is_boundary, layer_sizes, load_rng, open_run, polyak_update, save_rng, save_run_metadata,
    twin_q_values, update_critics,
};
use crate::replay::{ReplayBatch, ReplayBuffer};

/// TD3's hyper-parameters, CleanRL's names.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Td3Config {
    /// Seed of the run: environments, initialisation, exploration, noise and replay sampling.
    pub seed: u64,
    /// Environment steps to train for (all environments together).
    pub total_timesteps: u64,
    /// Adam's learning rate of the actor and the critics.
    pub learning_rate: f64,
    /// Replay buffer capacity in transitions.
    pub buffer_size: usize,
    /// Discount factor gamma.
    pub gamma: f64,
    /// Polyak rate of the target networks.
    pub tau: f64,
    /// Transitions per minibatch.
    pub batch_size: usize,
    /// Standard deviation of the exploration noise, in units of the half-width of the box.
    pub exploration_noise: f64,
    /// Environment steps of uniform random actions before the first update.
    pub learning_starts: u64,
    /// Vector steps between actor (and target) updates.
    pub policy_frequency: u64,
    /// Standard deviation of the target policy smoothing noise, in half-widths.
    pub policy_noise: f64,
    /// Bound of the smoothing noise, in half-widths.
    pub noise_clip: f64,
    /// Hidden layer widths of the actor.
    pub actor_hidden: Vec<usize>,
    /// Hidden layer widths of each critic.
    pub critic_hidden: Vec<usize>,
    /// Vector steps between learning-curve rows.
    pub log_frequency: u64,
}

impl Td3Config {
    /// A library's documented defaults. CleanRL: learning rate 3e-4, 256x256 networks, learning
    /// starts at 25k steps. SB3: learning rate 1e-3, 400x300 networks, learning starts at 100, and
    /// the exploration noise 0.1 that SB3's zoo adds (SB3 itself adds none by default).
    /// `Thesis` is SB3's.
    #[must_use]
    pub fn preset(preset: Preset) -> Self {
        let cleanrl = Td3Config {
            seed: 1,
            total_timesteps: 1_000_000,
            learning_rate: 3e-4,
            buffer_size: 1_000_000,
            gamma: 0.99,
            tau: 0.005,
            batch_size: 256,
            exploration_noise: 0.1,
            learning_starts: 25_000,
            policy_frequency: 2,
            policy_noise: 0.2,
            noise_clip: 0.5,
            actor_hidden: vec![256, 256],
            critic_hidden: vec![256, 256],
            log_frequency: 100,
        };
        match preset {
            Preset::CleanRl => cleanrl,
            Preset::Sb3 | Preset::Thesis => Td3Config {
                learning_rate: 1e-3,
                learning_starts: 100,
                actor_hidden: vec![400, 300],
                critic_hidden: vec![400, 300],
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
        for (name, v) in [("total_timesteps", self.total_timesteps), ("policy_frequency", self.policy_frequency), ("log_frequency", self.log_frequency)] {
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
        for (name, v) in [
            ("learning_rate", self.learning_rate),
            ("exploration_noise", self.exploration_noise),
            ("policy_noise", self.policy_noise),
            ("noise_clip", self.noise_clip),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(name, v.to_string(), "must be finite and at least 0");
            }
        }
        Ok(())
    }
}

/// `y_i = r_i + gamma (1 - terminated_i) min(q1_i, q2_i)`, the clipped double-Q target.
pub fn td3_targets(rewards: &[f32], terminated: &[f32], q1_next: &[f32], q2_next: &[f32], gamma: f32, out: &mut [f32]) {
    for (i, y) in out.iter_mut().enumerate() {
        *y = rewards[i] + (1.0 - terminated[i]) * gamma * q1_next[i].min(q2_next[i]);
    }
}

/// Target policy smoothing: `out = clip(target_action + clip(noise policy_noise, -noise_clip,
/// noise_clip) scale, low, high)` for rows of `scale.len()` components, `noise` standard normal.
#[allow(clippy::too_many_arguments)]
pub fn smoothed_target_actions(
    target_action: &[f32],
    noise: &[f32],
    policy_noise: f32,
    noise_clip: f32,
    scale: &[f32],
    low: &[f32],
    high: &[f32],
    out: &mut [f32],
) {
    let d = scale.len();
    for (k, o) in out.iter_mut().enumerate() {
        let j = k % d;
        let eps = (noise[k] * policy_noise).clamp(-noise_clip, noise_clip) * scale[j];
        *o = (target_action[k] + eps).clamp(low[j], high[j]);
    }
}

/// `a = scale tanh(u) + bias` of the actor's raw outputs `u`, row by row.
pub fn squash_actions(raw: &[f32], scale: &[f32], bias: &[f32], out: &mut [f32]) {
    let d = scale.len();
    for (k, (o, u)) in out.iter_mut().zip(raw).enumerate() {
        *o = scale[k % d] * u.tanh() + bias[k % d];
    }
}

/// The deterministic actor loss `-mean Q1(s, mu(s))` of `obs`, ADDING its gradient with respect
/// to the actor's parameters to `grads`.
pub fn td3_actor_loss(actor: &Mlp, qf1: &Mlp, obs: &[f32], scale: &[f32], bias: &[f32], grads: &mut [f32], scratch: &mut Td3Scratch) -> TrainResult<f64> {
    let (obs_dim, act_dim) = (actor.n_inputs(), actor.n_outputs());
    let m = obs.len() / obs_dim;
    let raw = actor.forward(obs, m, &mut scratch.actor_tape)?.to_vec();
    scratch.pi.resize(m * act_dim, 0.0);
    squash_actions(&raw, scale, bias, &mut scratch.pi);
    let critic = &mut scratch.critic;
    crate::offpolicy::concat_rows(obs, obs_dim, &scratch.pi, act_dim, &mut critic.sa);
    let q = qf1.forward(&critic.sa, m, &mut critic.tape1)?;
    let loss = -q.iter().map(|&v| f64::from(v)).sum::<f64>() / m as f64;
    let d_q = vec![-1.0 / m as f32; m];
    scratch.d_action.clear();
    scratch.d_action.resize(m * act_dim, 0.0);
    add_action_gradient(qf1, &mut critic.tape1, &d_q, act_dim, &mut critic.grads1, &mut critic.grad_in, &mut scratch.d_action)?;
    // da/du = scale (1 - tanh(u)^2).
    scratch.grad_out.clear();
    for (k, (u, g)) in raw.iter().zip(&scratch.d_action).enumerate() {
        let t = u.tanh();
        scratch.grad_out.push(g * scale[k % act_dim] * (1.0 - t * t));
    }
    actor.backward(&mut scratch.actor_tape, &scratch.grad_out, grads, None)?;
    Ok(loss)
}

/// Reusable buffers of TD3's updates.
#[derive(Debug, Clone, Default)]
pub struct Td3Scratch {
    batch: ReplayBatch,
    actor_tape: Tape,
    target_tape: Tape,
    critic: CriticScratch,
    noise: Vec<f32>,
    next_actions: Vec<f32>,
    targets: Vec<f32>,
    pi: Vec<f32>,
    d_action: Vec<f32>,
    grad_out: Vec<f32>,
    grads: Vec<f32>,
}

/// What a finished TD3 run returns.
#[derive(Debug, Clone)]
pub struct Td3Outcome {
    /// The trained actor (raw outputs; the action is [`squash_actions`] of them).
    pub actor: Mlp,
    /// The first critic.
    pub qf1: Mlp,
    /// The second critic.
    pub qf2: Mlp,
    /// Every episode that ended during this invocation.
    pub episodes: Vec<EpisodeRecord>,
    /// Environment steps taken in total.
    pub global_step: u64,
    /// Seconds spent in gradient updates in this invocation.
    pub update_s: f64,
    /// Multiply-adds of the updates' matrix products, times 2.
    pub update_flops: f64,
}

/// Column names of TD3's learning-curve metrics.
pub const TD3_METRICS: [&str; 6] =
    ["losses/qf1_values", "losses/qf2_values", "losses/qf1_loss", "losses/qf2_loss", "losses/qf_loss", "losses/actor_loss"];

/// Trains TD3 on `envs` (built with same-step autoreset, a bounded box action space); `env_id`
/// is recorded in checkpoints. Checkpoints and resuming work as in [`crate::dqn::train`].
pub fn train(
    envs: VecEnv,
    config: &Td3Config,
    options: &RunOptions,
    env_id: Option<&str>,
    progress: &mut dyn FnMut(&OffPolicyLog),
) -> TrainResult<Td3Outcome> {
    config.check()?;
    // Environment setup.
    let bounds = ActionBox::from_space("TD3", envs.single_action_space())?;
    let mut env_loop = EnvLoop::new("TD3", envs, config.seed)?;
    let (num_envs, obs_dim, act_dim) = (env_loop.num_envs, env_loop.obs_dim, bounds.dim());

    // Networks, optimizers, replay buffer.
    let mut init = init_rng(config.seed);
    let mut actor = default_mlp(&layer_sizes(obs_dim, &config.actor_hidden, act_dim), Activation::Relu, &mut init)?;
    let critic_sizes = layer_sizes(obs_dim + act_dim, &config.critic_hidden, 1);
    let mut qf1 = default_mlp(&critic_sizes, Activation::Relu, &mut init)?;
    let mut qf2 = default_mlp(&critic_sizes, Activation::Relu, &mut init)?;
    let (mut actor_target, mut qf1_target, mut qf2_target) = (actor.clone(), qf1.clone(), qf2.clone());
    let adam = AdamConfig::torch(config.learning_rate);
    let mut opt_actor = Adam::new(adam, actor.n_params())?;
    let mut opt_q1 = Adam::new(adam, qf1.n_params())?;
    let mut opt_q2 = Adam::new(adam, qf2.n_params())?;
    let mut rb = ReplayBuffer::new(config.buffer_size, obs_dim, act_dim)?;
    let mut rng = agent_rng(config.seed);

    // Resume or start.
    let mut first_step = 0u64;
    if let Some(ckpt) = open_run("td3", config, options, |c: &Td3Config| Td3Config { total_timesteps: config.total_timesteps, ..c.clone() })? {
        for (net, name) in [(&mut actor, "actor"), (&mut actor_target, "actor_target"), (&mut qf1, "qf1"), (&mut qf2, "qf2"), (&mut qf1_target, "qf1_target"), (&mut qf2_target, "qf2_target")] {
            net.load_from(name, &ckpt)?;
        }
        opt_actor.load_from("optim.actor", &ckpt)?;
        opt_q1.load_from("optim.qf1", &ckpt)?;
        opt_q2.load_from("optim.qf2", &ckpt)?;
        rb.load_from("replay", &ckpt)?;
        rng = load_rng(&ckpt, "rng")?;
        first_step = ckpt.metadata_parse("vector_step")?;
        env_loop.reset_segment(first_step)?;
    }
    let mut curve = OffPolicyCurve::open(options.out_dir.as_ref().map(|d| d.join("curve.csv")).as_deref(), options.resume, &TD3_METRICS)?;

    let n_steps = config.total_timesteps.div_ceil(num_envs as u64);
    let last_step = options.stop_after.map_or(n_steps, |s| s.min(n_steps));
    let mut scratch = Td3Scratch::default();
    let (mut act_tape, mut actions, mut env_actions) = (Tape::new(), vec![0.0f32; num_envs * act_dim], vec![Action::Continuous(Vec::new()); num_envs]);
    let (mut critic_stats, mut actor_loss) = (None, None);
    let (mut all_episodes, mut update_s, mut update_flops) = (Vec::new(), 0.0, 0.0);
    let started = std::time::Instant::now();
    for t in first_step..last_step {
        let global_step = t * num_envs as u64;
        // Actions: uniform before learning starts, then the actor plus Gaussian noise.
        if global_step < config.learning_starts {
            for (k, a) in actions.iter_mut().enumerate() {
                let j = k % act_dim;
                *a = rng.random_range(bounds.low[j]..=bounds.high[j]);
            }
        } else {
            let raw = actor.forward(&env_loop.obs, num_envs, &mut act_tape)?;
            squash_actions(raw, &bounds.scale, &bounds.bias, &mut actions);
            for (k, a) in actions.iter_mut().enumerate() {
                let j = k % act_dim;
                let z: f32 = rng.sample(StandardNormal);
                *a = (*a + z * bounds.scale[j] * config.exploration_noise as f32).clamp(bounds.low[j], bounds.high[j]);
            }
        }
        for (e, a) in env_actions.iter_mut().enumerate() {
            *a = Action::Continuous(actions[e * act_dim..(e + 1) * act_dim].to_vec());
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
            // Critic target with smoothed target actions.
            scratch.noise.clear();
            for _ in 0..m * act_dim {
                scratch.noise.push(rng.sample(StandardNormal));
            }
            let raw_next = actor_target.forward(&scratch.batch.next_obs, m, &mut scratch.target_tape)?;
            let mut target_action = vec![0.0f32; m * act_dim];
            squash_actions(raw_next, &bounds.scale, &bounds.bias, &mut target_action);
            scratch.next_actions.resize(m * act_dim, 0.0);
            smoothed_target_actions(
                &target_action,
                &scratch.noise,
                config.policy_noise as f32,
                config.noise_clip as f32,
                &bounds.scale,
                &bounds.low,
                &bounds.high,
                &mut scratch.next_actions,
            );
            twin_q_values(&qf1_target, &qf2_target, &scratch.batch.next_obs, obs_dim, &scratch.next_actions, act_dim, &mut scratch.critic)?;
            scratch.targets.resize(m, 0.0);
            td3_targets(&scratch.batch.rewards, &scratch.batch.terminated, &scratch.critic.q1, &scratch.critic.q2, config.gamma as f32, &mut scratch.targets);
            let batch = std::mem::take(&mut scratch.batch);
            let stats = update_critics(&mut qf1, &mut qf2, &mut opt_q1, &mut opt_q2, &batch.obs, &batch.actions, &scratch.targets, (obs_dim, act_dim), 1.0, &mut scratch.critic)?;
            critic_stats = Some(stats);
            update_flops += forward_flops(actor.sizes(), m) + 2.0 * forward_flops(&critic_sizes, m) + 6.0 * forward_flops(&critic_sizes, m);

            // Delayed actor and target updates.
            if t % config.policy_frequency == 0 {
                let mut grads = std::mem::take(&mut scratch.grads);
                grads.clear();
                grads.resize(actor.n_params(), 0.0);
                actor_loss = Some(td3_actor_loss(&actor, &qf1, &batch.obs, &bounds.scale, &bounds.bias, &mut grads, &mut scratch)?);
                opt_actor.step(actor.params_mut(), &grads)?;
                scratch.grads = grads;
                let tau = config.tau as f32;
                polyak_update(actor_target.params_mut(), actor.params(), tau);
                polyak_update(qf1_target.params_mut(), qf1.params(), tau);
                polyak_update(qf2_target.params_mut(), qf2.params(), tau);
                update_flops += 3.0 * forward_flops(actor.sizes(), m) + 3.0 * forward_flops(&critic_sizes, m);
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
                algo: "td3",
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
            save_run_metadata(&mut ckpt, "td3", config, step, env_id)?;
            ckpt.set_metadata("obs_dim", &obs_dim.to_string());
            ckpt.set_metadata("action_dim", &bounds.dim().to_string());
            ckpt.insert_tensor("action_low", &[bounds.dim()], &bounds.low)?;
            ckpt.insert_tensor("action_high", &[bounds.dim()], &bounds.high)?;
            for (net, name) in [(&actor, "actor"), (&actor_target, "actor_target"), (&qf1, "qf1"), (&qf2, "qf2"), (&qf1_target, "qf1_target"), (&qf2_target, "qf2_target")] {
                net.save_into(name, &mut ckpt)?;
            }
            opt_actor.save_into("optim.actor", &mut ckpt)?;
            opt_q1.save_into("optim.qf1", &mut ckpt)?;
            opt_q2.save_into("optim.qf2", &mut ckpt)?;
            rb.save_into("replay", &mut ckpt)?;
            save_rng(&mut ckpt, "rng", &rng);
            ckpt.save(&checkpoint_path(dir))?;
        }
        if boundary && step < last_step {
            env_loop.reset_segment(step)?;
            (critic_stats, actor_loss) = (None, None);
        }
    }
    Ok(Td3Outcome { actor, qf1, qf2, episodes: all_episodes, global_step: last_step * num_envs as u64, update_s, update_flops })
}
