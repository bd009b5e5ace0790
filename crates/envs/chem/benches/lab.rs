//! Speed of the extraction and distillation benches against the original (docs/chemgymrl-reference.md §9, 2-core Xeon:
//! GenWurtzExtract-v2 240-260 µs per step and 440-470 µs per reset, WaterOilExtract-v0 175-220 /
//! 340-375 µs, GenWurtzDistill-v2 365-370 / 420-425 µs; random actions):
//! `cargo bench -p gomdp-chem --bench lab`. Step timings exclude the resets between episodes.
//! Every env runs twice in the same run: with the fast kernels (`.../fast/...`) and with the plain
//! reference kernels they are tested against (`.../reference/...`: one `exp` per layer per pixel
//! in the layer image, the plain `mix`, the generic reactor for DiT's salt step), so the ratio is
//! measured under the same load; the load average is printed before and after. `lab/mix/...`
//! times `mix` alone, fast against reference.

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use gomdp_chem::{DataSet, DistillBench, DistillConfig, ExtractBench, ExtractConfig, ExtractKind, Kernels, LayeredVessel};
use gomdp_core::{Action, Env, EnvRng, Space};

fn random_actions(space: &Space, n: usize) -> Vec<Action> {
    let mut rng = EnvRng::from_seed(7);
    (0..n).map(|_| space.sample(rng.rng())).collect()
}

fn bench_env(c: &mut Criterion, name: &str, env: &mut dyn Env) {
    let mut obs = vec![0.0f32; env.observation_space().flat_dim()];
    let actions = random_actions(env.action_space(), 4096);
    c.bench_function(&format!("lab/{name}/reset"), |b| {
        let mut seed = 0;
        b.iter(|| {
            seed += 1;
            black_box(env.reset_into(Some(seed), &mut obs).unwrap());
        });
    });
    c.bench_function(&format!("lab/{name}/step-random"), |b| {
        b.iter_custom(|iters| {
            let mut spent = Duration::ZERO;
            let mut seed = 0;
            env.reset_into(Some(seed), &mut obs).unwrap();
            for k in 0..iters {
                let action = &actions[(k as usize) % actions.len()];
                let start = Instant::now();
                let result = env.step_into(action, &mut obs).unwrap();
                spent += start.elapsed();
                if result.terminated || result.truncated {
                    seed += 1;
                    env.reset_into(Some(seed), &mut obs).unwrap();
                }
            }
            spent
        });
    });
}

/// `LayerState::mix` alone (`lab/mix/GenWurtzExtract-v2-states/<kernels>`, time per call): after
/// each step of random GenWurtzExtract-v2 episodes, the three working vessels and the stock
/// vessel the step poured from, if any (the vessels a step mixes), each mixed as its slot's next
/// call (so work arrays carry over from the same vessel's previous mix, as in the bench) with
/// t in the proportions of the bench's calls: 0.01 (settling after an action), 0 (after a stock
/// pour or a settle action; 38 % of calls), −0.4 (shaking) and 0.16 (a settle action).
fn bench_mix(c: &mut Criterion) {
    const TIMES: [f64; 16] = [0.01, 0.0, 0.01, 0.0, 0.01, -0.4, 0.0, 0.01, 0.01, 0.0, 0.16, 0.0, 0.01, 0.01, 0.0, 0.01];
    let mut env = ExtractBench::new(ExtractKind::WurtzV2, &ExtractConfig::new(DataSet::ChemGymRL)).unwrap();
    let mut obs = vec![0.0f32; env.observation_space().flat_dim()];
    let mut steps: Vec<(Vec<(usize, LayeredVessel)>, f64)> = Vec::new();
    env.reset_into(Some(0), &mut obs).unwrap();
    for (k, action) in random_actions(env.action_space(), 400).iter().enumerate() {
        let result = env.step_into(action, &mut obs).unwrap();
        let stock = match action {
            Action::Discrete(a) if (25..30).contains(a) => Some(3),
            Action::Discrete(a) if (30..35).contains(a) => Some(4),
            _ => None,
        };
        let mixed = env.vessels().iter().enumerate().filter(|(v, _)| *v < 3 || Some(*v) == stock).map(|(v, lv)| (v, lv.clone()));
        steps.push((mixed.collect(), TIMES[k % TIMES.len()]));
        if result.terminated || result.truncated {
            env.reset_into(Some(k as u64 + 1), &mut obs).unwrap();
        }
    }
    for (label, kernels) in [("fast", Kernels::Fast), ("reference", Kernels::Reference)] {
        c.bench_function(&format!("lab/mix/GenWurtzExtract-v2-states/{label}"), |b| {
            let mut work = env.vessels().to_vec();
            b.iter_custom(|iters| {
                // One timed batch per recorded step; the time is scaled to one call.
                let (mut spent, mut calls) = (Duration::ZERO, 0u64);
                for k in 0..iters {
                    let (vessels, t) = &steps[k as usize % steps.len()];
                    for (v, lv) in vessels {
                        work[*v].clone_from(lv);
                    }
                    let start = Instant::now();
                    for (v, _) in vessels {
                        work[*v].mix_with(*t, kernels).unwrap();
                    }
                    spent += start.elapsed();
                    calls += vessels.len() as u64;
                    black_box(&work);
                }
                spent.mul_f64(iters as f64 / calls as f64)
            });
        });
    }
}

fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg").unwrap_or_default().trim().to_owned()
}

fn benches(c: &mut Criterion) {
    eprintln!("load average before: {}", load_average());
    bench_mix(c);
    for (label, kernels) in [("fast", Kernels::Fast), ("reference", Kernels::Reference)] {
        let mut ext = ExtractBench::new(ExtractKind::WurtzV2, &ExtractConfig::new(DataSet::ChemGymRL)).unwrap();
        ext.set_kernels(kernels);
        bench_env(c, &format!("GenWurtzExtract-v2/{label}"), &mut ext);
        let mut oil = ExtractBench::new(ExtractKind::WaterOilV0, &ExtractConfig::new(DataSet::ChemGymRL)).unwrap();
        oil.set_kernels(kernels);
        bench_env(c, &format!("WaterOilExtract-v0/{label}"), &mut oil);
        let mut dit = DistillBench::new(&DistillConfig::new(DataSet::ChemGymRL)).unwrap();
        dit.set_kernels(kernels);
        bench_env(c, &format!("GenWurtzDistill-v2/{label}"), &mut dit);
    }
    eprintln!("load average after: {}", load_average());
}

criterion_group! {
    name = lab;
    config = Criterion::default().sample_size(20).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(2));
    targets = benches
}
criterion_main!(lab);
