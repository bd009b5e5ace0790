//! Thesis-scale sweep shards of chapter 5 (one chart of each density class, 660 episodes each) on
//! one core: 500 charts x (this time / 3) / 2 cores estimates the full thesis-scale sweep on a
//! 2-core machine. Moved from gomdp-nav with the sweep runner.
//!
//! Run with `cargo bench -p gomdp-experiments --bench nav_sweep`.

use criterion::{Criterion, criterion_group, criterion_main};

fn thesis_shards(c: &mut Criterion) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("thread pool");
    let config = gomdp_experiments::nav_sweep::SweepConfig::thesis(0);
    // The first chart of each class: shards 0 (low), 100 (medium) and 250 (high).
    c.bench_function("sweep/thesis-shards/low+medium+high/episodes-3x660/threads-1", |b| {
        b.iter(|| {
            pool.install(|| {
                [0, 100, 250].map(|s| gomdp_experiments::nav_sweep::run_shard(&config, s).expect("shard").len())
            })
        });
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = thesis_shards
}
criterion_main!(benches);
