//! The classic-control sanity checks of the off-policy agents: DQN on `gomdp/CartPole-v1`, SAC
//! and TD3 on `gomdp/Pendulum-v1` (Gymnasium's dynamics, from gomdp-classic), trained for
//! several seeds, each final policy evaluated deterministically over 10 episodes, with the time
//! each run took and the update throughput.
//!
//! ```text
//! cargo run --release -p gomdp-agents --example offpolicy_classic -- ALGO [SEEDS] [STEPS] [PRESET] [FIRST_SEED]
//! ```
//!
//! `ALGO` is `dqn`, `sac` or `td3`; defaults: 5 seeds from seed 1, the CleanRL preset, 500k steps
//! for DQN and 50k for SAC and TD3. The targets: a mean evaluation return of at least 450 for DQN
//! on CartPole and at least -200 for SAC and TD3 on Pendulum, in 4 of 5 seeds.

use gomdp_agents::dqn::{self, DqnConfig};
use gomdp_agents::sac::{self, SacConfig, sac_mean_action};
use gomdp_agents::td3::{self, Td3Config, squash_actions};
use gomdp_agents::{OffPolicyLog, Preset, RunOptions};
use gomdp_core::{Action, AutoresetMode, Env, EnvOptions, Registry, VecEnv};
use gomdp_nn::Mlp;

fn make(reg: &Registry, id: &str) -> Box<dyn Env> {
    reg.make(id, &EnvOptions::new()).expect("registered id")
}

/// Mean undiscounted return of `episodes` episodes of `act`, seeded from 10_000 + seed.
fn evaluate(reg: &Registry, id: &str, seed: u64, episodes: u64, act: &dyn Fn(&[f32]) -> Action) -> f64 {
    let mut env = make(reg, id);
    let mut total = 0.0;
    for k in 0..episodes {
        let (mut obs, _) = env.reset(Some(10_000 + 100 * seed + k)).expect("reset");
        loop {
            let (next, reward, terminated, truncated, _) = env.step(&act(&obs)).expect("step");
            total += reward;
            obs = next;
            if terminated || truncated {
                break;
            }
        }
    }
    total / episodes as f64
}

fn forward(net: &Mlp, obs: &[f32]) -> Vec<f32> {
    let mut out = vec![0.0; net.n_outputs()];
    let mut scratch = vec![0.0; net.scratch_len()];
    net.forward_one(obs, &mut out, &mut scratch).expect("shapes");
    out
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let algo = args.first().map_or("dqn", String::as_str).to_owned();
    let n_seeds: u64 = args.get(1).map_or(5, |s| s.parse().expect("SEEDS is a number"));
    let default_steps = if algo == "dqn" { 500_000 } else { 50_000 };
    let steps: u64 = args.get(2).map_or(default_steps, |s| s.parse().expect("STEPS is a number"));
    let preset = match args.get(3).map_or("cleanrl", String::as_str) {
        "cleanrl" => Preset::CleanRl,
        "sb3" => Preset::Sb3,
        "thesis" => Preset::Thesis,
        other => panic!("unknown preset {other} (cleanrl, sb3, thesis)"),
    };
    let first_seed: u64 = args.get(4).map_or(1, |s| s.parse().expect("FIRST_SEED is a number"));
    let (id, target) = if algo == "dqn" { ("gomdp/CartPole-v1", 450.0) } else { ("gomdp/Pendulum-v1", -200.0) };
    let mut reg = Registry::new();
    gomdp_classic::register(&mut reg);

    let mut passed = 0;
    for seed in first_seed..first_seed + n_seeds {
        let envs = VecEnv::new(vec![make(&reg, id)], AutoresetMode::SameStep).expect("one env");
        let started = std::time::Instant::now();
        let mut last_return = None;
        let mut progress = |log: &OffPolicyLog| {
            if log.episodic_return.is_some() {
                last_return = log.episodic_return;
            }
        };
        let options = RunOptions::default();
        let (eval, update_s, flops) = match algo.as_str() {
            "dqn" => {
                let config = DqnConfig { seed, total_timesteps: steps, ..DqnConfig::preset(preset) };
                let out = dqn::train(envs, &config, &options, Some(id), &mut progress).expect("training");
                let eval = evaluate(&reg, id, seed, 10, &|obs| Action::Discrete(dqn::argmax(&forward(&out.q_network, obs))));
                (eval, out.update_s, out.update_flops)
            }
            "sac" => {
                let config = SacConfig { seed, total_timesteps: steps, ..SacConfig::preset(preset) };
                let out = sac::train(envs, &config, &options, Some(id), &mut progress).expect("training");
                let eval = evaluate(&reg, id, seed, 10, &|obs| {
                    let mut a = [0.0f32];
                    sac_mean_action(&forward(&out.actor, obs), &[-2.0], &[2.0], &mut a);
                    Action::Continuous(a.to_vec())
                });
                (eval, out.update_s, out.update_flops)
            }
            "td3" => {
                let config = Td3Config { seed, total_timesteps: steps, ..Td3Config::preset(preset) };
                let out = td3::train(envs, &config, &options, Some(id), &mut progress).expect("training");
                let eval = evaluate(&reg, id, seed, 10, &|obs| {
                    let mut a = [0.0f32];
                    squash_actions(&forward(&out.actor, obs), &[2.0], &[0.0], &mut a);
                    Action::Continuous(a.to_vec())
                });
                (eval, out.update_s, out.update_flops)
            }
            other => panic!("unknown algorithm {other} (dqn, sac, td3)"),
        };
        let secs = started.elapsed().as_secs_f64();
        passed += usize::from(eval >= target);
        println!(
            "{algo} {id} seed {seed}: eval return {eval:.1} (last training episodes {}), {steps} steps in {secs:.1} s ({:.0} steps/s; updates {update_s:.1} s at {:.2} GFLOP/s)",
            last_return.map_or("-".to_owned(), |r| format!("{r:.1}")),
            steps as f64 / secs,
            flops / update_s.max(1e-9) / 1e9,
        );
    }
    println!("{algo}: {passed} of {n_seeds} seeds reach {target}");
}
