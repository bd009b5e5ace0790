//! Expected values of docs/theory-notes.md §6 (per-pair cases) and §8 (length-bounded classes), and the
//! agreement of face flips (Algorithm 8.3), crossing words and collapse words (Prop. C).

use super::*;
use crate::grid::OccupancyGrid;

fn planar(w: usize, h: usize, blocked: &[(usize, usize)]) -> CubicalComplex {
    let mut g = OccupancyGrid::open(w, h).unwrap();
    for &(x, y) in blocked {
        g.set(x, y, false).unwrap();
    }
    CubicalComplex::new(g, Boundary::Planar).unwrap()
}

fn class_sizes(k: &CubicalComplex, s: (usize, usize), t: (usize, usize)) -> (usize, Vec<usize>) {
    let (s, t) = (k.grid().index(s.0, s.1), k.grid().index(t.0, t.1));
    let dag = ShortestPathDag::new(k, s).unwrap();
    let paths = dag.enumerate(t, 100_000).unwrap();
    let mut sizes: Vec<usize> = flip_classes(k, &paths).iter().map(Vec::len).collect();
    sizes.sort_unstable();
    (paths.len(), sizes)
}

#[test]
fn per_pair_cases_of_the_spec() {
    let open = planar(3, 3, &[]);
    assert_eq!(class_sizes(&open, (0, 0), (2, 2)), (6, vec![6]));
    assert_eq!(class_sizes(&open, (1, 1), (2, 2)), (2, vec![2]));
    let ring = planar(5, 5, &[(2, 2)]);
    assert_eq!(class_sizes(&ring, (0, 2), (4, 2)), (8, vec![4, 4]));
    assert_eq!(class_sizes(&ring, (0, 0), (4, 4)), (34, vec![17, 17]));
}

fn n_ell(k: &CubicalComplex, s: (usize, usize), t: (usize, usize), ells: &[u32]) -> Vec<usize> {
    let lab = PathLabeling::new(k).unwrap();
    let (s, t) = (k.grid().index(s.0, s.1), k.grid().index(t.0, t.1));
    ells.iter().map(|&l| length_bounded_classes(k, &lab, s, t, l, 1_000_000).unwrap().len()).collect()
}

#[test]
fn length_bounded_counts_of_the_spec() {
    let ring = planar(5, 5, &[(2, 2)]);
    assert_eq!(n_ell(&ring, (0, 2), (4, 2), &[6, 8, 14, 22, 30]), vec![2, 2, 4, 6, 8]);
    let lab = PathLabeling::new(&ring).unwrap();
    let lengths: Vec<u32> = length_bounded_classes(&ring, &lab, 10, 14, 30, 1_000_000).unwrap().iter().map(|c| c.length).collect();
    assert_eq!(lengths, vec![6, 6, 14, 14, 22, 22, 30, 30]);
    let two = planar(9, 4, &TWO_HOLES);
    assert_eq!(n_ell(&two, (0, 1), (8, 1), &[10, 12, 18, 22]), vec![2, 4, 8, 12]);
    let open = planar(6, 6, &[]);
    assert_eq!(n_ell(&open, (0, 0), (5, 5), &[10, 14, 20]), vec![1, 1, 1]);
}

#[test]
fn three_holes_geodesic_and_bounded_classes() {
    let three = planar(7, 5, &THREE_HOLES);
    assert_eq!(n_ell(&three, (0, 0), (6, 4), &[10, 12, 14, 16]), vec![5, 5, 6, 6]);
    let lab = PathLabeling::new(&three).unwrap();
    let geo = geodesic_classes(&three, &lab, 0, three.grid().index(6, 4), 100_000).unwrap();
    assert_eq!(geo.len(), 5);
}

/// Three single-cell holes in a 7 x 5 grid: 5 geodesic classes corner to corner (docs/theory-notes.md §8).
const THREE_HOLES: [(usize, usize); 3] = [(1, 1), (3, 3), (5, 1)];

/// Two single-cell holes in a 9 x 4 grid, in the start-goal row (docs/theory-notes.md §8: d = 10).
const TWO_HOLES: [(usize, usize); 2] = [(2, 1), (6, 1)];

/// Prop. C of docs/theory-notes.md §6: flip classes of Π(s, t) = distinct crossing words of the geodesics =
/// distinct collapse words, for every pair of several grids; and the DAG dynamic programme finds the
/// same classes with the same sizes without enumerating.
#[test]
fn flips_crossing_words_and_collapse_words_agree() {
    let grids = [planar(5, 5, &[(2, 2)]), planar(9, 4, &TWO_HOLES), planar(7, 5, &THREE_HOLES), planar(6, 5, &[(1, 1), (2, 2), (4, 2)])];
    for k in &grids {
        let crossing = PathLabeling::with_convention(k, WordConvention::Crossing).unwrap();
        let collapse = PathLabeling::with_convention(k, WordConvention::Collapse).unwrap();
        assert_eq!(crossing.n_generators(), collapse.n_generators());
        for s in k.vertices() {
            let dag = ShortestPathDag::new(k, s).unwrap();
            for t in k.vertices() {
                if t == s {
                    continue;
                }
                let paths = dag.enumerate(t, 100_000).unwrap();
                let classes = flip_classes(k, &paths);
                for class in &classes {
                    let w0 = crossing.word_of(k, &paths[class[0]]);
                    let c0 = collapse.word_of(k, &paths[class[0]]);
                    for &i in class {
                        assert_eq!(crossing.word_of(k, &paths[i]), w0);
                        assert_eq!(collapse.word_of(k, &paths[i]), c0);
                    }
                }
                let distinct: HashSet<ClassWord> = classes.iter().map(|c| crossing.word_of(k, &paths[c[0]])).collect();
                assert_eq!(distinct.len(), classes.len(), "distinct flip classes must have distinct words");
                let distinct_c: HashSet<ClassWord> = classes.iter().map(|c| collapse.word_of(k, &paths[c[0]])).collect();
                assert_eq!(distinct_c.len(), classes.len());
                let geo = geodesic_classes(k, &crossing, s, t, 1_000_000).unwrap();
                let mut dp_sizes: Vec<u128> = geo.iter().map(|c| c.geodesic_count).collect();
                let mut flip_sizes: Vec<u128> = classes.iter().map(|c| c.len() as u128).collect();
                dp_sizes.sort_unstable();
                flip_sizes.sort_unstable();
                assert_eq!(dp_sizes, flip_sizes);
            }
        }
    }
}

#[test]
fn printed_are_homotopic_agrees_with_partition() {
    let k = planar(5, 5, &[(2, 2)]);
    let dag = ShortestPathDag::new(&k, 10).unwrap();
    let paths = dag.enumerate(14, 100).unwrap();
    let classes = flip_classes(&k, &paths);
    for (i, a) in paths.iter().enumerate() {
        for (j, b) in paths.iter().enumerate() {
            let same = classes.iter().any(|c| c.contains(&i) && c.contains(&j));
            assert_eq!(are_homotopic_by_flips(&k, a, b), same);
        }
    }
}

#[test]
fn periodic_collapse_and_winding_words() {
    // Torus 6x6 with one obstacle: π₁ free of rank 2; a loop around the x direction is non-trivial.
    let mut g = OccupancyGrid::open(6, 6).unwrap();
    g.set(3, 3, false).unwrap();
    let k = CubicalComplex::new(g, Boundary::Periodic).unwrap();
    let lab = PathLabeling::new(&k).unwrap();
    assert_eq!((lab.convention(), lab.n_generators()), (WordConvention::Collapse, 2));
    let row: Vec<usize> = (0..7).map(|x| x % 6).collect();
    assert!(!lab.word_of(&k, &row).is_empty());
    // A loop around a face is trivial.
    assert!(lab.word_of(&k, &[0, 1, 7, 6, 0]).is_empty());
    // Full torus: winding vectors; going once around in x reads (1, 0).
    let full = CubicalComplex::new(OccupancyGrid::open(4, 4).unwrap(), Boundary::Periodic).unwrap();
    let lab = PathLabeling::new(&full).unwrap();
    assert_eq!(lab.word_of(&full, &[0, 1, 2, 3, 0]), vec![1, 0]);
    assert_eq!(lab.word_of(&full, &[0, 3, 2, 1, 0]), vec![-1, 0]);
    // Geodesic classes between antipodal points of the 4x4 torus: 4 lifts at distance 4.
    let geo = geodesic_classes(&full, &lab, 0, full.grid().index(2, 2), 10_000).unwrap();
    assert_eq!(geo.len(), 4);
    assert!(PathLabeling::with_convention(&full, WordConvention::Collapse).is_err());
    assert!(PathLabeling::with_convention(&full, WordConvention::Crossing).is_err());
}

#[test]
fn state_limit_is_a_clear_error() {
    let k = planar(9, 4, &TWO_HOLES);
    let lab = PathLabeling::new(&k).unwrap();
    let err = length_bounded_classes(&k, &lab, 9, 17, 60, 1000).unwrap_err().to_string();
    assert!(err.contains("above the limit 1000"), "{err}");
}

