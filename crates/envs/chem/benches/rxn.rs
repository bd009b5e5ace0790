//! Speed of the reaction bench against the original (spec §9: 400-460 µs per GenWurtzReact-v2
//! step and 320-360 µs per reset on a 2-core machine): `cargo bench -p gomdp-chem --bench rxn`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use gomdp_chem::{DataSet, ReactionBench, ReactionBenchConfig, ReactionBenchKind, ReactionPolicy};
use gomdp_core::{Action, AutoresetMode, Env, EnvOptions, Registry, VecEnv};

fn bench_steps(c: &mut Criterion) {
    let config = ReactionBenchConfig::new(DataSet::ChemGymRL);
    for (name, kind) in [("GenWurtzReact-v2", ReactionBenchKind::GenWurtzV2), ("FictReact-v2", ReactionBenchKind::FictV2)] {
        let mut env = ReactionBench::new(kind, &config).unwrap();
        let mut obs = vec![0.0f32; env.observation_space().flat_dim()];
        // Random actions, as the original's timing used; a fixed pool built outside the loop.
        let mut policy = ReactionPolicy::random(5, 7);
        let actions: Vec<Action> = (0..20).map(|_| policy.act(&obs)).collect();
        c.bench_function(&format!("rxn/{name}/reset"), |b| {
            let mut seed = 0;
            b.iter(|| {
                seed += 1;
                black_box(env.reset_into(Some(seed), &mut obs).unwrap());
            });
        });
        c.bench_function(&format!("rxn/{name}/reset-unseeded"), |b| {
            b.iter(|| black_box(env.reset_into(None, &mut obs).unwrap()));
        });
        c.bench_function(&format!("rxn/{name}/step-random"), |b| {
            let mut idx = 0;
            env.reset_into(Some(0), &mut obs).unwrap();
            b.iter(|| {
                if idx == 20 {
                    env.reset_into(Some(0), &mut obs).unwrap();
                    idx = 0;
                }
                black_box(env.step_into(&actions[idx], &mut obs).unwrap());
                idx += 1;
            });
        });
        c.bench_function(&format!("rxn/{name}/episode-random-20-steps"), |b| {
            b.iter(|| {
                env.reset_into(Some(0), &mut obs).unwrap();
                for action in &actions {
                    black_box(env.step_into(action, &mut obs).unwrap());
                }
            });
        });
    }
}

fn bench_vec_env(c: &mut Criterion) {
    let mut reg = Registry::new();
    gomdp_chem::register(&mut reg);
    for n_envs in [1usize, 2, 8] {
        let envs = (0..n_envs).map(|_| reg.make("gomdp/GenWurtzReact-v2", &EnvOptions::new()).unwrap()).collect();
        let mut vec_env = VecEnv::new(envs, AutoresetMode::SameStep).unwrap();
        vec_env.reset(Some(0)).unwrap();
        let mut policy = ReactionPolicy::random(5, 3);
        let actions: Vec<Action> = (0..n_envs).map(|_| policy.act(&[])).collect();
        c.bench_function(&format!("rxn/GenWurtzReact-v2/vec-step/envs-{n_envs}"), |b| {
            b.iter(|| vec_env.step(black_box(&actions)).unwrap());
        });
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(2)).warm_up_time(std::time::Duration::from_millis(500));
    targets = bench_steps, bench_vec_env
}
criterion_main!(benches);
