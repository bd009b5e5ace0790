//! All shortest paths between two cells as a DAG (thesis Algorithm 8.2), with exact path counts and
//! enumeration under a limit.

use std::collections::VecDeque;

use crate::complex::CubicalComplex;
use crate::error::{Error, Result};

/// A path as a sequence of vertex ids (cell indices), endpoints included.
pub type GridPath = Vec<usize>;

/// Breadth-first distances and parent sets from a source (thesis Algorithm 8.2, lines 1–15).
///
/// `parents(v)` holds every neighbour `u` with `d(u) = d(v) − 1`, so the shortest paths from the
/// source to `t` are exactly the parent chains from `t` back to the source: the DAG represents all of
/// them without materialising any.
#[derive(Debug, Clone)]
pub struct ShortestPathDag {
    source: usize,
    dist: Vec<u32>,
    parents: Vec<Vec<usize>>,
}

/// Distance of an unreachable vertex.
pub const UNREACHABLE: u32 = u32::MAX;

impl ShortestPathDag {
    /// Runs the breadth-first search of Algorithm 8.2 from `source`.
    pub fn new(complex: &CubicalComplex, source: usize) -> Result<Self> {
        if !complex.is_vertex(source) {
            let (x, y) = complex.grid().coords(source);
            return Err(Error::InvalidCell { x, y, reason: "source is not a free cell".into() });
        }
        let n = complex.n_cells();
        let mut dist = vec![UNREACHABLE; n];
        let mut parents = vec![Vec::new(); n];
        let mut queue = VecDeque::new();
        dist[source] = 0;
        queue.push_back(source);
        while let Some(u) = queue.pop_front() {
            for v in complex.neighbors(u) {
                if dist[v] == UNREACHABLE {
                    dist[v] = dist[u] + 1;
                    parents[v].push(u);
                    queue.push_back(v);
                } else if dist[v] == dist[u] + 1 {
                    parents[v].push(u);
                }
            }
        }
        Ok(ShortestPathDag { source, dist, parents })
    }

    /// The source vertex.
    #[must_use]
    pub fn source(&self) -> usize {
        self.source
    }

    /// d(source, v), [`UNREACHABLE`] if no path exists.
    #[must_use]
    pub fn distance(&self, v: usize) -> u32 {
        self.dist.get(v).copied().unwrap_or(UNREACHABLE)
    }

    /// All distances, indexed by cell.
    #[must_use]
    pub fn distances(&self) -> &[u32] {
        &self.dist
    }

    /// Predecessors of `v` on shortest paths from the source.
    #[must_use]
    pub fn parents(&self, v: usize) -> &[usize] {
        self.parents.get(v).map_or(&[], Vec::as_slice)
    }

    /// Vertices in order of increasing distance (a topological order of the DAG), reachable ones only.
    #[must_use]
    pub fn topological_order(&self) -> Vec<usize> {
        let mut order: Vec<usize> = (0..self.dist.len()).filter(|&v| self.dist[v] != UNREACHABLE).collect();
        order.sort_by_key(|&v| (self.dist[v], v));
        order
    }

    /// |Π(source, t)| as an exact integer, `None` if it exceeds `u128` (or 0 if unreachable).
    #[must_use]
    pub fn path_count(&self, target: usize) -> Option<u128> {
        self.counts_to(target, |a: u128, b: u128| a.checked_add(b), 1u128)
    }

    /// |Π(source, t)| as a float (never overflows for grids up to about 10⁵ cells across).
    #[must_use]
    pub fn path_count_f64(&self, target: usize) -> f64 {
        self.counts_to(target, |a: f64, b: f64| Some(a + b), 1.0).unwrap_or(f64::INFINITY)
    }

    fn counts_to<T: Copy + Default>(&self, target: usize, add: impl Fn(T, T) -> Option<T>, one: T) -> Option<T> {
        if self.distance(target) == UNREACHABLE {
            return Some(T::default());
        }
        let mut count: Vec<Option<T>> = vec![Some(T::default()); self.dist.len()];
        count[self.source] = Some(one);
        for v in self.topological_order() {
            if v == self.source {
                continue;
            }
            let mut acc = Some(T::default());
            for &p in &self.parents[v] {
                acc = match (acc, count[p]) {
                    (Some(a), Some(b)) => add(a, b),
                    _ => None,
                };
            }
            count[v] = acc;
            if v == target {
                break;
            }
        }
        count[target]
    }

    /// Materialises Π(source, t) (thesis Algorithm 8.2, BACKTRACK), in lexicographic order of the
    /// parent choices; errors with [`Error::TooLarge`] before allocating if there are more than `limit`.
    pub fn enumerate(&self, target: usize, limit: usize) -> Result<Vec<GridPath>> {
        if self.distance(target) == UNREACHABLE {
            return Ok(Vec::new());
        }
        let count = self.path_count(target);
        if count.is_none_or(|c| c > limit as u128) {
            return Err(Error::TooLarge {
                what: "number of shortest paths".into(),
                size: count.map_or_else(|| format!("{:.3e}", self.path_count_f64(target)), |c| c.to_string()),
                limit: limit.to_string(),
            });
        }
        let len = self.dist[target] as usize + 1;
        let mut out = Vec::new();
        let mut path = vec![0usize; len];
        self.backtrack(target, len - 1, &mut path, &mut out);
        Ok(out)
    }

    fn backtrack(&self, v: usize, pos: usize, path: &mut GridPath, out: &mut Vec<GridPath>) {
        path[pos] = v;
        if v == self.source {
            out.push(path.clone());
            return;
        }
        for &p in &self.parents[v] {
            self.backtrack(p, pos - 1, path, out);
        }
    }

    /// One shortest path to `target` (first parents), `None` if unreachable.
    #[must_use]
    pub fn one_path(&self, target: usize) -> Option<GridPath> {
        if self.distance(target) == UNREACHABLE {
            return None;
        }
        let mut path = vec![target];
        let mut v = target;
        while v != self.source {
            v = self.parents[v][0];
            path.push(v);
        }
        path.reverse();
        Some(path)
    }
}

/// Binomial coefficient C(n, k) as `u128` (exact for the sizes used in tests).
#[must_use]
pub fn binomial(n: u64, k: u64) -> u128 {
    let k = k.min(n - k.min(n));
    let mut acc: u128 = 1;
    for i in 0..k {
        acc = acc * u128::from(n - i) / u128::from(i + 1);
    }
    acc
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::{Boundary, OccupancyGrid};

    fn open(w: usize, h: usize) -> CubicalComplex {
        CubicalComplex::new(OccupancyGrid::open(w, h).unwrap(), Boundary::Planar).unwrap()
    }

    #[test]
    fn corner_to_corner_counts_are_binomials() {
        // docs/theory-notes.md §6: 70 for 5x5, 48 620 for 10x10, 3.5e10 for 20x20.
        for (n, expect) in [(5usize, 70u128), (10, 48_620), (20, 35_345_263_800)] {
            let k = open(n, n);
            let dag = ShortestPathDag::new(&k, 0).unwrap();
            let t = n * n - 1;
            assert_eq!(dag.path_count(t), Some(expect));
            assert_eq!(expect, binomial(2 * (n as u64 - 1), n as u64 - 1));
        }
    }

    #[test]
    fn all_pairs_sums_match_spec() {
        // Sum over all ordered pairs (s, t), s != t: 2.8e6 for 10x10 (docs/theory-notes.md §6).
        let k = open(10, 10);
        let mut total: u128 = 0;
        for s in 0..100 {
            let dag = ShortestPathDag::new(&k, s).unwrap();
            for t in 0..100 {
                if t != s {
                    total += dag.path_count(t).unwrap();
                }
            }
        }
        assert!((2.75e6..2.85e6).contains(&(total as f64)), "{total}");
    }

    #[test]
    fn enumeration_matches_count_and_respects_limit() {
        let k = open(5, 5);
        let dag = ShortestPathDag::new(&k, 0).unwrap();
        let paths = dag.enumerate(24, 1000).unwrap();
        assert_eq!(paths.len(), 70);
        let mut sorted = paths.clone();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), 70);
        for p in &paths {
            assert_eq!(p.len(), 9);
            assert!(p.windows(2).all(|w| k.edge_between(w[0], w[1]).is_some()));
        }
        let err = dag.enumerate(24, 69).unwrap_err().to_string();
        assert!(err.contains("70") && err.contains("69"), "{err}");
        let big = open(200, 200);
        let dag = ShortestPathDag::new(&big, 0).unwrap();
        assert_eq!(dag.path_count(200 * 200 - 1), None);
        assert!(dag.enumerate(200 * 200 - 1, 10).is_err());
    }
}
