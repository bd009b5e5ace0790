//! Benchmarks of Algorithm 8.5: the bitset search against the plain reference search on the same
//! small torus (their ratio), and the bitset search on the 5 x 5 torus of docs/theory-notes.md §6 and on the
//! odd torus at the printed variant's size limit.

use criterion::{Criterion, criterion_group, criterion_main};
use gomdp_analysis::{Boundary, CheckVariant, CubicalComplex, OccupancyGrid, algorithm_8_5, algorithm_8_5_reference};

fn torus(w: usize, h: usize) -> CubicalComplex {
    CubicalComplex::new(OccupancyGrid::open(w, h).unwrap(), Boundary::Periodic).unwrap()
}

fn bench(c: &mut Criterion) {
    let small = torus(4, 4);
    for (name, variant) in [("printed", CheckVariant::Printed), ("corrected", CheckVariant::Corrected)] {
        c.bench_function(&format!("algorithm-8-5/torus-4x4/{name}/reference"), |b| b.iter(|| algorithm_8_5_reference(&small, variant, 100_000).unwrap().k));
        c.bench_function(&format!("algorithm-8-5/torus-4x4/{name}/bitset"), |b| b.iter(|| algorithm_8_5(&small, variant).unwrap().k));
    }
    let five = torus(5, 5);
    c.bench_function("algorithm-8-5/torus-5x5/printed/bitset", |b| b.iter(|| algorithm_8_5(&five, CheckVariant::Printed).unwrap().k));
    c.bench_function("algorithm-8-5/torus-5x5/corrected/bitset", |b| b.iter(|| algorithm_8_5(&five, CheckVariant::Corrected).unwrap().k));
    let limit = torus(11, 3);
    c.bench_function("algorithm-8-5/torus-11x3/printed/bitset", |b| b.iter(|| algorithm_8_5(&limit, CheckVariant::Printed).unwrap().k));
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).measurement_time(std::time::Duration::from_secs(3)).warm_up_time(std::time::Duration::from_secs(1));
    targets = bench
}
criterion_main!(benches);
