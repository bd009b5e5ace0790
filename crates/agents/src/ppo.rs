//! Proximal policy optimisation (Schulman et al. 2017) with the clipped surrogate of thesis
//! eqs. (4.7)-(4.8), the value loss of eq. (4.10) and the entropy bonus of eqs. (4.11)-(4.12),
//! written top to bottom in CleanRL's manner (`vwxyzjn/cleanrl`, `cleanrl/ppo.py`).
//!
//! Implementation details, each as CleanRL and SB3 do it:
//! 1. separate policy and value MLPs, orthogonal initialisation (gains sqrt(2), 0.01, 1);
//! 2. Adam with eps 1e-5, optionally a learning rate annealed linearly to 0 over the iterations;
//! 3. same-step autoreset; truncation either bootstraps with gamma V(final observation) added to
//!    the reward (SB3) or ends the episode like a termination (CleanRL);
//! 4. GAE: `delta = r + gamma V' (1 - d') - V`, `A = delta + gamma lambda (1 - d') A'`,
//!    `returns = A + V`;
//! 5. `update_epochs` passes over the shuffled batch in minibatches, advantages normalised per
//!    minibatch with the unbiased std plus 1e-8;
//! 6. policy loss `mean(max(-A r, -A clip(r, 1 - eps, 1 + eps)))` (eq. 4.8 negated);
//! 7. value loss `mean((V - R)^2)` (eq. 4.10; CleanRL halves it), optionally clipped as CleanRL
//!    does: `max((V - R)^2, (V_old + clip(V - V_old, -eps, eps) - R)^2)`;
//! 8. loss `policy - c2 entropy + c1 value` (eq. 4.11 negated, minimised);
//! 9. the gradient of all parameters clipped to a global L2 norm;
//! 10. logged: `approx_kl = mean((r - 1) - log r)`, `old_approx_kl = mean(-log r)`, the clip
//!     fraction `mean(|r - 1| > eps)` and the explained variance.
//!
//! Deviation: entropy in eq. (4.12) is printed as `sum pi log pi`; the bonus uses the entropy
//! `-sum pi log pi`, as every implementation (and the thesis's intent, a bonus for exploring) does.

use gomdp_core::{VecEnv, derive_seed};
use gomdp_nn::{Adam, AdamConfig, Checkpoint, Tape, clip_grad_norm_multi};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::actor_critic::{
    ActionKind, ActorCritic, CurveWriter, Grads, INIT_STREAM, IterationLog, NetworkConfig, Preset, Rollout, RolloutConfig,
    RunOptions, Runner, Timing, TrainOutcome, checkpoint_path, create_dir, explained_variance, gae, save_policy_metadata,
    train_flops, write_json,
};
use crate::deep_error::{TrainError, TrainResult};

/// PPO's hyper-parameters, CleanRL's names.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PpoConfig {
    /// Seed of the run: environments, initialisation, sampling and shuffling.
    pub seed: u64,
    /// Environment steps to train for (all environments together).
    pub total_timesteps: u64,
    /// Adam's learning rate (the initial one when annealed).
    pub learning_rate: f64,
    /// Anneal the learning rate linearly to 0 over the iterations (CleanRL).
    pub anneal_lr: bool,
    /// Steps per environment per rollout (SB3 `n_steps`).
    pub num_steps: usize,
    /// Discount factor gamma.
    pub gamma: f64,
    /// GAE lambda.
    pub gae_lambda: f64,
    /// Samples per minibatch (SB3 `batch_size`); the last minibatch of an epoch may be smaller.
    pub minibatch_size: usize,
    /// Passes over the batch per update (SB3 `n_epochs`).
    pub update_epochs: usize,
    /// Normalise advantages per minibatch.
    pub norm_adv: bool,
    /// Surrogate clipping epsilon.
    pub clip_coef: f64,
    /// Clip the value loss with `clip_coef` around the old values (CleanRL).
    pub clip_vloss: bool,
    /// Entropy coefficient c2.
    pub ent_coef: f64,
    /// Value-loss coefficient c1.
    pub vf_coef: f64,
    /// Halve the squared error in the value loss (CleanRL's `0.5 * mean`; SB3 and eq. 4.10 do not).
    pub half_value_loss: bool,
    /// Global gradient-norm bound.
    pub max_grad_norm: f64,
    /// Adam's epsilon (both libraries: 1e-5).
    pub adam_eps: f64,
    /// Bootstrap truncated episodes with gamma V(final observation) (SB3) instead of treating
    /// truncation as the end (CleanRL).
    pub bootstrap_truncation: bool,
    /// Normalise observations with running statistics, clipped to +-10.
    pub normalize_obs: bool,
    /// Normalise rewards by the running std of the discounted return, clipped to +-10.
    pub normalize_reward: bool,
    /// Network shapes.
    pub network: NetworkConfig,
}

impl PpoConfig {
    /// A library's documented defaults for `num_envs` environments (`continuous`: a box action
    /// space, for which CleanRL's `ppo_continuous_action.py` settings apply).
    #[must_use]
    pub fn preset(preset: Preset, num_envs: usize, continuous: bool) -> Self {
        let network = NetworkConfig { hidden: vec![64, 64], activation: gomdp_nn::Activation::Tanh, ortho_init: true, log_std_init: 0.0 };
        let sb3 = PpoConfig {
            seed: 1,
            total_timesteps: 500_000,
            learning_rate: 3e-4,
            anneal_lr: false,
            num_steps: 2048,
            gamma: 0.99,
            gae_lambda: 0.95,
            minibatch_size: 64,
            update_epochs: 10,
            norm_adv: true,
            clip_coef: 0.2,
            clip_vloss: false,
            ent_coef: 0.0,
            vf_coef: 0.5,
            half_value_loss: false,
            max_grad_norm: 0.5,
            adam_eps: 1e-5,
            bootstrap_truncation: true,
            normalize_obs: false,
            normalize_reward: false,
            network,
        };
        match preset {
            Preset::Sb3 => sb3,
            Preset::Thesis => PpoConfig { learning_rate: 2.5e-4, minibatch_size: 128, ent_coef: 0.01, ..sb3 },
            Preset::CleanRl if continuous => PpoConfig {
                anneal_lr: true,
                minibatch_size: (2048 * num_envs / 32).max(1),
                clip_vloss: true,
                half_value_loss: true,
                bootstrap_truncation: false,
                normalize_obs: true,
                normalize_reward: true,
                ..sb3
            },
            Preset::CleanRl => PpoConfig {
                learning_rate: 2.5e-4,
                anneal_lr: true,
                num_steps: 128,
                minibatch_size: (128 * num_envs / 4).max(1),
                update_epochs: 4,
                clip_vloss: true,
                ent_coef: 0.01,
                half_value_loss: true,
                bootstrap_truncation: false,
                ..sb3
            },
        }
    }

    /// Checks every field's range.
    pub fn check(&self) -> TrainResult<()> {
        let bad = |name: &'static str, value: String, reason: &'static str| Err(TrainError::InvalidConfig { name, value, reason });
        for (name, v) in [("num_steps", self.num_steps), ("minibatch_size", self.minibatch_size), ("update_epochs", self.update_epochs)] {
            if v == 0 {
                return bad(name, v.to_string(), "must be at least 1");
            }
        }
        if !(0.0..=1.0).contains(&self.gamma) {
            return bad("gamma", self.gamma.to_string(), "must lie in [0, 1]");
        }
        if !(0.0..=1.0).contains(&self.gae_lambda) {
            return bad("gae_lambda", self.gae_lambda.to_string(), "must lie in [0, 1]");
        }
        for (name, v) in [
            ("learning_rate", self.learning_rate),
            ("clip_coef", self.clip_coef),
            ("ent_coef", self.ent_coef),
            ("vf_coef", self.vf_coef),
            ("max_grad_norm", self.max_grad_norm),
            ("adam_eps", self.adam_eps),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(name, v.to_string(), "must be finite and at least 0");
            }
        }
        if self.total_timesteps == 0 {
            return bad("total_timesteps", "0".into(), "must be at least 1");
        }
        Ok(())
    }

    fn loss_config(&self) -> PpoLossConfig {
        PpoLossConfig {
            norm_adv: self.norm_adv,
            clip_coef: self.clip_coef as f32,
            clip_vloss: self.clip_vloss,
            ent_coef: self.ent_coef as f32,
            vf_coef: self.vf_coef as f32,
            half_value_loss: self.half_value_loss,
        }
    }
}

/// The loss-relevant part of [`PpoConfig`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PpoLossConfig {
    /// Normalise the advantages of the minibatch.
    pub norm_adv: bool,
    /// Clipping epsilon.
    pub clip_coef: f32,
    /// Clip the value loss.
    pub clip_vloss: bool,
    /// Entropy coefficient c2.
    pub ent_coef: f32,
    /// Value coefficient c1.
    pub vf_coef: f32,
    /// Halve the squared error.
    pub half_value_loss: bool,
}

/// One minibatch's loss and diagnostics.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PpoLoss {
    /// `policy_loss - c2 entropy + c1 value_loss`.
    pub loss: f64,
    /// Clipped surrogate, negated.
    pub policy_loss: f64,
    /// Value loss (with the half and the clipping when configured).
    pub value_loss: f64,
    /// Mean entropy.
    pub entropy: f64,
    /// `mean(-log r)`.
    pub old_approx_kl: f64,
    /// `mean((r - 1) - log r)`.
    pub approx_kl: f64,
    /// `mean(|r - 1| > eps)`.
    pub clipfrac: f64,
}

/// The PPO loss of a minibatch from per-sample quantities, and its gradients with respect to
/// each sample's new log-probability, new value and entropy (written to the `d_*` slices).
#[allow(clippy::too_many_arguments)]
pub fn ppo_loss(
    new_logprob: &[f32],
    old_logprob: &[f32],
    advantages: &[f32],
    new_value: &[f32],
    old_value: &[f32],
    returns: &[f32],
    entropy: &[f32],
    cfg: &PpoLossConfig,
    d_logprob: &mut [f32],
    d_value: &mut [f32],
    d_entropy: &mut [f32],
) -> PpoLoss {
    let m = new_logprob.len();
    let inv_m = 1.0 / m as f32;
    let (adv_mean, adv_scale) = if cfg.norm_adv {
        let mean = advantages.iter().map(|&a| f64::from(a)).sum::<f64>() / m as f64;
        let var = advantages.iter().map(|&a| (f64::from(a) - mean).powi(2)).sum::<f64>() / (m as f64 - 1.0).max(1.0);
        (mean as f32, 1.0 / (var.sqrt() as f32 + 1e-8))
    } else {
        (0.0, 1.0)
    };
    let eps = cfg.clip_coef;
    let value_scale = if cfg.half_value_loss { 0.5 } else { 1.0 };
    let mut out = PpoLoss::default();
    for i in 0..m {
        let log_ratio = new_logprob[i] - old_logprob[i];
        let ratio = log_ratio.exp();
        out.old_approx_kl += f64::from(-log_ratio);
        out.approx_kl += f64::from((ratio - 1.0) - log_ratio);
        out.clipfrac += if (ratio - 1.0).abs() > eps { 1.0 } else { 0.0 };
        let adv = (advantages[i] - adv_mean) * adv_scale;
        let pg1 = -adv * ratio;
        let pg2 = -adv * ratio.clamp(1.0 - eps, 1.0 + eps);
        out.policy_loss += f64::from(pg1.max(pg2));
        // d/dlogp of the chosen branch: the unclipped one carries -A r, a clipped one 0.
        d_logprob[i] = if pg1 >= pg2 { -adv * ratio * inv_m } else { 0.0 };

        let err = new_value[i] - returns[i];
        let (sq, grad) = if cfg.clip_vloss {
            let delta = new_value[i] - old_value[i];
            let clipped = old_value[i] + delta.clamp(-eps, eps);
            let err_c = clipped - returns[i];
            if err * err >= err_c * err_c {
                (err * err, 2.0 * err)
            } else {
                (err_c * err_c, if delta.abs() < eps { 2.0 * err_c } else { 0.0 })
            }
        } else {
            (err * err, 2.0 * err)
        };
        out.value_loss += f64::from(sq);
        d_value[i] = cfg.vf_coef * value_scale * grad * inv_m;
        out.entropy += f64::from(entropy[i]);
        d_entropy[i] = -cfg.ent_coef * inv_m;
    }
    let mf = m as f64;
    out.policy_loss /= mf;
    out.value_loss = out.value_loss / mf * f64::from(value_scale);
    out.entropy /= mf;
    out.old_approx_kl /= mf;
    out.approx_kl /= mf;
    out.clipfrac /= mf;
    out.loss = out.policy_loss - f64::from(cfg.ent_coef) * out.entropy + f64::from(cfg.vf_coef) * out.value_loss;
    out
}

/// A minibatch gathered from the rollout storage.
#[derive(Debug, Clone, Default)]
pub struct Minibatch {
    /// Observations, `m x obs_dim`.
    pub obs: Vec<f32>,
    /// Stored actions, `m x action_dim`.
    pub actions: Vec<f32>,
    /// Log-probabilities at collection.
    pub old_logprob: Vec<f32>,
    /// GAE advantages.
    pub advantages: Vec<f32>,
    /// Value targets.
    pub returns: Vec<f32>,
    /// Values at collection.
    pub old_value: Vec<f32>,
}

/// Reusable buffers of [`minibatch_loss`].
#[derive(Debug, Clone, Default)]
pub struct LossScratch {
    tape_policy: Tape,
    tape_value: Tape,
    new_logprob: Vec<f32>,
    entropy: Vec<f32>,
    d_logprob: Vec<f32>,
    d_value: Vec<f32>,
    d_entropy: Vec<f32>,
    grad_out: Vec<f32>,
}

/// The PPO loss of `mb` through the networks, ADDING its gradients to `grads`.
pub fn minibatch_loss(ac: &ActorCritic, mb: &Minibatch, cfg: &PpoLossConfig, grads: &mut Grads, scratch: &mut LossScratch) -> TrainResult<PpoLoss> {
    let m = mb.old_logprob.len();
    let (n_out, act_dim) = (ac.kind.n_outputs(), ac.kind.action_dim());
    let out = ac.policy.forward(&mb.obs, m, &mut scratch.tape_policy)?;
    let new_value = ac.value.forward(&mb.obs, m, &mut scratch.tape_value)?;
    for buf in [&mut scratch.new_logprob, &mut scratch.entropy, &mut scratch.d_logprob, &mut scratch.d_value, &mut scratch.d_entropy] {
        buf.resize(m, 0.0);
    }
    for i in 0..m {
        let (lp, ent) = ac.log_prob_entropy(&out[i * n_out..(i + 1) * n_out], &mb.actions[i * act_dim..(i + 1) * act_dim]);
        scratch.new_logprob[i] = lp;
        scratch.entropy[i] = ent;
    }
    let loss = ppo_loss(
        &scratch.new_logprob,
        &mb.old_logprob,
        &mb.advantages,
        new_value,
        &mb.old_value,
        &mb.returns,
        &scratch.entropy,
        cfg,
        &mut scratch.d_logprob,
        &mut scratch.d_value,
        &mut scratch.d_entropy,
    );
    scratch.grad_out.clear();
    scratch.grad_out.resize(m * n_out, 0.0);
    for i in 0..m {
        ac.grad_row(
            &out[i * n_out..(i + 1) * n_out],
            &mb.actions[i * act_dim..(i + 1) * act_dim],
            scratch.d_logprob[i],
            scratch.d_entropy[i],
            &mut scratch.grad_out[i * n_out..(i + 1) * n_out],
            &mut grads.log_std,
        );
    }
    ac.policy.backward(&mut scratch.tape_policy, &scratch.grad_out, &mut grads.policy, None)?;
    ac.value.backward(&mut scratch.tape_value, &scratch.d_value, &mut grads.value, None)?;
    Ok(loss)
}

/// Trains PPO on `envs` (built with same-step autoreset); `env_id` is recorded in checkpoints.
///
/// Progress goes to `progress` once per iteration; with `options.out_dir` the learning curve is
/// written to `curve.csv` row by row, the config to `config.json` before the first step, and
/// checkpoints to `checkpoint.safetensors`.
pub fn train(
    envs: VecEnv,
    config: &PpoConfig,
    options: &RunOptions,
    env_id: Option<&str>,
    progress: &mut dyn FnMut(&IterationLog),
) -> TrainResult<TrainOutcome> {
    config.check()?;
    // Seeding and environment setup.
    let kind = ActionKind::from_space(envs.single_action_space())?;
    let obs_dim = envs.single_observation_space().flat_dim();
    let rollout = RolloutConfig {
        num_steps: config.num_steps,
        gamma: config.gamma,
        bootstrap_truncation: config.bootstrap_truncation,
        normalize_obs: config.normalize_obs,
        normalize_reward: config.normalize_reward,
    };
    let mut runner = Runner::new("PPO", envs, &kind, &rollout, config.seed)?;
    let mut init_rng = ChaCha8Rng::seed_from_u64(derive_seed(config.seed, INIT_STREAM));
    let mut ac = ActorCritic::new(obs_dim, kind, &config.network, &mut init_rng)?;
    let adam = AdamConfig { lr: config.learning_rate, beta1: 0.9, beta2: 0.999, eps: config.adam_eps };
    let mut opt_policy = Adam::new(adam, ac.policy.n_params())?;
    let mut opt_value = Adam::new(adam, ac.value.n_params())?;
    let mut opt_log_std = Adam::new(adam, ac.log_std.len())?;

    // Storage.
    let num_envs = runner.num_envs;
    let batch_size = config.num_steps * num_envs;
    let n_iterations = config.total_timesteps.div_ceil(batch_size as u64);
    let mut buf = Rollout::new(config.num_steps, num_envs, obs_dim, ac.kind.action_dim());
    let mut grads = Grads::zeros(&ac);
    let mut mb = Minibatch::default();
    let mut scratch = LossScratch::default();
    let mut indices: Vec<usize> = (0..batch_size).collect();
    let loss_cfg = config.loss_config();

    // Resume or start.
    let mut first_iteration = 1;
    if let Some(dir) = &options.out_dir {
        create_dir(dir)?;
    }
    if options.resume {
        let dir = options.out_dir.as_deref().ok_or_else(|| TrainError::Checkpoint("resume needs an output directory".into()))?;
        let ckpt = Checkpoint::load(&checkpoint_path(dir))?;
        if ckpt.metadata("algo")? != "ppo" {
            return Err(TrainError::Checkpoint(format!("it was written by {}, not ppo", ckpt.metadata("algo")?)));
        }
        let stored: PpoConfig = ckpt.metadata_json("config")?;
        if (PpoConfig { total_timesteps: config.total_timesteps, ..stored.clone() }) != *config {
            return Err(TrainError::Checkpoint("its config differs from this run's (only total_timesteps may change)".into()));
        }
        let iteration: u64 = ckpt.metadata_parse("iteration")?;
        ac.load_from(&ckpt)?;
        opt_policy.load_from("optim.policy", &ckpt)?;
        opt_value.load_from("optim.value", &ckpt)?;
        opt_log_std.load_from("optim.log_std", &ckpt)?;
        runner.load_from(&ckpt, iteration)?;
        first_iteration = iteration + 1;
    } else if let Some(dir) = &options.out_dir {
        write_json(&dir.join("config.json"), config)?;
    }
    let mut curve = CurveWriter::open(options.out_dir.as_ref().map(|d| d.join("curve.csv")).as_deref(), options.resume)?;
    if let (Some(every), Some(stop)) = (options.checkpoint_every, options.stop_after)
        && (every == 0 || stop % every != 0)
    {
        return Err(TrainError::InvalidConfig { name: "stop_after", value: stop.to_string(), reason: "must be a multiple of checkpoint_every" });
    }

    let started = std::time::Instant::now();
    let steps_at_start = runner.global_step;
    let mut timing = Timing::default();
    let mut all_episodes = Vec::new();
    let last_iteration = options.stop_after.map_or(n_iterations, |s| s.min(n_iterations));
    for iteration in first_iteration..=last_iteration {
        // Learning-rate annealing.
        let lr = if config.anneal_lr {
            (1.0 - (iteration - 1) as f64 / n_iterations as f64) * config.learning_rate
        } else {
            config.learning_rate
        };
        for opt in [&mut opt_policy, &mut opt_value, &mut opt_log_std] {
            opt.set_lr(lr)?;
        }

        // Rollout.
        let mut episodes = Vec::new();
        runner.collect(&ac, &mut buf, &rollout, &mut episodes, &mut timing)?;

        // Advantages.
        let next_value = runner.next_values(&ac)?;
        gae(
            &buf.rewards,
            &buf.values,
            &buf.dones,
            &next_value,
            &runner.next_done,
            config.gamma as f32,
            config.gae_lambda as f32,
            &mut buf.advantages,
            &mut buf.returns,
        );

        // Update.
        let start = std::time::Instant::now();
        let (act_dim, mut last, mut clipfracs, mut n_minibatches) = (ac.kind.action_dim(), PpoLoss::default(), 0.0, 0usize);
        // As CleanRL: the index list starts in order each iteration and is reshuffled each epoch.
        for (k, i) in indices.iter_mut().enumerate() {
            *i = k;
        }
        for _epoch in 0..config.update_epochs {
            indices.shuffle(&mut runner.rng);
            for chunk in indices.chunks(config.minibatch_size) {
                gather(&buf, chunk, obs_dim, act_dim, &mut mb);
                grads.fill_zero();
                last = minibatch_loss(&ac, &mb, &loss_cfg, &mut grads, &mut scratch)?;
                clipfracs += last.clipfrac;
                n_minibatches += 1;
                clip_grad_norm_multi(&mut [&mut grads.policy, &mut grads.value, &mut grads.log_std], config.max_grad_norm as f32);
                opt_policy.step(ac.policy.params_mut(), &grads.policy)?;
                opt_value.step(ac.value.params_mut(), &grads.value)?;
                opt_log_std.step(&mut ac.log_std, &grads.log_std)?;
                timing.update_flops += train_flops(&ac.policy, chunk.len()) + train_flops(&ac.value, chunk.len());
            }
        }
        timing.update_s += start.elapsed().as_secs_f64();

        // Log.
        let n_ep = episodes.len();
        let mean = |f: &dyn Fn(&crate::actor_critic::EpisodeRecord) -> f64| (n_ep > 0).then(|| episodes.iter().map(f).sum::<f64>() / n_ep as f64);
        let log = IterationLog {
            iteration,
            n_iterations,
            global_step: runner.global_step,
            episodic_return: mean(&|e| e.episodic_return),
            episodic_length: mean(&|e| e.episodic_length as f64),
            n_episodes: n_ep,
            sps: (runner.global_step - steps_at_start) as f64 / started.elapsed().as_secs_f64().max(1e-9),
            learning_rate: lr,
            value_loss: last.value_loss,
            policy_loss: last.policy_loss,
            entropy: last.entropy,
            old_approx_kl: Some(last.old_approx_kl),
            approx_kl: Some(last.approx_kl),
            clipfrac: Some(clipfracs / n_minibatches.max(1) as f64),
            explained_variance: explained_variance(&buf.values, &buf.returns),
            timing,
        };
        curve.write(&log)?;
        progress(&log);
        all_episodes.extend(episodes);

        // Checkpoint.
        let boundary = options.checkpoint_every.is_some_and(|k| k > 0 && iteration % k == 0);
        if let Some(dir) = &options.out_dir
            && (boundary || iteration == last_iteration)
        {
            let mut ckpt = Checkpoint::new();
            save_policy_metadata(&mut ckpt, "ppo", obs_dim, &config.network, config.normalize_obs, env_id)?;
            ckpt.set_metadata_json("config", config)?;
            ckpt.set_metadata("iteration", &iteration.to_string());
            ac.save_into(&mut ckpt)?;
            opt_policy.save_into("optim.policy", &mut ckpt)?;
            opt_value.save_into("optim.value", &mut ckpt)?;
            opt_log_std.save_into("optim.log_std", &mut ckpt)?;
            runner.save_into(&mut ckpt)?;
            ckpt.save(&checkpoint_path(dir))?;
        }
        if boundary && iteration < last_iteration {
            runner.reset_segment(iteration)?;
        }
    }
    Ok(TrainOutcome { obs_rms: runner.obs_rms.clone(), actor_critic: ac, episodes: all_episodes, global_step: runner.global_step, timing })
}

/// Copies the rows `chunk` of the rollout storage into `mb`.
pub(crate) fn gather(buf: &Rollout, chunk: &[usize], obs_dim: usize, act_dim: usize, mb: &mut Minibatch) {
    mb.obs.clear();
    mb.actions.clear();
    mb.old_logprob.clear();
    mb.advantages.clear();
    mb.returns.clear();
    mb.old_value.clear();
    for &i in chunk {
        mb.obs.extend_from_slice(&buf.obs[i * obs_dim..(i + 1) * obs_dim]);
        mb.actions.extend_from_slice(&buf.actions[i * act_dim..(i + 1) * act_dim]);
        mb.old_logprob.push(buf.logprobs[i]);
        mb.advantages.push(buf.advantages[i]);
        mb.returns.push(buf.returns[i]);
        mb.old_value.push(buf.values[i]);
    }
}
