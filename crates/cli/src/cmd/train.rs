//! `gomdp train` and `gomdp eval`: gradient-trained agents on any registered environment.
//!
//! Each algorithm is one [`Algo`] variant and one `train_*` function below. PPO and A2C share
//! the on-policy summary; DQN, SAC and TD3 share `train_off_policy`.

use std::path::PathBuf;

use anyhow::Context;
use clap::{Args, ValueEnum};
use gomdp_agents::a2c::{self, A2cConfig};
use gomdp_agents::ppo::{self, PpoConfig};
use gomdp_agents::{IterationLog, OffPolicyLog, OffPolicyPolicy, Policy, Preset, RunOptions, Timing, TrainOutcome, dqn, sac, td3};
use gomdp_core::{AutoresetMode, Env, EnvOptions, Space, VecEnv};
use indicatif::{ProgressBar, ProgressStyle};
use rand::SeedableRng;

/// The learning algorithms `gomdp train` runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Algo {
    /// Proximal policy optimisation (discrete, multi-discrete and box actions).
    Ppo,
    /// Advantage actor-critic with SB3's settings (discrete, multi-discrete and box actions).
    A2c,
    /// Deep Q-network (discrete actions only).
    Dqn,
    /// Soft actor-critic with automatic entropy tuning (box actions only).
    Sac,
    /// Twin delayed DDPG (box actions only).
    Td3,
}

impl Algo {
    fn name(self) -> &'static str {
        match self {
            Algo::Ppo => "ppo",
            Algo::A2c => "a2c",
            Algo::Dqn => "dqn",
            Algo::Sac => "sac",
            Algo::Td3 => "td3",
        }
    }
}

/// Which library's documented defaults to start from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PresetArg {
    /// CleanRL's single-file defaults (PPO: 128 steps, 4 epochs, annealed 2.5e-4, value clipping).
    Cleanrl,
    /// Stable-Baselines3's defaults (PPO: 2048 steps, 10 epochs, batch 64, constant 3e-4).
    Sb3,
    /// The thesis's PPO settings (gamma 0.99, clip 0.2, c1 0.5, c2 0.01, batch 128, lr 2.5e-4).
    Thesis,
}

impl From<PresetArg> for Preset {
    fn from(p: PresetArg) -> Self {
        match p {
            PresetArg::Cleanrl => Preset::CleanRl,
            PresetArg::Sb3 => Preset::Sb3,
            PresetArg::Thesis => Preset::Thesis,
        }
    }
}

/// Arguments of `gomdp train`.
#[derive(Debug, Args)]
pub struct TrainArgs {
    /// Train on the registered environment ID (see `gomdp envs list`).
    #[arg(long, value_name = "ID")]
    env: String,
    /// Train with ALGO.
    #[arg(long, value_enum, value_name = "ALGO")]
    algo: Algo,
    /// Start from PRESET's hyper-parameters.
    #[arg(long, value_enum, value_name = "PRESET", default_value = "sb3")]
    preset: PresetArg,
    /// Train for N environment steps (all environments together; default: the preset's).
    #[arg(long, value_name = "N")]
    steps: Option<u64>,
    /// Step E environments in parallel.
    #[arg(long, value_name = "E", default_value_t = 1)]
    envs: usize,
    /// Collect N steps per environment between updates (default: the preset's).
    #[arg(long, value_name = "N")]
    num_steps: Option<usize>,
    /// Seed the run with SEED.
    #[arg(long, value_name = "SEED", default_value_t = 1)]
    seed: u64,
    /// Write curve.csv, config.json and checkpoint.safetensors to DIR.
    ///
    /// Defaults to runs/{env}__{algo}__{seed}, with `/` in the id replaced by `_`.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Save a checkpoint every K updates (and at the end).
    ///
    /// Each checkpoint resets the environments from the run's seed, so a resumed run equals the
    /// uninterrupted one.
    #[arg(long, value_name = "K")]
    checkpoint_every: Option<u64>,
    /// Continue the run whose checkpoint is in the output directory.
    #[arg(long)]
    resume: bool,
}

/// Arguments of `gomdp eval`.
#[derive(Debug, Args)]
pub struct EvalArgs {
    /// Evaluate the policy in FILE (a checkpoint.safetensors written by `gomdp train`).
    #[arg(long, value_name = "FILE")]
    checkpoint: PathBuf,
    /// Run N episodes.
    #[arg(long, value_name = "N", default_value_t = 100)]
    episodes: u64,
    /// Seed episode k with SEED + k.
    #[arg(long, value_name = "SEED", default_value_t = 0)]
    seed: u64,
    /// Evaluate on ID instead of the environment recorded in the checkpoint.
    #[arg(long, value_name = "ID")]
    env: Option<String>,
    /// Take the most likely action instead of sampling.
    #[arg(long)]
    deterministic: bool,
}

/// Runs `gomdp train`.
pub fn run_train(args: TrainArgs) -> anyhow::Result<()> {
    let reg = gomdp_experiments::registry();
    let spec = reg.spec(&args.env)?;
    if args.envs == 0 {
        anyhow::bail!("the number of environments must be at least 1");
    }
    let envs: Vec<Box<dyn Env>> =
        (0..args.envs).map(|_| reg.make(spec.id, &EnvOptions::new())).collect::<Result<_, _>>().with_context(|| format!("cannot make {}", spec.id))?;
    let action_space = envs[0].action_space().clone();
    let n = args.envs;
    let vec_env = VecEnv::new(envs, AutoresetMode::SameStep)?.with_min_envs_per_task(n.div_ceil(2));
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from(format!("runs/{}__{}__{}", spec.id.replace('/', "_"), args.algo.name(), args.seed)));
    let options = RunOptions { out_dir: Some(out.clone()), checkpoint_every: args.checkpoint_every, resume: args.resume, stop_after: None };
    let bar = ProgressBar::new(0);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} updates {elapsed} {msg}").unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let mut progress = |log: &IterationLog| {
        bar.set_length(log.n_iterations);
        bar.set_position(log.iteration);
        if let Some(r) = log.episodic_return {
            bar.set_message(format!("step {} return {r:.3} ({:.0} steps/s)", log.global_step, log.sps));
        }
    };
    let started = std::time::Instant::now();
    let outcome = match args.algo {
        Algo::Ppo => train_ppo(&args, vec_env, &action_space, &options, spec.id, &mut progress)?,
        Algo::A2c => train_a2c(&args, vec_env, &options, spec.id, &mut progress)?,
        Algo::Dqn | Algo::Sac | Algo::Td3 => {
            bar.finish_and_clear();
            train_off_policy(&args, vec_env, &options, spec.id)?;
            println!("wrote {}", out.display());
            return Ok(());
        }
    };
    bar.finish_and_clear();
    let wall = started.elapsed().as_secs_f64();
    print_summary(&outcome, wall);
    println!("wrote {}", out.display());
    Ok(())
}

fn train_ppo(
    args: &TrainArgs,
    envs: VecEnv,
    action_space: &Space,
    options: &RunOptions,
    env_id: &str,
    progress: &mut dyn FnMut(&IterationLog),
) -> anyhow::Result<TrainOutcome> {
    let continuous = matches!(action_space, Space::Box { .. });
    let preset = PpoConfig::preset(args.preset.into(), args.envs, continuous);
    let config = PpoConfig {
        seed: args.seed,
        total_timesteps: args.steps.unwrap_or(preset.total_timesteps),
        num_steps: args.num_steps.unwrap_or(preset.num_steps),
        ..preset
    };
    Ok(ppo::train(envs, &config, options, Some(env_id), progress)?)
}

fn train_a2c(args: &TrainArgs, envs: VecEnv, options: &RunOptions, env_id: &str, progress: &mut dyn FnMut(&IterationLog)) -> anyhow::Result<TrainOutcome> {
    let preset = A2cConfig::preset(args.preset.into());
    let config = A2cConfig {
        seed: args.seed,
        total_timesteps: args.steps.unwrap_or(preset.total_timesteps),
        num_steps: args.num_steps.unwrap_or(preset.num_steps),
        ..preset
    };
    Ok(a2c::train(envs, &config, options, Some(env_id), progress)?)
}

/// DQN, SAC or TD3 from the preset, with a progress bar over environment steps.
fn train_off_policy(args: &TrainArgs, envs: VecEnv, options: &RunOptions, env_id: &str) -> anyhow::Result<()> {
    if args.num_steps.is_some() {
        anyhow::bail!("--num-steps sets the rollout length of PPO and A2C; {} learns from a replay buffer", args.algo.name());
    }
    let bar = ProgressBar::new(0);
    bar.set_style(ProgressStyle::with_template("{bar:40} {pos}/{len} steps {elapsed} {msg}").unwrap_or_else(|_| ProgressStyle::default_bar()));
    let mut progress = |log: &OffPolicyLog| {
        bar.set_length(log.total_timesteps);
        bar.set_position(log.global_step);
        if let Some(r) = log.episodic_return {
            bar.set_message(format!("return {r:.3} ({:.0} steps/s)", log.sps));
        }
    };
    let preset: Preset = args.preset.into();
    let started = std::time::Instant::now();
    let (global_step, episodes) = match args.algo {
        Algo::Dqn => {
            let base = dqn::DqnConfig::preset(preset);
            let config = dqn::DqnConfig { seed: args.seed, total_timesteps: args.steps.unwrap_or(base.total_timesteps), ..base };
            let o = dqn::train(envs, &config, options, Some(env_id), &mut progress)?;
            (o.global_step, o.episodes)
        }
        Algo::Sac => {
            let base = sac::SacConfig::preset(preset);
            let config = sac::SacConfig { seed: args.seed, total_timesteps: args.steps.unwrap_or(base.total_timesteps), ..base };
            let o = sac::train(envs, &config, options, Some(env_id), &mut progress)?;
            (o.global_step, o.episodes)
        }
        Algo::Td3 => {
            let base = td3::Td3Config::preset(preset);
            let config = td3::Td3Config { seed: args.seed, total_timesteps: args.steps.unwrap_or(base.total_timesteps), ..base };
            let o = td3::train(envs, &config, options, Some(env_id), &mut progress)?;
            (o.global_step, o.episodes)
        }
        Algo::Ppo | Algo::A2c => unreachable!("on-policy algorithms train in run_train"),
    };
    bar.finish_and_clear();
    let last: Vec<f64> = episodes.iter().rev().take(100).map(|e| e.episodic_return).collect();
    if !last.is_empty() {
        println!("mean return of the last {} episodes: {:.4}", last.len(), last.iter().sum::<f64>() / last.len() as f64);
    }
    println!("{global_step} environment steps in {:.1} s", started.elapsed().as_secs_f64());
    Ok(())
}

fn print_summary(outcome: &TrainOutcome, wall: f64) {
    let Timing { env_s, inference_s, update_s, update_flops } = outcome.timing;
    let last: Vec<f64> = outcome.episodes.iter().rev().take(100).map(|e| e.episodic_return).collect();
    if !last.is_empty() {
        println!("mean return of the last {} episodes: {:.4}", last.len(), last.iter().sum::<f64>() / last.len() as f64);
    }
    println!("{} environment steps in {wall:.1} s", outcome.global_step);
    println!(
        "time: env {env_s:.1} s, inference {inference_s:.1} s, update {update_s:.1} s ({:.2} GFLOP/s), other {:.1} s",
        update_flops / update_s.max(1e-9) / 1e9,
        (wall - env_s - inference_s - update_s).max(0.0)
    );
}

/// A loaded checkpoint: PPO/A2C's stochastic policy or DQN/SAC/TD3's deterministic one.
enum Actor {
    OnPolicy(Box<Policy>),
    OffPolicy(Box<OffPolicyPolicy>),
}

/// Runs `gomdp eval`: the mean and standard error of the return over the episodes.
pub fn run_eval(args: EvalArgs) -> anyhow::Result<()> {
    let mut policy = match Policy::load(&args.checkpoint) {
        Ok(p) => Actor::OnPolicy(Box::new(p)),
        Err(on_policy_error) => match OffPolicyPolicy::load(&args.checkpoint) {
            Ok(p) => Actor::OffPolicy(Box::new(p)),
            Err(_) => return Err(on_policy_error).with_context(|| format!("cannot load {}", args.checkpoint.display())),
        },
    };
    let (algo, env_id) = match &policy {
        Actor::OnPolicy(p) => (p.algo.clone(), p.env_id.clone()),
        Actor::OffPolicy(p) => (p.algo.clone(), p.env_id.clone()),
    };
    if args.seed.checked_add(args.episodes).is_none() {
        anyhow::bail!("seeds {}.. for {} episodes run past {}", args.seed, args.episodes, u64::MAX);
    }
    let id = match (&args.env, &env_id) {
        (Some(id), _) => id.clone(),
        (None, Some(id)) => id.clone(),
        (None, None) => anyhow::bail!("the checkpoint records no environment id; pass one with --env"),
    };
    if args.episodes == 0 {
        anyhow::bail!("the number of episodes must be at least 1");
    }
    let reg = gomdp_experiments::registry();
    let mut env = reg.make(&id, &EnvOptions::new())?;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(args.seed);
    let mut returns = Vec::with_capacity(args.episodes as usize);
    for k in 0..args.episodes {
        let (mut obs, _) = env.reset(Some(args.seed + k))?;
        let mut total = 0.0;
        loop {
            let action = match &mut policy {
                Actor::OnPolicy(p) => p.act(&obs, args.deterministic, &mut rng)?,
                // Off-policy checkpoints act deterministically (greedy Q, the actor's mean).
                Actor::OffPolicy(p) => p.act(&obs)?,
            };
            let (next, reward, terminated, truncated, _) = env.step(&action)?;
            total += reward;
            obs = next;
            if terminated || truncated {
                break;
            }
        }
        returns.push(total);
    }
    let n = returns.len() as f64;
    let mean = returns.iter().sum::<f64>() / n;
    let var = if returns.len() > 1 { returns.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / (n - 1.0) } else { 0.0 };
    println!("{id}: {algo} policy, {} episodes: mean return {mean:.4} ± {:.4} (standard error)", returns.len(), (var / n).sqrt());
    Ok(())
}
