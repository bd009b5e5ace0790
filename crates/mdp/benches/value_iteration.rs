//! Speed of one value-iteration sweep on random sparse MDPs (docs/benchmarks.md), beside the
//! machine's streaming-read bandwidth measured in the same run.
//!
//! `cargo bench -p gomdp-mdp --bench value_iteration`. Sweeps run in each row layout (masked,
//! the default; csr; padded) with f64 and f32 probabilities; whole solves are plain value
//! iteration, the certified f32 run and modified policy iteration. Every sweep bench reports its throughput
//! in bytes touched per second (criterion's `thrpt`), so it reads directly against the
//! `stream_read` line: a sweep at 1.0x is at the memory-bandwidth limit. The default sizes finish
//! in about six minutes on 2 cores; `GOMDP_BENCH_LARGE=1` adds S = 1e5, A = 96 (57.6M
//! transitions, about 0.8 GB per sweep and 1.5 GB of memory). Models are built outside the timed
//! closures from fixed seeds. The Python comparison against pymdptoolbox and mdptoolbox-hiive is
//! `bench/compare_vi.py`.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rayon::prelude::*;

use gomdp_mdp::sweep::{CompactModel, GatherPrecision, PackedMdp, Probability, RandomMdpConfig, RowLayout, StoppingRule, SweepConfig};

const SEED: u64 = 0;
const DISCOUNT: f64 = 0.99;

fn sizes() -> Vec<(usize, usize)> {
    let mut sizes = vec![(1_000, 4), (1_000, 96), (10_000, 4), (10_000, 96), (100_000, 4)];
    if std::env::var("GOMDP_BENCH_LARGE").is_ok_and(|v| v == "1") {
        sizes.push((100_000, 96));
    }
    sizes
}

fn model(n_states: usize, n_actions: usize) -> PackedMdp {
    PackedMdp::random(&RandomMdpConfig { n_states, n_actions, min_successors: 4, max_successors: 8, discount: DISCOUNT, seed: SEED })
        .expect("benchmark model parameters are valid")
}

fn id(kind: &str, n_states: usize, n_actions: usize) -> String {
    format!("{kind}/S-{n_states}/A-{n_actions}/succ-4-8/gamma-{DISCOUNT}/seed-{SEED}")
}

/// The memory-bandwidth reference: a parallel streaming read (sum) of 512 MiB of f64.
fn stream_read(c: &mut Criterion) {
    let data: Vec<f64> = (0..1usize << 26).into_par_iter().map(|i| (i % 7) as f64).collect();
    let mut group = c.benchmark_group("stream_read");
    group.throughput(Throughput::Bytes((data.len() * 8) as u64));
    group.bench_function("f64-512MiB-parallel-sum", |b| {
        b.iter(|| black_box(data.par_chunks(1 << 16).map(|c| c.iter().sum::<f64>()).sum::<f64>()));
    });
    group.finish();
}

fn bench_packed<P: Probability>(group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>, m: &PackedMdp<P>, kind: &str) {
    let n = m.n_states();
    let values: Vec<f64> = (0..n).map(|s| (s % 97) as f64 * 0.5).collect();
    let mut next = vec![0.0; n];
    let mut policy = vec![0u32; n];
    group.throughput(Throughput::Bytes(m.bytes_per_sweep()));
    group.bench_function(id(kind, n, m.n_actions()), |b| {
        b.iter(|| black_box(m.sweep(&values, &mut next, &mut policy).expect("buffers fit the model")));
    });
}

fn sweeps(c: &mut Criterion) {
    let mut group = c.benchmark_group("value_iteration_sweep");
    group.sample_size(10).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(3));
    for (n_states, n_actions) in sizes() {
        let packed = model(n_states, n_actions);
        // The default layout (masked), then the other two; all give identical sums.
        bench_packed(&mut group, &packed, "packed-f64");
        bench_packed(&mut group, &packed.to_f32(), "packed-f32");
        for (layout, name) in [(RowLayout::Csr, "csr"), (RowLayout::Padded, "padded")] {
            let other = packed.clone().with_layout(layout);
            bench_packed(&mut group, &other, &format!("packed-f64-{name}"));
            bench_packed(&mut group, &other.to_f32(), &format!("packed-f32-{name}"));
        }
        if n_states * n_actions <= 1_000_000 {
            // The crate's reference sweep over one CSR matrix per action, same bytes as packed-f64.
            let mdp = packed.to_discounted().expect("packed models convert");
            let values: Vec<f64> = (0..n_states).map(|s| (s % 97) as f64 * 0.5).collect();
            let mut next = vec![0.0; n_states];
            let mut policy = vec![0usize; n_states];
            group.throughput(Throughput::Bytes(packed.bytes_per_sweep()));
            group.bench_function(id("reference-per-action-csr", n_states, n_actions), |b| {
                b.iter(|| {
                    black_box(gomdp_mdp::bellman_sweep(mdp.transitions(), mdp.expected_rewards(), DISCOUNT, &values, &mut next, &mut policy))
                });
            });
        }
    }
    group.finish();
}

/// Whole solves with pymdptoolbox's span rule at epsilon = 0.01, the run `bench/compare_vi.py`
/// compares against mdptoolbox-hiive.
fn solves(c: &mut Criterion) {
    let mut group = c.benchmark_group("value_iteration_span_eps-0.01");
    group.sample_size(10).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(3));
    let config = SweepConfig { stopping: StoppingRule::Span { epsilon: 0.01 }, max_iterations: 100_000 };
    for (n_states, n_actions) in sizes() {
        let packed = model(n_states, n_actions);
        group.bench_function(id("packed-f64", n_states, n_actions), |b| {
            b.iter(|| black_box(packed.value_iteration(&config).expect("valid config")));
        });
        let compact = CompactModel::new(&packed);
        group.bench_function(id("compact-f32-certified", n_states, n_actions), |b| {
            b.iter(|| black_box(packed.value_iteration_compact(&compact, GatherPrecision::F32, &config).expect("valid config")));
        });
        group.bench_function(id("modified-policy-iteration-10", n_states, n_actions), |b| {
            b.iter(|| black_box(packed.modified_policy_iteration(&config, 10).expect("valid config")));
        });
    }
    group.finish();
}

criterion_group!(benches, stream_read, sweeps, solves);
criterion_main!(benches);
