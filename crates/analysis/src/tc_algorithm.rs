//! Thesis Algorithms 8.3–8.5 (appendix 8.1): the per-pair homotopy and neighbour-similarity checks
//! and the partition search, both as printed and as corrected to their stated intent.
//!
//! What Algorithm 8.5 computes (theory.md §6): it partitions the vertex set V, not V × V, so it is
//! not TC. As printed (Algorithm 8.4 requires DROPHEAD(σ) ∈ Π(s, t)), a connected part passes iff
//! it induces a tree (Prop. A), so it answers 2 on an open grid; corrected ("each part has TC 1"),
//! a part passes iff its sub-complex is simply connected (Prop. B), so it returns the minimum number
//! of connected, simply connected parts. Use [`crate::estimate_tc`] for TC itself.
//!
//! Cost: exponential in |V| (connected partitions) times, for the printed check, the number of
//! shortest paths (exponential in the diameter). Grids are limited to [`ALG85_MAX_VERTICES`] free cells.

use std::collections::{HashMap, HashSet};

use crate::complex::CubicalComplex;
use crate::error::{Error, Result};
use crate::homotopy::{PathLabeling, flip_classes, geodesic_classes};
use crate::paths::{GridPath, ShortestPathDag, UNREACHABLE};
use crate::topology::betti_numbers;

/// The largest number of free cells Algorithm 8.5 accepts (partition enumeration is exponential).
pub const ALG85_MAX_VERTICES: usize = 36;

/// Which reading of Algorithm 8.4 a check uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CheckVariant {
    /// Algorithms 8.3 + 8.4 as printed: per ordered pair, one flip class, and every shortest path
    /// from a neighbour s′ must reduce to a path of Π(s, t) by DROPHEAD / PREPEND (and likewise at t).
    Printed,
    /// Corrected to the stated intent: for s′ ~ s, [edge(s, s′)·σ′] = [σ], for t′ ~ t,
    /// [σ″·edge(t′, t)] = [σ], and one class per pair; by Prop. B the same as b0 = 1, b1 = 0 and not
    /// the full torus.
    Corrected,
}

/// Algorithm 8.4 as printed for one pair (s, t) of `complex`; Π(s, t) is enumerated under `path_limit`.
pub fn neighbour_similarity_printed(complex: &CubicalComplex, s: usize, t: usize, path_limit: usize) -> Result<bool> {
    let from_s = ShortestPathDag::new(complex, s)?;
    let from_t = ShortestPathDag::new(complex, t)?;
    if from_s.distance(t) == UNREACHABLE {
        return Ok(false);
    }
    let base: HashSet<GridPath> = from_s.enumerate(t, path_limit)?.into_iter().collect();
    // SIMILARFROMSPRIME (lines 19–35).
    for s_prime in complex.neighbors(s) {
        let delta = i64::from(from_t.distance(s_prime)) - i64::from(from_t.distance(s));
        let sigma = ShortestPathDag::new(complex, s_prime)?.enumerate(t, path_limit)?;
        for path in &sigma {
            let drophead: GridPath = path[1..].to_vec();
            let mut prepend = vec![s];
            prepend.extend_from_slice(path);
            let hit = match delta {
                1 => base.contains(&drophead),
                -1 => base.contains(&prepend),
                _ => base.contains(&drophead) || base.contains(&prepend),
            };
            if !hit {
                return Ok(false);
            }
        }
    }
    // SIMILARTOTPRIME (lines 36–52).
    for t_prime in complex.neighbors(t) {
        let delta = i64::from(from_s.distance(t_prime)) - i64::from(from_s.distance(t));
        let sigma = from_s.enumerate(t_prime, path_limit)?;
        for path in &sigma {
            let droptail: GridPath = path[..path.len() - 1].to_vec();
            let mut append = path.clone();
            append.push(t);
            let hit = match delta {
                1 => base.contains(&droptail),
                -1 => base.contains(&append),
                _ => base.contains(&droptail) || base.contains(&append),
            };
            if !hit {
                return Ok(false);
            }
        }
    }
    Ok(true)
}

/// Algorithm 8.4 corrected, for one pair: every neighbour's geodesic classes, extended by the edge
/// back to s (or t), give the class of Π(s, t); `labeling` must classify paths of `complex`.
pub fn neighbour_similarity_corrected(complex: &CubicalComplex, labeling: &PathLabeling, s: usize, t: usize, word_limit: usize) -> Result<bool> {
    let base = geodesic_classes(complex, labeling, s, t, word_limit)?;
    if base.len() != 1 {
        return Ok(false);
    }
    let target = &base[0].word;
    for s_prime in complex.neighbors(s) {
        if s_prime == t {
            let mut w = labeling.identity();
            labeling.push_step(complex, &mut w, s, t);
            if &w != target {
                return Ok(false);
            }
            continue;
        }
        for class in geodesic_classes(complex, labeling, s_prime, t, word_limit)? {
            let mut w = labeling.identity();
            labeling.push_step(complex, &mut w, s, s_prime);
            let path: Vec<usize> = class.representative.iter().map(|&(x, y)| complex.grid().index(x, y)).collect();
            for step in path.windows(2) {
                labeling.push_step(complex, &mut w, step[0], step[1]);
            }
            if &w != target {
                return Ok(false);
            }
        }
    }
    for t_prime in complex.neighbors(t) {
        if t_prime == s {
            continue;
        }
        for class in geodesic_classes(complex, labeling, s, t_prime, word_limit)? {
            let mut w = class.word.clone();
            labeling.push_step(complex, &mut w, t_prime, t);
            if &w != target {
                return Ok(false);
            }
        }
    }
    Ok(true)
}

/// Whether the part `part` (a free-cell mask) passes the checks of Algorithm 8.5, lines 6–13: for
/// every ordered pair s ≠ t of the part, in the induced sub-complex K[P], a path exists, Algorithm 8.3
/// finds one class and Algorithm 8.4 (printed or corrected) succeeds.
pub fn part_passes(complex: &CubicalComplex, part: &[bool], variant: CheckVariant, path_limit: usize) -> Result<bool> {
    let sub = CubicalComplex::new(complex.grid().restricted_to(part)?, complex.boundary())?;
    match variant {
        CheckVariant::Corrected => {
            let b = betti_numbers(&sub);
            Ok(b.b0 == 1 && b.b1 == 0 && b.b2 == 0)
        }
        CheckVariant::Printed => {
            let vertices = sub.vertices();
            for &s in &vertices {
                let dag = ShortestPathDag::new(&sub, s)?;
                for &t in &vertices {
                    if t == s {
                        continue;
                    }
                    if dag.distance(t) == UNREACHABLE {
                        return Ok(false);
                    }
                    let paths = dag.enumerate(t, path_limit)?;
                    if flip_classes(&sub, &paths).len() != 1 || !neighbour_similarity_printed(&sub, s, t, path_limit)? {
                        return Ok(false);
                    }
                }
            }
            Ok(!vertices.is_empty())
        }
    }
}

/// The corrected check evaluated explicitly with path words (Algorithms 8.3 + corrected 8.4 on every
/// pair), the independent side of Prop. B; errors on the full torus (use the Betti form there).
pub fn part_passes_corrected_explicit(complex: &CubicalComplex, part: &[bool], word_limit: usize) -> Result<bool> {
    let sub = CubicalComplex::new(complex.grid().restricted_to(part)?, complex.boundary())?;
    if sub.is_full_torus() {
        return Ok(false);
    }
    let labeling = PathLabeling::with_convention(&sub, crate::homotopy::WordConvention::Collapse)?;
    let vertices = sub.vertices();
    for &s in &vertices {
        let dag = ShortestPathDag::new(&sub, s)?;
        for &t in &vertices {
            if t == s {
                continue;
            }
            if dag.distance(t) == UNREACHABLE || !neighbour_similarity_corrected(&sub, &labeling, s, t, word_limit)? {
                return Ok(false);
            }
        }
    }
    Ok(!vertices.is_empty())
}

/// The answer of Algorithm 8.5.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct PartitionResult {
    /// k_min: the fewest connected parts that all pass (never ∞: singletons always pass, so line 21
    /// of the algorithm is dead code).
    pub k: usize,
    /// One minimising partition, each part as its cells' coordinates.
    pub parts: Vec<Vec<(usize, usize)>>,
    /// Which check was used.
    pub variant: CheckVariant,
}

/// Thesis Algorithm 8.5: the minimum k such that V splits into k connected parts each passing the
/// checks ([`part_passes`]). Errors with [`Error::TooLarge`] above [`ALG85_MAX_VERTICES`] free cells
/// or when a part has more than `path_limit` shortest paths between two cells.
///
/// Deviation: this is not TC (it partitions V, not V × V); see the module docs and [`crate::estimate_tc`].
pub fn algorithm_8_5(complex: &CubicalComplex, variant: CheckVariant, path_limit: usize) -> Result<PartitionResult> {
    let vertices = complex.vertices();
    let n = vertices.len();
    if n > ALG85_MAX_VERTICES {
        return Err(Error::TooLarge { what: "number of free cells for Algorithm 8.5".into(), size: n.to_string(), limit: ALG85_MAX_VERTICES.to_string() });
    }
    if n == 0 {
        return Err(Error::InvalidGrid("Algorithm 8.5 needs at least one free cell".into()));
    }
    let local: HashMap<usize, usize> = vertices.iter().enumerate().map(|(i, &v)| (v, i)).collect();
    let adjacency: Vec<u64> = vertices
        .iter()
        .map(|&v| complex.neighbors(v).filter_map(|u| local.get(&u)).fold(0u64, |m, &i| m | (1 << i)))
        .collect();
    let mut search = PartitionSearch { complex, variant, path_limit, vertices: &vertices, adjacency: &adjacency, memo: HashMap::new(), failed: HashSet::new() };
    let all: u64 = if n == 64 { u64::MAX } else { (1u64 << n) - 1 };
    for k in 1..=n {
        if let Some(parts) = search.find(all, k)? {
            let parts = parts
                .iter()
                .map(|&mask| (0..n).filter(|i| mask & (1 << i) != 0).map(|i| complex.grid().coords(vertices[i])).collect())
                .collect();
            return Ok(PartitionResult { k, parts, variant });
        }
    }
    // Unreachable in practice: the partition into singletons always passes.
    Err(Error::Unsupported("no partition passes (singletons should always pass)".into()))
}

/// Number of connected vertex subsets containing vertex `root` (the size of the search space of
/// Algorithm 8.5; theory.md §6: 7, 101, 5 293 for open 2 x 2, 3 x 3, 4 x 4 grids and a corner).
pub fn count_connected_subsets(complex: &CubicalComplex, root: usize) -> Result<u64> {
    let vertices = complex.vertices();
    if vertices.len() > 64 {
        return Err(Error::TooLarge { what: "number of free cells".into(), size: vertices.len().to_string(), limit: "64".into() });
    }
    let local: HashMap<usize, usize> = vertices.iter().enumerate().map(|(i, &v)| (v, i)).collect();
    let Some(&r) = local.get(&root) else {
        let (x, y) = complex.grid().coords(root);
        return Err(Error::InvalidCell { x, y, reason: "not a free cell".into() });
    };
    let adjacency: Vec<u64> = vertices.iter().map(|&v| complex.neighbors(v).filter_map(|u| local.get(&u)).fold(0u64, |m, &i| m | (1 << i))).collect();
    let mut count = 0u64;
    let all = if vertices.len() == 64 { u64::MAX } else { (1u64 << vertices.len()) - 1 };
    enumerate_connected(1 << r, adjacency[r] & all, 0, all, &adjacency, &mut |_| {
        count += 1;
        Ok(true)
    })?;
    Ok(count)
}

struct PartitionSearch<'a> {
    complex: &'a CubicalComplex,
    variant: CheckVariant,
    path_limit: usize,
    vertices: &'a [usize],
    adjacency: &'a [u64],
    memo: HashMap<u64, bool>,
    failed: HashSet<(u64, usize)>,
}

impl PartitionSearch<'_> {
    fn passes(&mut self, mask: u64) -> Result<bool> {
        if let Some(&ok) = self.memo.get(&mask) {
            return Ok(ok);
        }
        let mut part = vec![false; self.complex.n_cells()];
        for (i, &v) in self.vertices.iter().enumerate() {
            if mask & (1 << i) != 0 {
                part[v] = true;
            }
        }
        let ok = part_passes(self.complex, &part, self.variant, self.path_limit)?;
        self.memo.insert(mask, ok);
        Ok(ok)
    }

    fn components(&self, mask: u64) -> usize {
        let mut left = mask;
        let mut count = 0;
        while left != 0 {
            count += 1;
            let mut frontier = left & left.wrapping_neg();
            let mut comp = frontier;
            while frontier != 0 {
                let i = frontier.trailing_zeros() as usize;
                frontier &= frontier - 1;
                let new = self.adjacency[i] & mask & !comp;
                comp |= new;
                frontier |= new;
            }
            left &= !comp;
        }
        count
    }

    /// A partition of `remaining` into at most `parts_left` connected passing parts.
    fn find(&mut self, remaining: u64, parts_left: usize) -> Result<Option<Vec<u64>>> {
        if remaining == 0 {
            return Ok(Some(Vec::new()));
        }
        if parts_left == 0 || self.components(remaining) > parts_left || self.failed.contains(&(remaining, parts_left)) {
            return Ok(None);
        }
        // One part left: the rest must itself be a passing connected part.
        if parts_left == 1 {
            return Ok(if self.components(remaining) == 1 && self.passes(remaining)? { Some(vec![remaining]) } else { None });
        }
        let root = remaining.trailing_zeros() as usize;
        let mut candidates = Vec::new();
        let adjacency = self.adjacency;
        enumerate_connected(1 << root, adjacency[root] & remaining, 0, remaining, adjacency, &mut |set| {
            candidates.push(set);
            Ok(true)
        })?;
        // Larger parts first: fewer parts remain to be found.
        candidates.sort_by_key(|s| std::cmp::Reverse(s.count_ones()));
        for set in candidates {
            let rest = remaining & !set;
            // Cheap necessary condition before the expensive checks.
            if self.components(rest) > parts_left - 1 || !self.passes(set)? {
                continue;
            }
            if let Some(mut rest) = self.find(rest, parts_left - 1)? {
                rest.push(set);
                return Ok(Some(rest));
            }
        }
        self.failed.insert((remaining, parts_left));
        Ok(None)
    }
}

/// Calls `report` once for every connected subset of `allowed` that contains `set` and is reached by
/// adding vertices of `ext` (not of `excluded`); each subset exactly once.
fn enumerate_connected(set: u64, ext: u64, excluded: u64, allowed: u64, adjacency: &[u64], report: &mut dyn FnMut(u64) -> Result<bool>) -> Result<()> {
    report(set)?;
    let mut ext_left = ext;
    let mut excl = excluded;
    while ext_left != 0 {
        let v = ext_left & ext_left.wrapping_neg();
        ext_left &= !v;
        let i = v.trailing_zeros() as usize;
        let new_set = set | v;
        let new_ext = (ext_left | (adjacency[i] & allowed)) & !new_set & !excl;
        enumerate_connected(new_set, new_ext, excl, allowed, adjacency, report)?;
        excl |= v;
    }
    Ok(())
}

#[cfg(test)]
mod tests;
