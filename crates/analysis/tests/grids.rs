//! Grid files under tests/data: parsing, topology and path classes end to end.

use std::path::Path;

use gomdp_analysis::{Boundary, CubicalComplex, OccupancyGrid, PathLabeling, estimate_tc, geodesic_classes, length_bounded_classes};

fn data(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name)
}

#[test]
fn three_holes_file_end_to_end() {
    let grid = OccupancyGrid::read(&data("three_holes.txt")).unwrap();
    let k = CubicalComplex::new(grid, Boundary::Planar).unwrap();
    let est = estimate_tc(&k);
    assert_eq!((est.betti.b0, est.betti.b1, est.tc), (1, 3, Some(3)));
    let lab = PathLabeling::new(&k).unwrap();
    let (s, t) = (k.grid().index(0, 0), k.grid().index(6, 4));
    assert_eq!(geodesic_classes(&k, &lab, s, t, 100_000).unwrap().len(), 5);
    let counts: Vec<usize> = [10, 12, 14, 16].iter().map(|&l| length_bounded_classes(&k, &lab, s, t, l, 1_000_000).unwrap().len()).collect();
    assert_eq!(counts, vec![5, 5, 6, 6]);
    // Each representative is a path of the stated length between s and t through free cells.
    for class in length_bounded_classes(&k, &lab, s, t, 16, 1_000_000).unwrap() {
        assert_eq!(class.representative.len() as u32, class.length + 1);
        assert_eq!(class.representative.first(), Some(&(0, 0)));
        assert_eq!(class.representative.last(), Some(&(6, 4)));
        assert!(class.representative.iter().all(|&(x, y)| k.grid().is_free(x, y)));
    }
}

#[test]
fn bad_files_give_clear_errors() {
    let err = OccupancyGrid::read(&data("bad_char.txt")).unwrap_err().to_string();
    assert!(err.contains("bad_char.txt") && err.contains("line 2, column 3"), "{err}");
    let err = OccupancyGrid::read(&data("missing.txt")).unwrap_err().to_string();
    assert!(err.contains("missing.txt"), "{err}");
}

/// `gomdp analyze paths --max-len 1000000000` used to search until the state limit with no
/// output; a bound above the documented maximum is refused at once, naming both numbers.
#[test]
fn a_path_length_bound_beyond_the_limit_is_refused() {
    let grid = OccupancyGrid::read(&data("three_holes.txt")).unwrap();
    let k = CubicalComplex::new(grid, Boundary::Planar).unwrap();
    let lab = PathLabeling::new(&k).unwrap();
    let (s, t) = (k.grid().index(0, 0), k.grid().index(6, 4));
    let err = length_bounded_classes(&k, &lab, s, t, 1_000_000_000, 1_000_000).unwrap_err().to_string();
    assert_eq!(err, format!("the path length bound is 1000000000, above the limit {}", gomdp_analysis::MAX_PATH_LENGTH));
    // The limit itself is accepted; here it finds more classes than the bound 16 and stops at the state limit.
    let err = length_bounded_classes(&k, &lab, s, t, gomdp_analysis::MAX_PATH_LENGTH, 10_000).unwrap_err().to_string();
    assert!(err.contains("search states"), "{err}");
}
