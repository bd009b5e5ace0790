//! Speed of the heat engine: one environment step of each engine under random actions.
//!
//! Run with `cargo bench -p gomdp-heat`; the benches that need an agent (MLP forward pass, an
//! episode, a full evolution run) are `cargo bench -p gomdp-experiments --bench heat_evolution`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use gomdp_core::{Action, Env};
use gomdp_heat::{HeatEngine, HeatEngineConfig, HeatEngineMdp, HeatEngineMdpConfig};

fn bench_step(c: &mut Criterion) {
    // A fixed pseudo-random action sequence, built outside the timed closure.
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let actions: Vec<Action> = (0..4096)
        .map(|_| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            Action::Discrete((state % 8) as usize)
        })
        .collect();
    for (name, mut env) in [
        (
            "pomdp",
            Box::new(
                HeatEngine::new(&HeatEngineConfig {
                    episode_steps: u64::MAX,
                    ..HeatEngineConfig::thesis(2e-5)
                })
                .unwrap(),
            ) as Box<dyn Env>,
        ),
        (
            "mdp",
            Box::new(
                HeatEngineMdp::new(&HeatEngineMdpConfig {
                    episode_steps: u64::MAX,
                    ..HeatEngineMdpConfig::thesis(2e-5)
                })
                .unwrap(),
            ),
        ),
    ] {
        let mut obs = vec![0.0f32; env.observation_space().flat_dim()];
        env.reset_into(Some(0), &mut obs).unwrap();
        let mut i = 0;
        c.bench_function(&format!("heat_step/{name}/dv-2e-5/random-actions"), |b| {
            b.iter(|| {
                if i % 4096 == 0 {
                    env.reset_into(Some(0), &mut obs).unwrap();
                }
                let res = env.step_into(&actions[i % 4096], &mut obs).unwrap();
                i += 1;
                black_box(res.reward)
            })
        });
    }
}

criterion_group!(benches, bench_step);
criterion_main!(benches);
