//! Speed of the heat engine's agents (moved from gomdp-heat, whose benches may not depend on an
//! agent crate): one MLP forward pass, one episode of an MLP policy, and a full default evolution
//! run (300 generations x 100 networks x 200 steps).
//!
//! Run with `cargo bench -p gomdp-experiments --bench heat_evolution`; the environment step alone
//! is `cargo bench -p gomdp-heat`.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use gomdp_agents::{EvolutionConfig, Mlp, episodic_return, evolve};
use gomdp_heat::{HeatEngine, HeatEngineConfig};
use rand::SeedableRng;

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

criterion_group!(benches, bench_forward, bench_episode, bench_evolution);
criterion_main!(benches);
