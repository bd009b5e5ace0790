//! Thesis Algorithms 8.3–8.5 (appendix 8.1): the per-pair homotopy and neighbour-similarity checks
//! and the partition search, both as printed and as corrected to their stated intent.
//!
//! What Algorithm 8.5 computes (docs/theory-notes.md §6): it partitions the vertex set V, not V × V, so it is
//! not TC. As printed (Algorithm 8.4 requires DROPHEAD(σ) ∈ Π(s, t)), a connected part passes iff
//! it induces a tree (Prop. A), so it answers 2 on an open grid; corrected ("each part has TC 1"),
//! a part passes iff its sub-complex is simply connected (Prop. B), so it returns the minimum number
//! of connected, simply connected parts. Use [`crate::estimate_tc`] for TC itself.
//!
//! Cost: exponential in |V| (connected partitions) times, for the printed check, the number of
//! shortest paths (exponential in the diameter). [`algorithm_8_5_reference`] is that plain search;
//! [`algorithm_8_5`] returns the same k from a bitset search with the closed forms of Props. A and B.
//! Each has a size limit per variant ([`ALG85_MAX_VERTICES_PRINTED`], [`ALG85_MAX_VERTICES_CORRECTED`],
//! [`ALG85_REFERENCE_MAX_VERTICES`]).

mod vertex_set;

use std::collections::{HashMap, HashSet};

use crate::complex::CubicalComplex;
use crate::error::{Error, Result};
use crate::homotopy::{PathLabeling, flip_classes, geodesic_classes};
use crate::paths::{GridPath, ShortestPathDag, UNREACHABLE};
use crate::topology::betti_numbers;
use vertex_set::{Growth, VertexBits, enumerate_parts, select, sum_over};

/// The most free cells [`algorithm_8_5`] accepts with [`CheckVariant::Printed`]. The hardest
/// inputs found are full tori with |V| odd, which need three parts: 3 x 11 (33 cells) takes about
/// half a second in the dev profile, 5 x 7 (35) seven seconds and a gigabyte of candidate parts.
pub const ALG85_MAX_VERTICES_PRINTED: usize = 34;

/// The most free cells [`algorithm_8_5`] accepts with [`CheckVariant::Corrected`]. The slowest
/// inputs found are tori, full or with a few obstacles: 5 x 8 takes about 0.3 s in the dev profile,
/// a 6 x 7 torus with two obstacles (40 cells) about 1.4 s; without the essential-loop pruning the
/// 3 x 11 torus took over half a minute.
pub const ALG85_MAX_VERTICES_CORRECTED: usize = 40;

/// The most free cells [`algorithm_8_5_reference`] accepts (either variant).
pub const ALG85_REFERENCE_MAX_VERTICES: usize = 16;

/// Which reading of Algorithm 8.4 a check uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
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
            let prepend: GridPath = std::iter::once(s).chain(path.iter().copied()).collect();
            if !reduces_into(&base, delta, &path[1..], &prepend) {
                return Ok(false);
            }
        }
    }
    // SIMILARTOTPRIME (lines 36–52).
    for t_prime in complex.neighbors(t) {
        let delta = i64::from(from_s.distance(t_prime)) - i64::from(from_s.distance(t));
        let sigma = from_s.enumerate(t_prime, path_limit)?;
        for path in &sigma {
            let append: GridPath = path.iter().copied().chain(std::iter::once(t)).collect();
            if !reduces_into(&base, delta, &path[..path.len() - 1], &append) {
                return Ok(false);
            }
        }
    }
    Ok(true)
}

/// The membership test of Algorithm 8.4 (lines 27–33 and 44–50): a neighbour's path, shortened
/// (DROPHEAD / DROPTAIL) when the neighbour is farther (Δ = +1), extended (PREPEND / APPEND) when it
/// is nearer (Δ = −1), either when Δ = 0, must lie in Π(s, t) = `base`.
fn reduces_into(base: &HashSet<GridPath>, delta: i64, shortened: &[usize], extended: &[usize]) -> bool {
    match delta {
        1 => base.contains(shortened),
        -1 => base.contains(extended),
        _ => base.contains(shortened) || base.contains(extended),
    }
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
        CheckVariant::Printed => every_ordered_pair(&sub, |dag, s, t| {
            let paths = dag.enumerate(t, path_limit)?;
            Ok(flip_classes(&sub, &paths).len() == 1 && neighbour_similarity_printed(&sub, s, t, path_limit)?)
        }),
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
    every_ordered_pair(&sub, |_, s, t| neighbour_similarity_corrected(&sub, &labeling, s, t, word_limit))
}

/// Lines 6–13 of Algorithm 8.5 on the part's complex `sub`: it is non-empty, and for every ordered
/// pair s ≠ t a path exists and `check(dag_from_s, s, t)` holds.
fn every_ordered_pair(sub: &CubicalComplex, mut check: impl FnMut(&ShortestPathDag, usize, usize) -> Result<bool>) -> Result<bool> {
    let vertices = sub.vertices();
    for &s in &vertices {
        let dag = ShortestPathDag::new(sub, s)?;
        for &t in &vertices {
            if t != s && (dag.distance(t) == UNREACHABLE || !check(&dag, s, t)?) {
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
/// checks of [`part_passes`], found by a bitset search. Errors with [`Error::TooLarge`] above
/// [`ALG85_MAX_VERTICES_PRINTED`] or [`ALG85_MAX_VERTICES_CORRECTED`] free cells.
///
/// It returns the same k as the plain search [`algorithm_8_5_reference`] (tested on every small
/// instance that one can do) but evaluates a part's checks in closed form: as printed, a connected
/// part passes iff it induces a tree (docs/theory-notes.md §6 Prop. A), corrected iff its sub-complex is simply
/// connected, b1 = 0 by the Euler characteristic (Prop. B). Its pruning keeps the answer:
///
/// 1. Components of G are solved one by one (parts are connected).
/// 2. Printed: only induced subtrees are enumerated (a cycle stays in every superset). For the
///    last two parts T, R \ T it uses the degree count Σ_{v ∈ T} (deg_R(v) − 2) = |E_R| − |R|
///    (sum the degrees of each tree: 2(|T| − 1) + cut), so a 4-regular R with |R| odd, such as the
///    5 x 5 torus, has no such bipartition, and it drops branches whose cells ruled out of T (all
///    of which fall into R \ T) contain a cycle.
/// 3. Corrected: a part, or a set of cells ruled out of the first of the last two parts, that holds
///    a loop with non-zero class in H₁(K) is dropped with all its supersets (the loop stays
///    non-trivial in every sub-complex containing it), and a partition into two induced trees
///    (which are simply connected) bounds k.
///
/// Deviation: this is not TC (it partitions V, not V × V); see the module docs and [`crate::estimate_tc`].
pub fn algorithm_8_5(complex: &CubicalComplex, variant: CheckVariant) -> Result<PartitionResult> {
    let limit = match variant {
        CheckVariant::Printed => ALG85_MAX_VERTICES_PRINTED,
        CheckVariant::Corrected => ALG85_MAX_VERTICES_CORRECTED,
    };
    partition_search(complex, variant, limit, PartCheck::ClosedForm)
}

/// Thesis Algorithm 8.5 as a plain search, the reference for [`algorithm_8_5`]: every connected
/// part is checked by [`part_passes`] (for the printed variant, Algorithms 8.3 and 8.4 literally on
/// every ordered pair, with Π(s, t) enumerated under `path_limit`). Errors with [`Error::TooLarge`]
/// above [`ALG85_REFERENCE_MAX_VERTICES`] free cells or when a part has more than `path_limit`
/// shortest paths between two cells.
///
/// Deviation: this is not TC (it partitions V, not V × V); see the module docs and [`crate::estimate_tc`].
pub fn algorithm_8_5_reference(complex: &CubicalComplex, variant: CheckVariant, path_limit: usize) -> Result<PartitionResult> {
    partition_search(complex, variant, ALG85_REFERENCE_MAX_VERTICES, PartCheck::Literal { path_limit, memo: HashMap::new() })
}

/// Number of connected vertex subsets containing vertex `root` (the size of the search space of
/// Algorithm 8.5; docs/theory-notes.md §6: 7, 101, 5 293 for open 2 x 2, 3 x 3, 4 x 4 grids and a corner).
pub fn count_connected_subsets(complex: &CubicalComplex, root: usize) -> Result<u64> {
    let bits = VertexBits::new(complex)?;
    let Some(r) = bits.bit_of(root) else {
        let (x, y) = complex.grid().coords(root);
        return Err(Error::InvalidCell { x, y, reason: "not a free cell".into() });
    };
    let mut count = 0u64;
    enumerate_parts(Growth::Connected, 1 << r, bits.adjacency[r], 0, bits.all(), &bits.adjacency, &mut |_, _| {
        count += 1;
        true
    });
    Ok(count)
}

fn partition_search(complex: &CubicalComplex, variant: CheckVariant, limit: usize, check: PartCheck) -> Result<PartitionResult> {
    let n = complex.grid().n_free();
    if n > limit {
        let what = format!("number of free cells for Algorithm 8.5 ({}, {variant:?})", if matches!(check, PartCheck::ClosedForm) { "bitset search" } else { "reference search" });
        return Err(Error::TooLarge { what, size: n.to_string(), limit: limit.to_string() });
    }
    if n == 0 {
        return Err(Error::InvalidGrid("Algorithm 8.5 needs at least one free cell".into()));
    }
    let (bits, parts) = match check {
        PartCheck::ClosedForm => {
            let bits = VertexBits::with_homology(complex)?;
            // Parts are connected, so each lies in one component of G: solve them one by one.
            let mut parts = Vec::new();
            for component in bits.component_masks(bits.all()) {
                parts.extend(minimum_closed_form(complex, variant, &bits, component)?);
            }
            (bits, parts)
        }
        PartCheck::Literal { .. } => {
            let bits = VertexBits::new(complex)?;
            let mut search = PartitionSearch { complex, variant, bits: &bits, check, failed: HashSet::new() };
            let parts = search.minimum(bits.all(), n)?.ok_or_else(no_partition)?;
            (bits, parts)
        }
    };
    let k = parts.len();
    let parts = parts.iter().map(|&mask| bits.cells(mask).map(|v| complex.grid().coords(v)).collect()).collect();
    Ok(PartitionResult { k, parts, variant })
}

/// The fewest connected parts of the connected vertex set `component` that pass the closed-form
/// check of `variant`.
fn minimum_closed_form(complex: &CubicalComplex, variant: CheckVariant, bits: &VertexBits, component: u64) -> Result<Vec<u64>> {
    let n = component.count_ones() as usize;
    // An induced tree is simply connected (no cycle, so no face: χ = 1), so a partition into at most
    // two induced trees (quick to find or to rule out) bounds the corrected answer.
    let (upper, fallback) = if variant == CheckVariant::Corrected {
        let mut printed = PartitionSearch { complex, variant: CheckVariant::Printed, bits, check: PartCheck::ClosedForm, failed: HashSet::new() };
        let parts = printed.minimum(component, 2)?;
        (parts.as_ref().map_or(n, |p| p.len() - 1), parts)
    } else {
        (n, None)
    };
    let mut search = PartitionSearch { complex, variant, bits, check: PartCheck::ClosedForm, failed: HashSet::new() };
    search.minimum(component, upper)?.or(fallback).ok_or_else(no_partition)
}

/// Unreachable in practice: the partition into singletons always passes.
fn no_partition() -> Error {
    Error::Unsupported("no partition passes (singletons should always pass)".into())
}

/// How a part's checks are evaluated.
enum PartCheck {
    /// [`part_passes`] on the induced sub-complex, memoised per part.
    Literal { path_limit: usize, memo: HashMap<u64, bool> },
    /// Prop. A (induced tree) or Prop. B (χ = 1) on bitsets.
    ClosedForm,
}

struct PartitionSearch<'a> {
    complex: &'a CubicalComplex,
    variant: CheckVariant,
    bits: &'a VertexBits,
    check: PartCheck,
    /// (remaining cells, parts left) known to have no partition.
    failed: HashSet<(u64, usize)>,
}

impl PartitionSearch<'_> {
    fn passes(&mut self, mask: u64) -> Result<bool> {
        match &mut self.check {
            PartCheck::ClosedForm => Ok(match self.variant {
                CheckVariant::Printed => self.bits.is_induced_tree(mask),
                CheckVariant::Corrected => self.bits.is_simply_connected(mask),
            }),
            PartCheck::Literal { path_limit, memo } => {
                if let Some(&ok) = memo.get(&mask) {
                    return Ok(ok);
                }
                let ok = part_passes(self.complex, &self.bits.cell_mask(mask, self.complex.n_cells()), self.variant, *path_limit)?;
                memo.insert(mask, ok);
                Ok(ok)
            }
        }
    }

    /// A partition of `within` into the fewest connected passing parts, if there is one with at
    /// most `most` parts.
    fn minimum(&mut self, within: u64, most: usize) -> Result<Option<Vec<u64>>> {
        for k in 1..=most {
            if let Some(parts) = self.find(within, k)? {
                return Ok(Some(parts));
            }
        }
        Ok(None)
    }

    /// A partition of `remaining` into at most `parts_left` connected passing parts.
    fn find(&mut self, remaining: u64, parts_left: usize) -> Result<Option<Vec<u64>>> {
        if remaining == 0 {
            return Ok(Some(Vec::new()));
        }
        if parts_left == 0 || self.bits.components(remaining) > parts_left || self.failed.contains(&(remaining, parts_left)) {
            return Ok(None);
        }
        // As many parts as components: each component must be a part.
        if self.bits.components(remaining) == parts_left {
            let parts = self.bits.component_masks(remaining);
            for &part in &parts {
                if !self.passes(part)? {
                    return Ok(None);
                }
            }
            return Ok(Some(parts));
        }
        if parts_left == 2 && matches!(self.check, PartCheck::ClosedForm) {
            let found = self.find_two_closed_form(remaining);
            if found.is_none() {
                self.failed.insert((remaining, parts_left));
            }
            return Ok(found);
        }
        // Larger parts first: fewer parts remain to be found.
        for set in self.first_parts(remaining) {
            let rest = remaining & !set;
            // Cheap necessary condition before the expensive checks.
            if self.bits.components(rest) > parts_left - 1 || !self.passes(set)? {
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

    /// The candidate parts containing the lowest vertex of `remaining`, largest first: the connected
    /// subsets, or with the printed closed-form check only the induced subtrees (the others fail).
    fn first_parts(&self, remaining: u64) -> Vec<u64> {
        let root = remaining.trailing_zeros() as usize;
        let adjacency = &self.bits.adjacency;
        // Bucketed by size: a sort of this list dominated the search on 30-odd cells.
        let mut by_size: Vec<Vec<u64>> = vec![Vec::new(); remaining.count_ones() as usize + 1];
        let closed_form = matches!(self.check, PartCheck::ClosedForm);
        let growth = if closed_form && self.variant == CheckVariant::Printed { Growth::InducedTree } else { Growth::Connected };
        let corrected_closed_form = closed_form && self.variant == CheckVariant::Corrected;
        enumerate_parts(growth, 1 << root, adjacency[root] & remaining, 0, remaining, adjacency, &mut |set, _| {
            // With the closed-form corrected check, an essential loop rules out every superset.
            if corrected_closed_form && self.bits.has_essential_loop(set) {
                return false;
            }
            by_size[set.count_ones() as usize].push(set);
            true
        });
        by_size.into_iter().rev().flatten().collect()
    }

    /// A partition of `remaining` into exactly two passing parts, closed-form checks.
    fn find_two_closed_form(&self, remaining: u64) -> Option<Vec<u64>> {
        let bits = self.bits;
        let root = remaining.trailing_zeros() as usize;
        let adjacency = &bits.adjacency;
        let mut found = None;
        match self.variant {
            CheckVariant::Printed => {
                // Degree count: Σ_{v ∈ T} (deg_R(v) − 2) = |E_R| − |R| for the part T (module docs).
                let weight = |set: u64| sum_over(set, |i| i64::from((adjacency[i] & remaining).count_ones()) - 2);
                let target = i64::from(bits.n_edges(remaining)) - i64::from(remaining.count_ones());
                let degree_one = select(remaining, |i| (adjacency[i] & remaining).count_ones() == 1);
                if target % 2 != 0 && select(remaining, |i| (adjacency[i] & remaining).count_ones() % 2 == 1) == 0 {
                    return None;
                }
                enumerate_parts(Growth::InducedTree, 1 << root, adjacency[root] & remaining, 0, remaining, adjacency, &mut |set, excluded| {
                    if found.is_some() {
                        return false;
                    }
                    let rest = remaining & !set;
                    let w = weight(set);
                    if w == target && rest != 0 && bits.is_induced_tree(rest) {
                        found = Some(vec![rest, set]);
                        return false;
                    }
                    // Only degree-one cells (weight −1) lower the weight as the part grows.
                    if w - i64::from((degree_one & rest).count_ones()) > target {
                        return false;
                    }
                    // Cells ruled out of this part (excluded, or closing a cycle with it) end in
                    // the other part, a tree: a cycle among them rules out the whole branch.
                    let ruled_out = (excluded | bits.touching_twice(set)) & rest;
                    bits.is_induced_forest(ruled_out)
                });
            }
            CheckVariant::Corrected => {
                enumerate_parts(Growth::Connected, 1 << root, adjacency[root] & remaining, 0, remaining, adjacency, &mut |set, excluded| {
                    // A loop around a hole or the torus, in this part or among the cells ruled out
                    // of it (they end in the other part), stays in that part: no superset passes.
                    if found.is_some() || bits.has_essential_loop(set) || bits.has_essential_loop(excluded) {
                        return false;
                    }
                    let rest = remaining & !set;
                    if rest != 0 && bits.is_simply_connected(set) && bits.is_simply_connected(rest) {
                        found = Some(vec![rest, set]);
                        return false;
                    }
                    true
                });
            }
        }
        found
    }
}

#[cfg(test)]
mod tests;
