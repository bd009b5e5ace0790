//! Speed of the reaction bench against the original (docs/chemgymrl-reference.md §9: 400-460 µs per GenWurtzReact-v2
//! step, 390-450 µs per FictReact-v2 step and 320-370 µs per reset on a 2-core machine):
//! `cargo bench -p gomdp-chem --bench rxn`.
//!
//! Every single-env bench runs on both integrators, the hand-written `rk45` (the default) and the
//! `ode-crate` reference; a summary at the end prints both per-step times from one run, their
//! ratio and the speed-up over the original.

use std::hint::black_box;
use std::time::Instant;

use criterion::{Criterion, criterion_group, criterion_main};
use gomdp_chem::{DataSet, IntegratorKind, ReactionBench, ReactionBenchConfig, ReactionBenchKind, ReactionPolicy};
use gomdp_core::{Action, AutoresetMode, Env, EnvOptions, Registry, VecEnv};

/// A bench with the original's µs per step and per reset (fast end, slow end; docs/chemgymrl-reference.md §9).
struct Case {
    name: &'static str,
    kind: ReactionBenchKind,
    step: (f64, f64),
    reset: (f64, f64),
}

const BENCHES: [Case; 2] = [
    Case { name: "GenWurtzReact-v2", kind: ReactionBenchKind::GenWurtzV2, step: (400.0, 460.0), reset: (320.0, 360.0) },
    Case { name: "FictReact-v2", kind: ReactionBenchKind::FictV2, step: (390.0, 450.0), reset: (350.0, 370.0) },
];

/// A bench on `integrator` with a pool of 20 random actions (as the original's timing used),
/// built outside the timed loops.
fn setup(kind: ReactionBenchKind, integrator: IntegratorKind) -> (ReactionBench, Vec<f32>, Vec<Action>) {
    let config = ReactionBenchConfig { integrator, ..ReactionBenchConfig::new(DataSet::ChemGymRL) };
    let env = ReactionBench::new(kind, &config).unwrap();
    let obs = vec![0.0f32; env.observation_space().flat_dim()];
    let mut policy = ReactionPolicy::random(5, 7);
    let actions: Vec<Action> = (0..20).map(|_| policy.act(&obs)).collect();
    (env, obs, actions)
}

fn bench_steps(c: &mut Criterion) {
    for Case { name, kind, .. } in BENCHES {
        for integrator in IntegratorKind::ALL {
            let tag = integrator.name();
            let (mut env, mut obs, actions) = setup(kind, integrator);
            if integrator == IntegratorKind::Rk45 {
                // Resets do not integrate: measured once.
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
            }
            c.bench_function(&format!("rxn/{name}/step-random/{tag}"), |b| {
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
            c.bench_function(&format!("rxn/{name}/episode-random-20-steps/{tag}"), |b| {
                b.iter(|| {
                    env.reset_into(Some(0), &mut obs).unwrap();
                    for action in &actions {
                        black_box(env.step_into(action, &mut obs).unwrap());
                    }
                });
            });
        }
    }
}

fn bench_vec_env(c: &mut Criterion) {
    let mut reg = Registry::new();
    gomdp_chem::register(&mut reg);
    // (envs, fewest envs per rayon task): task size 1 is the default; n/2 gives one task per
    // core on this 2-core machine; n runs the batch on the calling thread (the sequential base).
    for (n_envs, per_task) in [(1usize, 1usize), (2, 1), (2, 2), (8, 1), (8, 4), (8, 8), (64, 1), (64, 32), (64, 64), (256, 1), (256, 256)] {
        let envs = (0..n_envs).map(|_| reg.make("gomdp/GenWurtzReact-v2", &EnvOptions::new()).unwrap()).collect();
        let mut vec_env = VecEnv::new(envs, AutoresetMode::SameStep).unwrap().with_min_envs_per_task(per_task);
        vec_env.reset(Some(0)).unwrap();
        let mut policy = ReactionPolicy::random(5, 3);
        let actions: Vec<Action> = (0..n_envs).map(|_| policy.act(&[])).collect();
        c.bench_function(&format!("rxn/GenWurtzReact-v2/vec-step/envs-{n_envs}/per-task-{per_task}"), |b| {
            b.iter(|| vec_env.step(black_box(&actions)).unwrap());
        });
    }
}

/// A timed workload: one call per invocation.
type Workload = Box<dyn FnMut()>;

/// Random-action steps of `kind` on `integrator` in 20-step episodes (reset every 20 calls).
fn steps(kind: ReactionBenchKind, integrator: IntegratorKind) -> Workload {
    let (mut env, mut obs, actions) = setup(kind, integrator);
    let mut idx = 20;
    Box::new(move || {
        if idx == 20 {
            env.reset_into(Some(0), &mut obs).unwrap();
            idx = 0;
        }
        black_box(env.step_into(&actions[idx], &mut obs).unwrap());
        idx += 1;
    })
}

/// Seeded resets of `kind` with a new seed every call.
fn resets(kind: ReactionBenchKind) -> Workload {
    let (mut env, mut obs, _) = setup(kind, IntegratorKind::Rk45);
    let mut seed = 0;
    Box::new(move || {
        seed += 1;
        black_box(env.reset_into(Some(seed), &mut obs).unwrap());
    })
}

/// Median and minimum µs per call of each workload over 41 interleaved rounds of 500 calls:
/// the workloads take turns, so load changes on a shared machine hit them alike, and the
/// fastest round estimates the time on a quiet core.
fn interleaved_times(workloads: &mut [Workload]) -> Vec<(f64, f64)> {
    let mut rounds: Vec<Vec<f64>> = vec![Vec::new(); workloads.len()];
    for _ in 0..41 {
        for (work, times) in workloads.iter_mut().zip(&mut rounds) {
            let start = Instant::now();
            for _ in 0..500 {
                work();
            }
            times.push(start.elapsed().as_secs_f64() * 1e6 / 500.0);
        }
    }
    rounds
        .iter_mut()
        .map(|times| {
            times.sort_by(f64::total_cmp);
            (times[times.len() / 2], times[0])
        })
        .collect()
}

/// Prints both integrators' per-step times from this run, their ratio and the speed-up over
/// the original's range (docs/chemgymrl-reference.md §9), and the seeded reset's.
fn summary(_: &mut Criterion) {
    println!("\nsummary (median [fastest] of 41 interleaved rounds of 500 calls, this run):");
    for Case { name, kind, step: (step_fast, step_slow), reset: (reset_fast, reset_slow) } in BENCHES {
        let mut workloads = vec![steps(kind, IntegratorKind::Rk45), steps(kind, IntegratorKind::OdeCrate), resets(kind)];
        let times = interleaved_times(&mut workloads);
        let ((fast, fast_min), (reference, reference_min), (reset, reset_min)) = (times[0], times[1], times[2]);
        println!(
            "{name} step: rk45 {fast:.2} [{fast_min:.2}] us = {:.0}-{:.0}x the original's {step_fast:.0}-{step_slow:.0} us; ode-crate {reference:.2} [{reference_min:.2}] us = {:.0}-{:.0}x; rk45/ode-crate speed-up {:.2} [{:.2}]",
            step_fast / fast,
            step_slow / fast,
            step_fast / reference,
            step_slow / reference,
            reference / fast,
            reference_min / fast_min,
        );
        println!("{name} seeded reset: {reset:.2} [{reset_min:.2}] us = {:.0}-{:.0}x the original's {reset_fast:.0}-{reset_slow:.0} us", reset_fast / reset, reset_slow / reset);
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(2)).warm_up_time(std::time::Duration::from_millis(500));
    targets = bench_steps, bench_vec_env, summary
}
criterion_main!(benches);
