//! Advantage actor-critic (Mnih et al. 2016, synchronous), with Stable-Baselines3's semantics
//! (`DLR-RM/stable-baselines3`, `stable_baselines3/a2c/a2c.py`), written top to bottom like
//! [`crate::ppo`].
//!
//! Implementation details:
//! 1. separate policy and value MLPs (64, 64, tanh), orthogonal initialisation;
//! 2. rollouts of `num_steps` (5) steps per environment, GAE with lambda 1 (n-step returns);
//! 3. one gradient step per rollout on the whole batch: loss
//!    `-mean(A log pi(a|s)) - c2 mean(H) + c1 mean((V - R)^2)` (SB3's `F.mse_loss`, not halved);
//! 4. PyTorch's RMSprop with alpha 0.99 and eps 1e-5, gradient norm clipped to 0.5;
//! 5. advantages not normalised unless asked; truncation bootstrapped as SB3 does.

use gomdp_core::{VecEnv, derive_seed};
use gomdp_nn::{Checkpoint, RmsProp, RmsPropConfig, Tape, clip_grad_norm_multi};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::actor_critic::{
    ActionKind, ActorCritic, CurveWriter, EpisodeRecord, Grads, INIT_STREAM, IterationLog, NetworkConfig, Preset, Rollout,
    RolloutConfig, RunOptions, Runner, Timing, TrainOutcome, checkpoint_path, create_dir, explained_variance, gae,
    save_policy_metadata, train_flops, write_json,
};
use crate::deep_error::{TrainError, TrainResult};
use crate::ppo::{Minibatch, gather};

/// A2C's hyper-parameters, SB3's meaning with CleanRL-style names.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct A2cConfig {
    /// Seed of the run.
    pub seed: u64,
    /// Environment steps to train for (all environments together).
    pub total_timesteps: u64,
    /// RMSprop's learning rate (the initial one when annealed).
    pub learning_rate: f64,
    /// Anneal the learning rate linearly to 0 over the iterations.
    pub anneal_lr: bool,
    /// Steps per environment per update (SB3 `n_steps`).
    pub num_steps: usize,
    /// Discount factor gamma.
    pub gamma: f64,
    /// GAE lambda (1: plain n-step returns).
    pub gae_lambda: f64,
    /// Normalise the batch's advantages (mean 0, unbiased std 1).
    pub norm_adv: bool,
    /// Entropy coefficient.
    pub ent_coef: f64,
    /// Value-loss coefficient.
    pub vf_coef: f64,
    /// Global gradient-norm bound.
    pub max_grad_norm: f64,
    /// RMSprop's smoothing constant alpha.
    pub rms_prop_alpha: f64,
    /// RMSprop's epsilon.
    pub rms_prop_eps: f64,
    /// Bootstrap truncated episodes with gamma V(final observation) (SB3).
    pub bootstrap_truncation: bool,
    /// Normalise observations with running statistics, clipped to +-10.
    pub normalize_obs: bool,
    /// Normalise rewards by the running std of the discounted return, clipped to +-10.
    pub normalize_reward: bool,
    /// Network shapes.
    pub network: NetworkConfig,
}

impl A2cConfig {
    /// SB3's defaults. CleanRL has no A2C: its preset is SB3's with truncation treated as an
    /// episode end, CleanRL's convention; the thesis ran SB3's A2C.
    #[must_use]
    pub fn preset(preset: Preset) -> Self {
        let sb3 = A2cConfig {
            seed: 1,
            total_timesteps: 500_000,
            learning_rate: 7e-4,
            anneal_lr: false,
            num_steps: 5,
            gamma: 0.99,
            gae_lambda: 1.0,
            norm_adv: false,
            ent_coef: 0.0,
            vf_coef: 0.5,
            max_grad_norm: 0.5,
            rms_prop_alpha: 0.99,
            rms_prop_eps: 1e-5,
            bootstrap_truncation: true,
            normalize_obs: false,
            normalize_reward: false,
            network: NetworkConfig { hidden: vec![64, 64], activation: gomdp_nn::Activation::Tanh, ortho_init: true, log_std_init: 0.0 },
        };
        match preset {
            Preset::Sb3 | Preset::Thesis => sb3,
            Preset::CleanRl => A2cConfig { bootstrap_truncation: false, ..sb3 },
        }
    }

    /// Checks every field's range.
    pub fn check(&self) -> TrainResult<()> {
        let bad = |name: &'static str, value: String, reason: &'static str| Err(TrainError::InvalidConfig { name, value, reason });
        if self.num_steps == 0 {
            return bad("num_steps", "0".into(), "must be at least 1");
        }
        if self.total_timesteps == 0 {
            return bad("total_timesteps", "0".into(), "must be at least 1");
        }
        for (name, v) in [("gamma", self.gamma), ("gae_lambda", self.gae_lambda)] {
            if !(0.0..=1.0).contains(&v) {
                return bad(name, v.to_string(), "must lie in [0, 1]");
            }
        }
        for (name, v) in [("learning_rate", self.learning_rate), ("ent_coef", self.ent_coef), ("vf_coef", self.vf_coef), ("max_grad_norm", self.max_grad_norm)] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(name, v.to_string(), "must be finite and at least 0");
            }
        }
        Ok(())
    }
}

/// One batch's A2C loss and diagnostics.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct A2cLoss {
    /// `policy_loss - c2 entropy + c1 value_loss`.
    pub loss: f64,
    /// `-mean(A log pi)`.
    pub policy_loss: f64,
    /// `mean((V - R)^2)`.
    pub value_loss: f64,
    /// Mean entropy.
    pub entropy: f64,
}

/// The A2C loss from per-sample quantities and its gradients with respect to each sample's
/// log-probability, value and entropy.
#[allow(clippy::too_many_arguments)]
pub fn a2c_loss(
    logprob: &[f32],
    advantages: &[f32],
    value: &[f32],
    returns: &[f32],
    entropy: &[f32],
    norm_adv: bool,
    ent_coef: f32,
    vf_coef: f32,
    d_logprob: &mut [f32],
    d_value: &mut [f32],
    d_entropy: &mut [f32],
) -> A2cLoss {
    let m = logprob.len();
    let inv_m = 1.0 / m as f32;
    let (mean, scale) = if norm_adv {
        let mean = advantages.iter().map(|&a| f64::from(a)).sum::<f64>() / m as f64;
        let var = advantages.iter().map(|&a| (f64::from(a) - mean).powi(2)).sum::<f64>() / (m as f64 - 1.0).max(1.0);
        (mean as f32, 1.0 / (var.sqrt() as f32 + 1e-8))
    } else {
        (0.0, 1.0)
    };
    let mut out = A2cLoss::default();
    for i in 0..m {
        let adv = (advantages[i] - mean) * scale;
        out.policy_loss -= f64::from(adv * logprob[i]);
        d_logprob[i] = -adv * inv_m;
        let err = value[i] - returns[i];
        out.value_loss += f64::from(err * err);
        d_value[i] = vf_coef * 2.0 * err * inv_m;
        out.entropy += f64::from(entropy[i]);
        d_entropy[i] = -ent_coef * inv_m;
    }
    let mf = m as f64;
    out.policy_loss /= mf;
    out.value_loss /= mf;
    out.entropy /= mf;
    out.loss = out.policy_loss - f64::from(ent_coef) * out.entropy + f64::from(vf_coef) * out.value_loss;
    out
}

/// Reusable buffers of [`batch_loss`].
#[derive(Debug, Clone, Default)]
pub struct A2cScratch {
    tape_policy: Tape,
    tape_value: Tape,
    logprob: Vec<f32>,
    entropy: Vec<f32>,
    d_logprob: Vec<f32>,
    d_value: Vec<f32>,
    d_entropy: Vec<f32>,
    grad_out: Vec<f32>,
}

/// The A2C loss of a batch through the networks, ADDING its gradients to `grads`.
pub fn batch_loss(ac: &ActorCritic, mb: &Minibatch, config: &A2cConfig, grads: &mut Grads, scratch: &mut A2cScratch) -> TrainResult<A2cLoss> {
    let m = mb.old_logprob.len();
    let (n_out, act_dim) = (ac.kind.n_outputs(), ac.kind.action_dim());
    let out = ac.policy.forward(&mb.obs, m, &mut scratch.tape_policy)?;
    let value = ac.value.forward(&mb.obs, m, &mut scratch.tape_value)?;
    for buf in [&mut scratch.logprob, &mut scratch.entropy, &mut scratch.d_logprob, &mut scratch.d_value, &mut scratch.d_entropy] {
        buf.resize(m, 0.0);
    }
    for i in 0..m {
        let (lp, ent) = ac.log_prob_entropy(&out[i * n_out..(i + 1) * n_out], &mb.actions[i * act_dim..(i + 1) * act_dim]);
        scratch.logprob[i] = lp;
        scratch.entropy[i] = ent;
    }
    let loss = a2c_loss(
        &scratch.logprob,
        &mb.advantages,
        value,
        &mb.returns,
        &scratch.entropy,
        config.norm_adv,
        config.ent_coef as f32,
        config.vf_coef as f32,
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

/// Trains A2C on `envs` (same-step autoreset); outputs as [`crate::ppo::train`].
pub fn train(
    envs: VecEnv,
    config: &A2cConfig,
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
    let mut runner = Runner::new("A2C", envs, &kind, &rollout, config.seed)?;
    let mut init_rng = ChaCha8Rng::seed_from_u64(derive_seed(config.seed, INIT_STREAM));
    let mut ac = ActorCritic::new(obs_dim, kind, &config.network, &mut init_rng)?;
    let rms = RmsPropConfig { lr: config.learning_rate, alpha: config.rms_prop_alpha, eps: config.rms_prop_eps };
    let mut opt_policy = RmsProp::new(rms, ac.policy.n_params())?;
    let mut opt_value = RmsProp::new(rms, ac.value.n_params())?;
    let mut opt_log_std = RmsProp::new(rms, ac.log_std.len())?;

    // Storage.
    let num_envs = runner.num_envs;
    let batch_size = config.num_steps * num_envs;
    let n_iterations = config.total_timesteps.div_ceil(batch_size as u64);
    let mut buf = Rollout::new(config.num_steps, num_envs, obs_dim, ac.kind.action_dim());
    let mut grads = Grads::zeros(&ac);
    let mut mb = Minibatch::default();
    let mut scratch = A2cScratch::default();
    let all_rows: Vec<usize> = (0..batch_size).collect();

    // Resume or start.
    let mut first_iteration = 1;
    if let Some(dir) = &options.out_dir {
        create_dir(dir)?;
    }
    if options.resume {
        let dir = options.out_dir.as_deref().ok_or_else(|| TrainError::Checkpoint("resume needs an output directory".into()))?;
        let ckpt = Checkpoint::load(&checkpoint_path(dir))?;
        if ckpt.metadata("algo")? != "a2c" {
            return Err(TrainError::Checkpoint(format!("it was written by {}, not a2c", ckpt.metadata("algo")?)));
        }
        let stored: A2cConfig = ckpt.metadata_json("config")?;
        if (A2cConfig { total_timesteps: config.total_timesteps, ..stored.clone() }) != *config {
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

        // Update: one step on the whole batch.
        let start = std::time::Instant::now();
        gather(&buf, &all_rows, obs_dim, ac.kind.action_dim(), &mut mb);
        grads.fill_zero();
        let loss = batch_loss(&ac, &mb, config, &mut grads, &mut scratch)?;
        clip_grad_norm_multi(&mut [&mut grads.policy, &mut grads.value, &mut grads.log_std], config.max_grad_norm as f32);
        opt_policy.step(ac.policy.params_mut(), &grads.policy)?;
        opt_value.step(ac.value.params_mut(), &grads.value)?;
        opt_log_std.step(&mut ac.log_std, &grads.log_std)?;
        timing.update_flops += train_flops(&ac.policy, batch_size) + train_flops(&ac.value, batch_size);
        timing.update_s += start.elapsed().as_secs_f64();

        // Log.
        let n_ep = episodes.len();
        let mean = |f: &dyn Fn(&EpisodeRecord) -> f64| (n_ep > 0).then(|| episodes.iter().map(f).sum::<f64>() / n_ep as f64);
        let log = IterationLog {
            iteration,
            n_iterations,
            global_step: runner.global_step,
            episodic_return: mean(&|e| e.episodic_return),
            episodic_length: mean(&|e| e.episodic_length as f64),
            n_episodes: n_ep,
            sps: (runner.global_step - steps_at_start) as f64 / started.elapsed().as_secs_f64().max(1e-9),
            learning_rate: lr,
            value_loss: loss.value_loss,
            policy_loss: loss.policy_loss,
            entropy: loss.entropy,
            old_approx_kl: None,
            approx_kl: None,
            clipfrac: None,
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
            save_policy_metadata(&mut ckpt, "a2c", obs_dim, &config.network, config.normalize_obs, env_id)?;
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
