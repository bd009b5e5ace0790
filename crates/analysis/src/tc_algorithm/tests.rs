//! The table of docs/theory-notes.md §6 (what Algorithm 8.5 returns), Props. A and B, and the size of the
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

/// Checks k of the bitset search against docs/theory-notes.md §6 and, where the plain search is quick, against
/// [`algorithm_8_5_reference`]; validates every returned partition with the literal checks.
fn check_k(k: &CubicalComplex, printed: usize, corrected: usize) {
    for (variant, expect) in [(CheckVariant::Printed, printed), (CheckVariant::Corrected, corrected)] {
        let res = algorithm_8_5(k, variant).unwrap();
        assert_eq!(res.k, expect, "{variant:?} on\n{}", k.grid().to_text());
        validate_partition(k, &res);
        if k.grid().n_free() <= ALG85_REFERENCE_MAX_VERTICES {
            let reference = algorithm_8_5_reference(k, variant, 100_000).unwrap();
            assert_eq!(reference.k, expect, "reference {variant:?} on\n{}", k.grid().to_text());
            validate_partition(k, &reference);
        }
    }
}

/// The partition covers V, its parts are disjoint and connected, and each passes [`part_passes`].
fn validate_partition(k: &CubicalComplex, res: &PartitionResult) {
    assert_eq!(res.parts.len(), res.k);
    let mut seen = HashSet::new();
    for part in &res.parts {
        let mut mask = vec![false; k.n_cells()];
        for &(x, y) in part {
            assert!(seen.insert((x, y)));
            mask[k.grid().index(x, y)] = true;
        }
        let sub = CubicalComplex::new(k.grid().restricted_to(&mask).unwrap(), k.boundary()).unwrap();
        assert_eq!(betti_numbers(&sub).b0, 1, "part must be connected");
        assert!(part_passes(k, &mask, res.variant, 100_000).unwrap(), "{:?} part {part:?} fails", res.variant);
    }
    assert_eq!(seen.len(), k.grid().n_free());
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

#[test]
fn table_of_section_6_ring_and_two_holes_5x5_7x5() {
    use Boundary::Planar;
    check_k(&grid(5, 5, &[(2, 2)], Planar), 2, 2);
    check_k(&grid(5, 5, &[(1, 2), (3, 2)], Planar), 2, 2);
    check_k(&grid(7, 5, &[(2, 2), (4, 2)], Planar), 2, 2);
}

/// docs/theory-notes.md §6: on the 5 x 5 torus the printed search needs three parts (no connected bipartition
/// into two induced trees exists), the corrected one two.
#[test]
fn table_of_section_6_torus_5x5() {
    check_k(&grid(5, 5, &[], Boundary::Periodic), 3, 2);
}

/// The lower bound of the torus 5 x 5 value 3 without the search's pruning: of the 7 223 087
/// connected vertex sets containing a corner, none induces a tree whose complement induces a tree
/// too (as the degree count predicts: in a 4-regular graph both trees need |V| / 2 cells, and 25 is
/// odd). With Prop. A this is "no connected bipartition passes the printed checks".
#[test]
fn torus_5x5_has_no_bipartition_into_two_induced_trees() {
    let k = grid(5, 5, &[], Boundary::Periodic);
    let bits = vertex_set::VertexBits::new(&k).unwrap();
    let (adjacency, all) = (&bits.adjacency, bits.all());
    let (mut n_connected, mut n_tree_pairs) = (0u64, 0u64);
    vertex_set::enumerate_parts(vertex_set::Growth::Connected, 1, adjacency[0], 0, all, adjacency, &mut |set, _| {
        n_connected += 1;
        if set != all && bits.is_induced_tree(set) && bits.is_induced_tree(all & !set) {
            n_tree_pairs += 1;
        }
        true
    });
    assert_eq!((n_connected, n_tree_pairs), (7_223_087, 0));
}

/// Prop. A on the 5 x 5 torus itself, where the plain search is too slow: on an evenly spaced
/// sample of its connected bipartitions, the literal checks of Algorithms 8.3-8.4 accept a side iff
/// it induces a tree, and never accept both sides.
#[test]
fn torus_5x5_sampled_bipartitions_fail_the_literal_checks() {
    let k = grid(5, 5, &[], Boundary::Periodic);
    let bits = vertex_set::VertexBits::new(&k).unwrap();
    let (adjacency, all) = (&bits.adjacency, bits.all());
    let mut bipartitions = Vec::new();
    vertex_set::enumerate_parts(vertex_set::Growth::Connected, 1, adjacency[0], 0, all, adjacency, &mut |set, _| {
        if set != all && bits.is_connected(all & !set) {
            bipartitions.push(set);
        }
        true
    });
    let stride = bipartitions.len() / 150;
    let (mut sides, mut trees) = (0, 0);
    for &set in bipartitions.iter().step_by(stride) {
        let mut both = true;
        for side in [set, all & !set] {
            let literal = part_passes(&k, &bits.cell_mask(side, k.n_cells()), CheckVariant::Printed, 100_000).unwrap();
            assert_eq!(literal, bits.is_induced_tree(side), "{side:025b}");
            both &= literal;
            sides += 1;
            trees += usize::from(literal);
        }
        assert!(!both);
    }
    assert!(sides >= 300 && trees > 0, "{sides} sides, {trees} trees");
}

/// Two independent searches, one answer: the bitset search (closed-form checks, pruned
/// enumeration) and the plain search with the literal checks of Algorithms 8.3-8.4, on every small
/// planar and periodic complex of a seeded family (random obstacles, up to the reference's limit).
#[test]
fn bitset_search_agrees_with_reference_search() {
    use rand::RngExt;
    use rand_chacha::rand_core::SeedableRng;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(85);
    let mut complexes = vec![
        grid(3, 3, &[], Boundary::Periodic),
        grid(4, 3, &[], Boundary::Periodic),
        grid(4, 4, &[], Boundary::Periodic),
        grid(5, 3, &[], Boundary::Periodic),
        grid(4, 4, &[(1, 1)], Boundary::Periodic),
        grid(3, 3, &[(0, 0)], Boundary::Periodic),
        grid(4, 4, &[], Boundary::Planar),
        grid(4, 4, &[(1, 1), (2, 2)], Boundary::Planar),
        grid(5, 3, &[(1, 1), (3, 1)], Boundary::Planar),
    ];
    for _ in 0..24 {
        let (w, h) = (rng.random_range(3..=5), rng.random_range(3..=4));
        let boundary = if rng.random_bool(0.5) { Boundary::Planar } else { Boundary::Periodic };
        let blocked: Vec<(usize, usize)> = (0..w * h).filter(|_| rng.random_bool(0.2)).map(|c| (c % w, c / w)).collect();
        let k = grid(w, h, &blocked, boundary);
        if (1..=ALG85_REFERENCE_MAX_VERTICES).contains(&k.grid().n_free()) {
            complexes.push(k);
        }
    }
    assert!(complexes.len() > 25);
    let mut answers = HashSet::new();
    for k in &complexes {
        for variant in [CheckVariant::Printed, CheckVariant::Corrected] {
            let fast = algorithm_8_5(k, variant).unwrap();
            let reference = algorithm_8_5_reference(k, variant, 100_000).unwrap();
            assert_eq!(fast.k, reference.k, "{variant:?} on {:?}\n{}", k.boundary(), k.grid().to_text());
            validate_partition(k, &fast);
            answers.insert((variant, fast.k));
        }
    }
    // The family is not degenerate: it has answers 1, 2 and 3 (and more for scattered cells).
    for k in 1..=3 {
        assert!(answers.contains(&(CheckVariant::Corrected, k)) || answers.contains(&(CheckVariant::Printed, k)), "{answers:?}");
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
    let big = grid(7, 5, &[], Boundary::Periodic);
    let err = algorithm_8_5(&big, CheckVariant::Printed).unwrap_err().to_string();
    assert!(err.contains("Printed") && err.contains("is 35, above the limit 34"), "{err}");
    let err = algorithm_8_5(&grid(7, 6, &[], Boundary::Periodic), CheckVariant::Corrected).unwrap_err().to_string();
    assert!(err.contains("Corrected") && err.contains("is 42, above the limit 40"), "{err}");
    // Near the limits, the hardest inputs found: odd full tori for the printed check (three parts,
    // after every bipartition is ruled out), full tori for the corrected one.
    assert_eq!(algorithm_8_5(&grid(11, 3, &[], Boundary::Periodic), CheckVariant::Printed).unwrap().k, 3);
    assert_eq!(algorithm_8_5(&grid(8, 5, &[], Boundary::Periodic), CheckVariant::Corrected).unwrap().k, 2);
    let err = algorithm_8_5_reference(&grid(6, 3, &[], Boundary::Planar), CheckVariant::Printed, 1000).unwrap_err().to_string();
    assert!(err.contains("reference search") && err.contains("is 18, above the limit 16"), "{err}");
    let err = count_connected_subsets(&grid(9, 8, &[], Boundary::Planar), 0).unwrap_err().to_string();
    assert!(err.contains("72") && err.contains("64"), "{err}");
}

/// Subsets of a small complex, each as a `u64` mask and as a cell mask.
fn all_subsets(k: &CubicalComplex) -> Vec<(u64, Vec<bool>)> {
    let vertices = k.vertices();
    (1u64..(1 << vertices.len()))
        .map(|bits| {
            let mut mask = vec![false; k.n_cells()];
            for (i, &v) in vertices.iter().enumerate() {
                mask[v] = bits & (1 << i) != 0;
            }
            (bits, mask)
        })
        .collect()
}

/// The closed forms of the bitset search equal the checks they stand for, on every subset:
/// induced tree = literal printed check (Prop. A), χ = 1 = Betti-number corrected check (Prop. B),
/// including periodic complexes and the full torus.
#[test]
fn closed_form_checks_equal_part_passes() {
    use Boundary::{Periodic, Planar};
    for k in [grid(3, 3, &[], Periodic), grid(4, 3, &[(1, 1)], Periodic), grid(3, 4, &[], Planar), grid(4, 3, &[(1, 1)], Planar)] {
        let bits = vertex_set::VertexBits::new(&k).unwrap();
        for (mask_bits, mask) in all_subsets(&k) {
            let sub = CubicalComplex::new(k.grid().restricted_to(&mask).unwrap(), k.boundary()).unwrap();
            let corrected = part_passes(&k, &mask, CheckVariant::Corrected, 1000).unwrap();
            assert_eq!(bits.is_simply_connected(mask_bits), corrected, "{mask_bits:b}");
            if betti_numbers(&sub).b0 == 1 {
                let printed = part_passes(&k, &mask, CheckVariant::Printed, 100_000).unwrap();
                assert_eq!(bits.is_induced_tree(mask_bits), printed, "{mask_bits:b}");
            }
            let c = sub.counts();
            assert_eq!(bits.n_edges(mask_bits) as usize, c.edges);
            assert_eq!(bits.components(mask_bits), betti_numbers(&sub).b0);
        }
    }
}

/// The pruned enumeration reports exactly the induced subtrees containing the root, once each, and
/// the plain one every connected subset.
#[test]
fn enumerations_are_exact() {
    use Boundary::{Periodic, Planar};
    for k in [grid(3, 3, &[], Periodic), grid(4, 4, &[], Planar), grid(4, 3, &[(2, 1)], Periodic)] {
        let bits = vertex_set::VertexBits::new(&k).unwrap();
        let (adjacency, all) = (&bits.adjacency, bits.all());
        let mut trees = Vec::new();
        vertex_set::enumerate_parts(vertex_set::Growth::InducedTree, 1, adjacency[0], 0, all, adjacency, &mut |set, _| {
            trees.push(set);
            true
        });
        let mut connected = Vec::new();
        vertex_set::enumerate_parts(vertex_set::Growth::Connected, 1, adjacency[0], 0, all, adjacency, &mut |set, _| {
            connected.push(set);
            true
        });
        let brute_trees: Vec<u64> = (1..=all).filter(|&m| m & 1 == 1 && bits.is_induced_tree(m)).collect();
        let brute_connected: Vec<u64> = (1..=all).filter(|&m| m & 1 == 1 && bits.is_connected(m)).collect();
        let (n_trees, n_connected) = (trees.len(), connected.len());
        trees.sort_unstable();
        trees.dedup();
        connected.sort_unstable();
        connected.dedup();
        assert_eq!((n_trees, n_connected), (trees.len(), connected.len()), "a subset reported twice");
        assert_eq!(trees, brute_trees);
        assert_eq!(connected, brute_connected);
    }
}

/// The essential-loop prune is sound (no superset of a flagged set is simply connected) and not
/// vacuous, on planar grids with holes and on periodic grids.
#[test]
fn essential_loops_rule_out_every_superset() {
    use Boundary::{Periodic, Planar};
    for k in [grid(3, 3, &[], Periodic), grid(4, 3, &[(1, 1)], Periodic), grid(4, 4, &[(1, 1)], Planar), grid(5, 3, &[(1, 1), (3, 1)], Planar)] {
        let bits = vertex_set::VertexBits::with_homology(&k).unwrap();
        let all = bits.all();
        let simply: Vec<u64> = (1..=all).filter(|&m| bits.is_simply_connected(m)).collect();
        let mut flagged = 0;
        for mask in 1..=all {
            if bits.has_essential_loop(mask) {
                flagged += 1;
                assert!(!simply.iter().any(|&s| s & mask == mask), "{mask:b} on\n{}", k.grid().to_text());
            }
        }
        assert!(flagged > 0);
    }
}
