//! Expected values of docs/theory-notes.md §7, each checked by three independent methods: union-find + Euler
//! characteristic, Z/2 rank of the boundary matrices, and (planar) holes on the dual lattice.

use super::*;
use crate::grid::OccupancyGrid;

fn grid_with(w: usize, h: usize, blocked: &[(usize, usize)]) -> OccupancyGrid {
    let mut g = OccupancyGrid::open(w, h).unwrap();
    for &(x, y) in blocked {
        g.set(x, y, false).unwrap();
    }
    g
}

fn check(grid: OccupancyGrid, boundary: Boundary, expect: (usize, usize, usize), tc: Option<u32>) {
    let k = CubicalComplex::new(grid, boundary).unwrap();
    let fast = betti_numbers(&k);
    assert_eq!((fast.b0, fast.b1, fast.b2), expect, "union-find + Euler");
    let rank = betti_numbers_mod2(&k, 100_000).unwrap();
    assert_eq!(rank, fast, "Z/2 rank");
    if boundary == Boundary::Planar {
        assert_eq!(Holes::of(&k).unwrap().count(), fast.b1, "dual-lattice holes");
    }
    assert_eq!(estimate_tc(&k).tc, tc);
}

#[test]
fn planar_expected_values() {
    use Boundary::Planar;
    check(OccupancyGrid::open(10, 10).unwrap(), Planar, (1, 0, 0), Some(1));
    check(grid_with(10, 10, &[(4, 4), (5, 4), (4, 5), (5, 5)]), Planar, (1, 1, 0), Some(2));
    let mut border = OccupancyGrid::open(10, 10).unwrap();
    border.block_rect(0, 4, 3, 6);
    check(border, Planar, (1, 0, 0), Some(1));
    let mut two = OccupancyGrid::open(12, 12).unwrap();
    two.block_rect(3, 3, 5, 5);
    two.block_rect(7, 7, 9, 9);
    check(two, Planar, (1, 2, 0), Some(3));
    check(grid_with(10, 10, &[(3, 3), (4, 4)]), Planar, (1, 1, 0), Some(2));
    let mut five = OccupancyGrid::open(20, 20).unwrap();
    for (x, y) in [(3, 3), (10, 3), (15, 8), (4, 14), (12, 15)] {
        five.block_rect(x, y, x + 2, y + 2);
    }
    check(five, Planar, (1, 5, 0), Some(3));
    let checker: Vec<_> = [1, 3, 5, 7].iter().flat_map(|&x| [1, 3, 5, 7].map(move |y| (x, y))).collect();
    check(grid_with(9, 9, &checker), Planar, (1, 16, 0), Some(3));
    let wall: Vec<_> = (0..6).map(|y| (4, y)).collect();
    check(grid_with(8, 6, &wall), Planar, (2, 0, 0), None);
    check(grid_with(3, 3, &[(1, 1)]), Planar, (1, 1, 0), Some(2));
    check(OccupancyGrid::new(3, 2, vec![false; 6]).unwrap(), Planar, (0, 0, 0), None);
}

#[test]
fn periodic_expected_values() {
    use Boundary::Periodic;
    check(OccupancyGrid::open(6, 6).unwrap(), Periodic, (1, 2, 1), Some(3));
    check(grid_with(6, 6, &[(2, 2)]), Periodic, (1, 2, 0), Some(3));
    check(grid_with(6, 6, &[(1, 1), (4, 4)]), Periodic, (1, 3, 0), Some(3));
    let row: Vec<_> = (0..6).map(|x| (x, 2)).collect();
    check(grid_with(6, 6, &row), Periodic, (1, 1, 0), Some(2));
    let mut cross = row.clone();
    cross.extend((0..6).map(|y| (3, y)));
    check(grid_with(6, 6, &cross), Periodic, (1, 0, 0), Some(1));
    check(OccupancyGrid::open(3, 3).unwrap(), Periodic, (1, 2, 1), Some(3));
}

#[test]
fn homotopy_type_and_category() {
    let k = CubicalComplex::new(OccupancyGrid::open(6, 6).unwrap(), Boundary::Periodic).unwrap();
    let est = estimate_tc(&k);
    assert_eq!((est.homotopy_type, est.cat), (HomotopyType::Torus, Some(3)));
    let k = CubicalComplex::new(grid_with(9, 9, &[(2, 2), (6, 6)]), Boundary::Planar).unwrap();
    let est = estimate_tc(&k);
    assert_eq!((est.homotopy_type, est.tc, est.cat), (HomotopyType::WedgeOfCircles(2), Some(3), Some(2)));
}

#[test]
fn hole_numbering_follows_row_major_first_square() {
    // Hole A top-left at cell (5,1), hole B at cell (1,4): A is found first in row-major order.
    let k = CubicalComplex::new(grid_with(8, 7, &[(5, 1), (1, 4)]), Boundary::Planar).unwrap();
    let holes = Holes::of(&k).unwrap();
    assert_eq!(holes.count(), 2);
    // The first missing dual square of the hole around cell (5,1) is (4,0).
    assert_eq!(holes.first_squares(), &[(4, 0), (0, 3)]);
    assert_eq!(holes.areas(), &[4, 4]);
}

/// Random grids: the three methods agree (property test).
#[test]
fn methods_agree_on_random_grids() {
    use proptest::prelude::*;
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    runner
        .run(&(3usize..9, 3usize..9, proptest::collection::vec(0u8..10, 81), any::<bool>()), |(w, h, cells, periodic)| {
            let free: Vec<bool> = cells[..w * h].iter().map(|c| *c >= 3).collect();
            let grid = OccupancyGrid::new(w, h, free).unwrap();
            let boundary = if periodic { Boundary::Periodic } else { Boundary::Planar };
            let k = CubicalComplex::new(grid, boundary).unwrap();
            let fast = betti_numbers(&k);
            prop_assert_eq!(betti_numbers_mod2(&k, 10_000).unwrap(), fast);
            if !periodic {
                prop_assert_eq!(Holes::of(&k).unwrap().count(), fast.b1);
            }
            Ok(())
        })
        .unwrap();
}
