//! The CartPole-v1 sanity check of PPO and A2C: Gymnasium's cart-pole dynamics
//! (`Farama-Foundation/Gymnasium`, `gymnasium/envs/classic_control/cartpole.py`, Euler
//! integration, 500-step limit) written inline, trained for several seeds, each final policy
//! evaluated over 20 episodes, with the speed breakdown of every run.
//!
//! ```text
//! cargo run --release -p gomdp-agents --example cartpole -- [ppo|a2c] [SEEDS] [STEPS] [ENVS]
//! ```
//!
//! Defaults: `ppo 5 500000 4` (CleanRL's preset). The targets: PPO's mean evaluation return at
//! least 475 in 4 of 5 seeds, A2C's (SB3's preset, 8 environments) at least 400.

use gomdp_agents::a2c::{self, A2cConfig};
use gomdp_agents::ppo::{self, PpoConfig};
use gomdp_agents::{Policy, Preset, RunOptions};
use gomdp_core::{Action, AutoresetMode, Checked, Env, EnvRng, Info, Result, Space, StepResult, VecEnv};
use rand::{RngExt, SeedableRng};

/// Gymnasium's CartPole-v1 dynamics (without its time limit, which `Checked` adds).
struct CartPole {
    state: [f64; 4],
    rng: EnvRng,
    obs_space: Space,
    act_space: Space,
}

const GRAVITY: f64 = 9.8;
const MASS_CART: f64 = 1.0;
const MASS_POLE: f64 = 0.1;
const TOTAL_MASS: f64 = MASS_CART + MASS_POLE;
const HALF_LENGTH: f64 = 0.5;
const POLE_MASS_LENGTH: f64 = MASS_POLE * HALF_LENGTH;
const FORCE_MAG: f64 = 10.0;
const TAU: f64 = 0.02;
const THETA_THRESHOLD: f64 = 12.0 * 2.0 * std::f64::consts::PI / 360.0;
const X_THRESHOLD: f64 = 2.4;

impl CartPole {
    fn new() -> Self {
        let high = vec![X_THRESHOLD * 2.0, f64::from(f32::MAX), THETA_THRESHOLD * 2.0, f64::from(f32::MAX)];
        let low = high.iter().map(|h| -h).collect();
        CartPole {
            state: [0.0; 4],
            rng: EnvRng::default(),
            obs_space: Space::boxed(low, high).expect("valid box"),
            act_space: Space::Discrete { n: 2 },
        }
    }

    fn write_obs(&self, obs: &mut [f32]) {
        for (o, s) in obs.iter_mut().zip(&self.state) {
            *o = *s as f32;
        }
    }
}

impl Env for CartPole {
    fn observation_space(&self) -> &Space {
        &self.obs_space
    }
    fn action_space(&self) -> &Space {
        &self.act_space
    }
    fn reset_into(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<Info> {
        self.rng.reseed(seed);
        for s in &mut self.state {
            *s = self.rng.rng().random_range(-0.05..0.05);
        }
        self.write_obs(obs);
        Ok(Info::new())
    }
    fn step_into(&mut self, action: &Action, obs: &mut [f32]) -> Result<StepResult> {
        let a = self.act_space.check_discrete(action)?;
        let [x, x_dot, theta, theta_dot] = self.state;
        let force = if a == 1 { FORCE_MAG } else { -FORCE_MAG };
        let (sin, cos) = theta.sin_cos();
        let temp = (force + POLE_MASS_LENGTH * theta_dot * theta_dot * sin) / TOTAL_MASS;
        let theta_acc = (GRAVITY * sin - cos * temp) / (HALF_LENGTH * (4.0 / 3.0 - MASS_POLE * cos * cos / TOTAL_MASS));
        let x_acc = temp - POLE_MASS_LENGTH * theta_acc * cos / TOTAL_MASS;
        self.state = [x + TAU * x_dot, x_dot + TAU * x_acc, theta + TAU * theta_dot, theta_dot + TAU * theta_acc];
        let [x, _, theta, _] = self.state;
        let terminated = !(-X_THRESHOLD..=X_THRESHOLD).contains(&x) || !(-THETA_THRESHOLD..=THETA_THRESHOLD).contains(&theta);
        self.write_obs(obs);
        Ok(StepResult { reward: 1.0, terminated, truncated: false, info: Info::new() })
    }
}

fn envs(n: usize) -> VecEnv {
    let envs: Vec<Box<dyn Env>> = (0..n).map(|_| Box::new(Checked::new(CartPole::new(), Some(500))) as Box<dyn Env>).collect();
    VecEnv::new(envs, AutoresetMode::SameStep).expect("one space").with_min_envs_per_task(n)
}

/// Mean return of `episodes` episodes of the policy checkpointed in `dir`, sampled (as CleanRL evaluates).
fn evaluate(dir: &std::path::Path, episodes: u64, seed: u64) -> f64 {
    let mut policy = Policy::load(&gomdp_agents::checkpoint_path(dir)).expect("checkpoint written by the run");
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed + 1000);
    let mut env = Checked::new(CartPole::new(), Some(500));
    let mut total = 0.0;
    for episode in 0..episodes {
        let (mut obs, _) = env.reset(Some(10_000 + seed * 100 + episode)).expect("reset");
        loop {
            let action = policy.act(&obs, false, &mut rng).expect("observation fits");
            let (next, reward, terminated, truncated, _) = env.step(&action).expect("step");
            total += reward;
            obs = next;
            if terminated || truncated {
                break;
            }
        }
    }
    total / episodes as f64
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let algo = args.first().map_or("ppo", String::as_str).to_owned();
    let seeds: u64 = args.get(1).map_or(5, |s| s.parse().expect("SEEDS is a number"));
    let steps: u64 = args.get(2).map_or(500_000, |s| s.parse().expect("STEPS is a number"));
    let default_envs = if algo == "a2c" { 8 } else { 4 };
    let num_envs: usize = args.get(3).map_or(default_envs, |s| s.parse().expect("ENVS is a number"));
    let target = if algo == "a2c" { 400.0 } else { 475.0 };
    let mut passed = 0;
    for seed in 1..=seeds {
        let dir = std::env::temp_dir().join(format!("gomdp-cartpole-eval-{}-{seed}", std::process::id()));
        let options = RunOptions { out_dir: Some(dir.clone()), ..RunOptions::default() };
        let started = std::time::Instant::now();
        let out = match algo.as_str() {
            "ppo" => {
                let config = PpoConfig { seed, total_timesteps: steps, ..PpoConfig::preset(Preset::CleanRl, num_envs, false) };
                ppo::train(envs(num_envs), &config, &options, Some("CartPole-v1"), &mut |_| {})
            }
            "a2c" => {
                let config = A2cConfig { seed, total_timesteps: steps, ..A2cConfig::preset(Preset::Sb3) };
                a2c::train(envs(num_envs), &config, &options, Some("CartPole-v1"), &mut |_| {})
            }
            other => panic!("unknown algorithm {other:?}: use ppo or a2c"),
        }
        .expect("training runs");
        let wall = started.elapsed().as_secs_f64();
        let last: Vec<f64> = out.episodes.iter().rev().take(100).map(|e| e.episodic_return).collect();
        let train_mean = last.iter().sum::<f64>() / last.len().max(1) as f64;
        let eval_mean = evaluate(&dir, 20, seed);
        let _ = std::fs::remove_dir_all(&dir);
        if eval_mean >= target {
            passed += 1;
        }
        let t = out.timing;
        println!(
            "{algo} seed {seed}: eval mean {eval_mean:.1} (20 episodes), last-100 training mean {train_mean:.1}; \
             {:.0} steps/s ({wall:.1} s: env {:.1} s, inference {:.1} s, update {:.1} s at {:.2} GFLOP/s)",
            out.global_step as f64 / wall,
            t.env_s,
            t.inference_s,
            t.update_s,
            t.update_flops / t.update_s.max(1e-9) / 1e9,
        );
    }
    println!("{algo}: {passed} of {seeds} seeds reach the target {target}");
}
