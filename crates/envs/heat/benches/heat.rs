//! Speed of the heat engine: one environment step, one MLP forward pass, and a full default
//! evolution run (300 generations x 100 networks x 200 steps, target: under 10 s).
//!
//! Run with `cargo bench -p gomdp-heat`.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use gomdp_agents::{EvolutionConfig, Mlp, episodic_return, evolve};
use gomdp_core::{Action, Env};
use gomdp_heat::{HeatEngine, HeatEngineConfig, HeatEngineMdp, HeatEngineMdpConfig};
use rand::SeedableRng;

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

fn bench_forward(c: &mut Criterion) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    let net = Mlp::random_normal(2, 256, 8, 1.0, &mut rng);
    let mut scratch = net.scratch();
    let x = [0.3f32, 0.7];
    c.bench_function("mlp_argmax/in-2/hidden-256-tanh/out-8", |b| {
        b.iter(|| black_box(net.argmax(black_box(&x), &mut scratch)))
    });
}

fn bench_episode(c: &mut Criterion) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    let net = Mlp::random_normal(2, 256, 8, 1.0, &mut rng);
    let mut env = HeatEngine::new(&HeatEngineConfig::thesis(2e-5)).unwrap();
    c.bench_function("heat_episode/pomdp/dv-2e-5/200-steps/mlp-256", |b| {
        b.iter(|| black_box(episodic_return(&mut env, &net, 0, 1000).unwrap()))
    });
}

fn bench_evolution(c: &mut Criterion) {
    let mut group = c.benchmark_group("heat_evolution");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(60))
        .warm_up_time(Duration::from_secs(1));
    let config = EvolutionConfig::thesis(0);
    let env_config = HeatEngineConfig::thesis(2e-5);
    group.bench_function("pomdp/dv-2e-5/pop-100/gen-300/steps-200", |b| {
        b.iter(|| {
            let make = || HeatEngine::new(&env_config).map_err(gomdp_core::Error::from);
            let res = evolve(
                &config,
                make,
                |env, net, seed| episodic_return(env, net, seed, 1000),
                &mut |_, _| {},
            )
            .unwrap();
            black_box(res.best_fitness)
        })
    });
    group.finish();
}

criterion_group!(
    benches,
    bench_step,
    bench_forward,
    bench_episode,
    bench_evolution
);
criterion_main!(benches);
