//! Benchmarks of the topology pipeline: Betti numbers of 1000 x 1000 grids (target: well under a
//! second), dual-lattice holes, and the geodesic-class dynamic programme.

use criterion::{Criterion, criterion_group, criterion_main};
use gomdp_analysis::{Boundary, CubicalComplex, Holes, OccupancyGrid, PathLabeling, betti_numbers, geodesic_classes};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A `n x n` grid with square islands of side 3 at random places (fixed seed), ~`islands` of them.
fn island_grid(n: usize, islands: usize, seed: u64) -> OccupancyGrid {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut g = OccupancyGrid::open(n, n).unwrap();
    for _ in 0..islands {
        let x = rng.random_range(1..n - 4);
        let y = rng.random_range(1..n - 4);
        g.block_rect(x, y, x + 3, y + 3);
    }
    g
}

fn bench(c: &mut Criterion) {
    for (n, islands) in [(1000, 2000), (1000, 0)] {
        let grid = island_grid(n, islands, 1);
        let planar = CubicalComplex::new(grid.clone(), Boundary::Planar).unwrap();
        let periodic = CubicalComplex::new(grid, Boundary::Periodic).unwrap();
        c.bench_function(&format!("betti/planar-{n}x{n}/islands-{islands}"), |b| b.iter(|| betti_numbers(&planar)));
        c.bench_function(&format!("betti/periodic-{n}x{n}/islands-{islands}"), |b| b.iter(|| betti_numbers(&periodic)));
        c.bench_function(&format!("holes-dual/planar-{n}x{n}/islands-{islands}"), |b| b.iter(|| Holes::of(&planar).unwrap().count()));
    }
    let grid = island_grid(200, 12, 2);
    let k = CubicalComplex::new(grid, Boundary::Planar).unwrap();
    let lab = PathLabeling::new(&k).unwrap();
    let (s, t) = (0, 200 * 200 - 1);
    c.bench_function("geodesic-classes/planar-200x200/islands-12/corner-to-corner", |b| {
        b.iter(|| geodesic_classes(&k, &lab, s, t, 10_000_000).unwrap().len())
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).measurement_time(std::time::Duration::from_secs(3)).warm_up_time(std::time::Duration::from_secs(1));
    targets = bench
}
criterion_main!(benches);
