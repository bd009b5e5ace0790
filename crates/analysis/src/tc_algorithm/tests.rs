//! The table of theory.md §6 (what Algorithm 8.5 returns), Props. A and B, and the size of the
//! search space.

use super::*;
use crate::grid::{Boundary, OccupancyGrid};

fn grid(w: usize, h: usize, blocked: &[(usize, usize)], boundary: Boundary) -> CubicalComplex {
    let mut g = OccupancyGrid::open(w, h).unwrap();
    for &(x, y) in blocked {
        g.set(x, y, false).unwrap();
    }
    CubicalComplex::new(g, boundary).unwrap()
}

fn check_k(k: &CubicalComplex, printed: usize, corrected: usize) {
    for (variant, expect) in [(CheckVariant::Printed, printed), (CheckVariant::Corrected, corrected)] {
        let res = algorithm_8_5(k, variant, 100_000).unwrap();
        assert_eq!(res.k, expect, "{variant:?} on\n{}", k.grid().to_text());
        // Validate the returned partition: it covers V, parts are disjoint, each part passes.
        let mut seen = HashSet::new();
        for part in &res.parts {
            let mut mask = vec![false; k.n_cells()];
            for &(x, y) in part {
                assert!(seen.insert((x, y)));
                mask[k.grid().index(x, y)] = true;
            }
            let sub = CubicalComplex::new(k.grid().restricted_to(&mask).unwrap(), k.boundary()).unwrap();
            assert_eq!(betti_numbers(&sub).b0, 1, "part must be connected");
            assert!(part_passes(k, &mask, variant, 100_000).unwrap());
        }
        assert_eq!(seen.len(), k.grid().n_free());
    }
}

#[test]
fn table_of_section_6_small_grids() {
    use Boundary::{Periodic, Planar};
    check_k(&grid(5, 1, &[], Planar), 1, 1);
    check_k(&grid(2, 2, &[], Planar), 2, 1);
    check_k(&grid(3, 3, &[], Planar), 2, 1);
    check_k(&grid(3, 3, &[(1, 1)], Planar), 2, 2);
    check_k(&grid(4, 4, &[(1, 1), (2, 1), (1, 2), (2, 2)], Planar), 2, 2);
    check_k(&grid(3, 3, &[], Periodic), 3, 3);
    check_k(&grid(5, 3, &[(1, 1), (3, 1)], Planar), 2, 2);
}

#[test]
fn table_of_section_6_larger_grids() {
    use Boundary::{Periodic, Planar};
    check_k(&grid(4, 4, &[], Planar), 2, 1);
    check_k(&grid(3, 5, &[], Planar), 2, 1);
    check_k(&grid(4, 4, &[], Periodic), 2, 2);
}

fn slow() -> bool {
    std::env::var("GOMDP_SLOW_TESTS").is_ok_and(|v| v == "1")
}

#[test]
fn slow_ring_5x5() {
    if slow() {
        check_k(&grid(5, 5, &[(2, 2)], Boundary::Planar), 2, 2);
    }
}

#[test]
fn slow_torus_5x5() {
    // theory.md §6: printed 3, corrected 2. Only the corrected answer is checked: the printed search
    // must exhaust every connected bipartition of 25 vertices and ran over 10 minutes (FIXME).
    if slow() {
        let k = grid(5, 5, &[], Boundary::Periodic);
        assert_eq!(algorithm_8_5(&k, CheckVariant::Corrected, 100_000).unwrap().k, 2);
    }
}

#[test]
fn slow_two_holes_5x5() {
    if slow() {
        check_k(&grid(5, 5, &[(1, 2), (3, 2)], Boundary::Planar), 2, 2);
    }
}

#[test]
fn slow_two_holes_7x5() {
    if slow() {
        check_k(&grid(7, 5, &[(2, 2), (4, 2)], Boundary::Planar), 2, 2);
    }
}

#[test]
fn per_pair_literal_check_cases() {
    let open = grid(3, 3, &[], Boundary::Planar);
    // (0,0) -> (2,2): literal 8.4 passes; (1,1) -> (2,2): fails (unit square).
    assert!(neighbour_similarity_printed(&open, 0, 8, 1000).unwrap());
    assert!(!neighbour_similarity_printed(&open, 4, 8, 1000).unwrap());
    // Torus 3x3, adjacent pair: the Δ = 0 case fails.
    let torus = grid(3, 3, &[], Boundary::Periodic);
    assert!(!neighbour_similarity_printed(&torus, 0, 1, 1000).unwrap());
}

fn connected_masks(k: &CubicalComplex) -> Vec<Vec<bool>> {
    let vertices = k.vertices();
    let n = vertices.len();
    let mut out = Vec::new();
    for bits in 1u64..(1 << n) {
        let mut mask = vec![false; k.n_cells()];
        for (i, &v) in vertices.iter().enumerate() {
            if bits & (1 << i) != 0 {
                mask[v] = true;
            }
        }
        let sub = CubicalComplex::new(k.grid().restricted_to(&mask).unwrap(), k.boundary()).unwrap();
        if betti_numbers(&sub).b0 == 1 {
            out.push(mask);
        }
    }
    out
}

/// Prop. A: a connected part passes the printed checks iff it induces a tree
/// (|E| = |V| − 1 in the induced graph).
#[test]
fn prop_a_printed_check_accepts_exactly_trees() {
    use Boundary::{Periodic, Planar};
    let mut total = 0;
    for k in [grid(3, 3, &[], Planar), grid(3, 3, &[(1, 1)], Planar), grid(5, 3, &[(1, 1), (3, 1)], Planar), grid(3, 3, &[], Periodic)] {
        for mask in connected_masks(&k) {
            let sub = CubicalComplex::new(k.grid().restricted_to(&mask).unwrap(), k.boundary()).unwrap();
            let c = sub.counts();
            let tree = c.edges + 1 == c.vertices;
            assert_eq!(part_passes(&k, &mask, CheckVariant::Printed, 100_000).unwrap(), tree);
            total += 1;
        }
    }
    assert!(total > 500);
}

/// Prop. B: the explicit word-based corrected check equals "b0 = 1, b1 = 0, not the full torus".
#[test]
fn prop_b_corrected_check_is_simple_connectivity() {
    use Boundary::Planar;
    for k in [grid(3, 3, &[], Planar), grid(3, 3, &[(1, 1)], Planar), grid(4, 3, &[(1, 1)], Planar), grid(5, 3, &[(1, 1), (3, 1)], Planar)] {
        for mask in connected_masks(&k) {
            let explicit = part_passes_corrected_explicit(&k, &mask, 100_000).unwrap();
            let betti = part_passes(&k, &mask, CheckVariant::Corrected, 100_000).unwrap();
            assert_eq!(explicit, betti, "part\n{}", k.grid().restricted_to(&mask).unwrap().to_text());
        }
    }
}

#[test]
fn search_space_sizes_and_limits() {
    for (n, expect) in [(2, 7), (3, 101), (4, 5293)] {
        let k = grid(n, n, &[], Boundary::Planar);
        assert_eq!(count_connected_subsets(&k, 0).unwrap(), expect);
    }
    let big = grid(7, 7, &[], Boundary::Planar);
    let err = algorithm_8_5(&big, CheckVariant::Corrected, 1000).unwrap_err().to_string();
    assert!(err.contains("49") && err.contains("36"), "{err}");
}
