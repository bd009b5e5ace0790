//! Homotopy classes of paths rel endpoints: reduced crossing words (docs/theory-notes.md §8), the edge labelling
//! from a collapse of the complex onto a graph, face flips (thesis Algorithm 8.3 with the face-flip
//! reading of a "local modification"), geodesic classes and length-bounded classes.

use std::collections::{HashMap, HashSet, VecDeque};

use crate::complex::CubicalComplex;
use crate::error::{Error, Result};
use crate::grid::Boundary;
use crate::paths::{GridPath, ShortestPathDag, UNREACHABLE};
use crate::topology::Holes;

/// An element of the group that classifies paths: a freely reduced word over generators `±1, ±2, ..`
/// (free groups), or a winding vector `[wx, wy]` (the full torus).
pub type ClassWord = Vec<i32>;

/// Which edge labelling classifies paths.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WordConvention {
    /// Planar grids: hole `i` (numbered by its first missing dual square in row-major order) casts
    /// a vertical ray upwards from the leftmost of its topmost squares; crossing a cut edge in +x
    /// reads `+i`, in −x `−i` (docs/theory-notes.md §8).
    Crossing,
    /// Any complex except the full torus: collapse all faces through free edges onto a graph, take a
    /// spanning forest, number the remaining edges as free generators and label each collapsed edge
    /// by the other three sides of its face.
    Collapse,
    /// The full torus only: the winding vector of the lift to ℤ² (π₁ = ℤ² is not free).
    Winding,
}

/// A labelling of the edges of a complex by group elements that is trivial around every face and
/// injective on loops: two paths with the same endpoints are homotopic rel endpoints iff their
/// words are equal.
#[derive(Debug, Clone)]
pub struct PathLabeling {
    convention: WordConvention,
    width: usize,
    height: usize,
    /// Word of each canonical edge id (traversed in its canonical orientation).
    edge_word: HashMap<usize, ClassWord>,
    n_generators: usize,
}

impl PathLabeling {
    /// The natural labelling: crossing words on planar grids, collapse words on proper sub-complexes
    /// of the torus, winding vectors on the full torus.
    pub fn new(complex: &CubicalComplex) -> Result<Self> {
        let convention = match (complex.boundary(), complex.is_full_torus()) {
            (Boundary::Planar, _) => WordConvention::Crossing,
            (Boundary::Periodic, false) => WordConvention::Collapse,
            (Boundary::Periodic, true) => WordConvention::Winding,
        };
        PathLabeling::with_convention(complex, convention)
    }

    /// A labelling with a chosen convention.
    pub fn with_convention(complex: &CubicalComplex, convention: WordConvention) -> Result<Self> {
        let (width, height) = (complex.grid().width(), complex.grid().height());
        let mut edge_word = HashMap::new();
        let n_generators;
        match convention {
            WordConvention::Crossing => {
                let holes = Holes::of(complex)?;
                n_generators = holes.count();
                for (i, &(sx, mut y)) in holes.first_squares().iter().enumerate() {
                    // The ray crosses the top side of square (sx, y), the edge (sx, y) -> (sx+1, y).
                    loop {
                        let cell = complex.grid().index(sx as usize, y as usize);
                        edge_word.insert(2 * cell, vec![(i + 1) as i32]);
                        if holes.hole_at(sx, y - 1) != Some(0) {
                            break;
                        }
                        y -= 1;
                    }
                }
            }
            WordConvention::Winding => {
                if complex.boundary() != Boundary::Periodic {
                    return Err(Error::Unsupported("winding vectors need a periodic grid".into()));
                }
                for e in complex.edges() {
                    let (cell, dir) = (e / 2, e % 2);
                    let (x, y) = complex.grid().coords(cell);
                    let wrap = if dir == 0 { x + 1 == width } else { y + 1 == height };
                    let w = if !wrap {
                        vec![0, 0]
                    } else if dir == 0 {
                        vec![1, 0]
                    } else {
                        vec![0, 1]
                    };
                    edge_word.insert(e, w);
                }
                n_generators = 2;
            }
            WordConvention::Collapse => {
                let (words, k) = collapse_labels(complex)?;
                edge_word = words;
                n_generators = k;
            }
        }
        Ok(PathLabeling { convention, width, height, edge_word, n_generators })
    }

    /// The convention in use.
    #[must_use]
    pub fn convention(&self) -> WordConvention {
        self.convention
    }

    /// Number of generators (holes for crossing words, rank of π₁ for collapse words, 2 for winding).
    #[must_use]
    pub fn n_generators(&self) -> usize {
        self.n_generators
    }

    /// The identity element.
    #[must_use]
    pub fn identity(&self) -> ClassWord {
        if self.convention == WordConvention::Winding { vec![0, 0] } else { Vec::new() }
    }

    /// Multiplies `word` in place by the label of the step `u -> v` (an edge of the complex).
    pub fn push_step(&self, complex: &CubicalComplex, word: &mut ClassWord, u: usize, v: usize) {
        let Some((e, sign)) = complex.edge_between(u, v) else { return };
        let Some(label) = self.edge_word.get(&e) else { return };
        if self.convention == WordConvention::Winding {
            word[0] += sign * label[0];
            word[1] += sign * label[1];
            return;
        }
        if sign > 0 {
            for &l in label {
                push_letter(word, l);
            }
        } else {
            for &l in label.iter().rev() {
                push_letter(word, -l);
            }
        }
    }

    /// The word of a path (product of its step labels).
    #[must_use]
    pub fn word_of(&self, complex: &CubicalComplex, path: &[usize]) -> ClassWord {
        let mut w = self.identity();
        for step in path.windows(2) {
            self.push_step(complex, &mut w, step[0], step[1]);
        }
        w
    }

    /// Grid size the labelling was built for.
    #[must_use]
    pub fn grid_size(&self) -> (usize, usize) {
        (self.width, self.height)
    }
}

/// Appends one letter to a freely reduced word.
pub fn push_letter(word: &mut ClassWord, letter: i32) {
    if letter == 0 {
        return;
    }
    if word.last() == Some(&-letter) {
        word.pop();
    } else {
        word.push(letter);
    }
}

fn collapse_labels(complex: &CubicalComplex) -> Result<(HashMap<usize, ClassWord>, usize)> {
    if complex.is_full_torus() {
        return Err(Error::Unsupported("the full torus does not collapse onto a graph (π₁ = ℤ² is not free); use winding vectors".into()));
    }
    let faces = complex.faces();
    let mut edge_faces: HashMap<usize, Vec<usize>> = HashMap::new();
    for &f in &faces {
        if let Some(b) = complex.face_boundary(f) {
            for (e, _) in b {
                edge_faces.entry(e).or_default().push(f);
            }
        }
    }
    let mut face_alive: HashSet<usize> = faces.iter().copied().collect();
    let mut removed_edges: HashSet<usize> = HashSet::new();
    let mut order: Vec<(usize, usize)> = Vec::new();
    let mut queue: VecDeque<usize> = edge_faces.iter().filter(|(_, fs)| fs.len() == 1).map(|(e, _)| *e).collect();
    let mut sorted: Vec<usize> = queue.drain(..).collect();
    sorted.sort_unstable();
    queue.extend(sorted);
    while let Some(e) = queue.pop_front() {
        if removed_edges.contains(&e) {
            continue;
        }
        let alive: Vec<usize> = edge_faces[&e].iter().copied().filter(|f| face_alive.contains(f)).collect();
        if alive.len() != 1 {
            continue;
        }
        let f = alive[0];
        face_alive.remove(&f);
        removed_edges.insert(e);
        order.push((e, f));
        if let Some(b) = complex.face_boundary(f) {
            for (other, _) in b {
                if other != e && !removed_edges.contains(&other) {
                    let n_alive = edge_faces[&other].iter().filter(|g| face_alive.contains(g)).count();
                    if n_alive == 1 {
                        queue.push_back(other);
                    }
                }
            }
        }
    }
    if !face_alive.is_empty() {
        return Err(Error::Unsupported(format!("{} faces do not collapse (a closed surface component)", face_alive.len())));
    }
    // Spanning forest of the remaining graph.
    let n = complex.n_cells();
    let mut seen = vec![false; n];
    let mut tree: HashSet<usize> = HashSet::new();
    for start in 0..n {
        if !complex.is_vertex(start) || seen[start] {
            continue;
        }
        seen[start] = true;
        let mut q = VecDeque::from([start]);
        while let Some(u) = q.pop_front() {
            for v in complex.neighbors(u) {
                let Some((e, _)) = complex.edge_between(u, v) else { continue };
                if removed_edges.contains(&e) || seen[v] {
                    continue;
                }
                seen[v] = true;
                tree.insert(e);
                q.push_back(v);
            }
        }
    }
    let mut words: HashMap<usize, ClassWord> = HashMap::new();
    let mut k = 0;
    for e in complex.edges() {
        if removed_edges.contains(&e) {
            continue;
        }
        if tree.contains(&e) {
            words.insert(e, Vec::new());
        } else {
            k += 1;
            words.insert(e, vec![k]);
        }
    }
    for &(e, f) in order.iter().rev() {
        let Some(b) = complex.face_boundary(f) else { continue };
        let j = b.iter().position(|(x, _)| *x == e).unwrap_or(0);
        let mut a: ClassWord = Vec::new();
        for step in 1..4 {
            let (other, sign) = b[(j + step) % 4];
            let w = words.get(&other).cloned().unwrap_or_default();
            if sign > 0 {
                w.iter().for_each(|&l| push_letter(&mut a, l));
            } else {
                w.iter().rev().for_each(|&l| push_letter(&mut a, -l));
            }
        }
        // L(e)^{s} · A = 1  ⇒  L(e) = A⁻¹ for s = +1, A for s = −1.
        let label = if b[j].1 > 0 { a.iter().rev().map(|l| -l).collect() } else { a };
        words.insert(e, label);
    }
    Ok((words, k as usize))
}

/// One homotopy class of paths between two cells.
#[derive(Debug, Clone, serde::Serialize)]
pub struct PathClass {
    /// The class's reduced word (its name; depends on the word convention).
    pub word: ClassWord,
    /// Length (number of edges) of the shortest path in the class.
    pub length: u32,
    /// Number of shortest paths of the class when the class is geodesic (exact; saturates at `u128::MAX`), else 0.
    pub geodesic_count: u128,
    /// One shortest representative, as cell coordinates.
    pub representative: Vec<(usize, usize)>,
}

/// Geodesic classes N₀(s, t) (docs/theory-notes.md §8): the distinct words of the shortest paths, found by
/// dynamic programming on the Algorithm-8.2 DAG without enumerating paths; each with its number of
/// shortest paths and one representative. Errors if more than `word_limit` (vertex, word) states arise.
pub fn geodesic_classes(
    complex: &CubicalComplex,
    labeling: &PathLabeling,
    source: usize,
    target: usize,
    word_limit: usize,
) -> Result<Vec<PathClass>> {
    let dag = ShortestPathDag::new(complex, source)?;
    if dag.distance(target) == UNREACHABLE {
        let (sx, sy) = complex.grid().coords(source);
        let (tx, ty) = complex.grid().coords(target);
        return Err(Error::NoPath(sx, sy, tx, ty));
    }
    let d_t = ShortestPathDag::new(complex, target)?;
    let total = dag.distance(target);
    // Only vertices on some shortest s-t path matter.
    let on_path = |v: usize| {
        let (a, b) = (dag.distance(v), d_t.distance(v));
        a != UNREACHABLE && b != UNREACHABLE && a + b == total
    };
    // Per vertex: word -> (count, parent vertex, index of the parent's word).
    let mut table: HashMap<usize, Vec<(ClassWord, u128, usize, usize)>> = HashMap::new();
    table.insert(source, vec![(labeling.identity(), 1, usize::MAX, 0)]);
    let mut n_states = 1usize;
    for v in dag.topological_order() {
        if v == source || !on_path(v) {
            continue;
        }
        let mut here: Vec<(ClassWord, u128, usize, usize)> = Vec::new();
        let mut index: HashMap<ClassWord, usize> = HashMap::new();
        for &p in dag.parents(v) {
            let Some(entries) = table.get(&p) else { continue };
            for (k, (w, c, _, _)) in entries.iter().enumerate() {
                let mut w2 = w.clone();
                labeling.push_step(complex, &mut w2, p, v);
                match index.get(&w2) {
                    Some(&i) => here[i].1 = here[i].1.saturating_add(*c),
                    None => {
                        index.insert(w2.clone(), here.len());
                        here.push((w2, *c, p, k));
                    }
                }
            }
        }
        n_states += here.len();
        if n_states > word_limit {
            return Err(Error::TooLarge { what: "number of (vertex, word) states".into(), size: format!("> {word_limit}"), limit: word_limit.to_string() });
        }
        table.insert(v, here);
        if v == target {
            break;
        }
    }
    let mut out = Vec::new();
    for (k, (w, c, _, _)) in table.get(&target).cloned().unwrap_or_default().into_iter().enumerate() {
        // Follow parent links back to the source.
        let mut path = vec![target];
        let (mut v, mut i) = (target, k);
        while v != source {
            let (_, _, p, pi) = table[&v][i];
            path.push(p);
            v = p;
            i = pi;
        }
        path.reverse();
        out.push(PathClass {
            word: w,
            length: total,
            geodesic_count: c,
            representative: path.iter().map(|&c| complex.grid().coords(c)).collect(),
        });
    }
    Ok(out)
}

/// Length-bounded classes N_ℓ(s, t) (docs/theory-notes.md §8): every homotopy class whose shortest
/// representative has at most `max_len` edges, by breadth-first search over (cell, reduced word)
/// states pruned by `depth + d(cell, t) <= max_len`; one shortest representative per class, sorted by
/// length. Errors with [`Error::TooLarge`] beyond `state_limit` states.
pub fn length_bounded_classes(
    complex: &CubicalComplex,
    labeling: &PathLabeling,
    source: usize,
    target: usize,
    max_len: u32,
    state_limit: usize,
) -> Result<Vec<PathClass>> {
    let d_t = ShortestPathDag::new(complex, target)?;
    if !complex.is_vertex(source) {
        let (x, y) = complex.grid().coords(source);
        return Err(Error::InvalidCell { x, y, reason: "source is not a free cell".into() });
    }
    if d_t.distance(source) == UNREACHABLE {
        let (sx, sy) = complex.grid().coords(source);
        let (tx, ty) = complex.grid().coords(target);
        return Err(Error::NoPath(sx, sy, tx, ty));
    }
    let mut states: Vec<(usize, ClassWord, usize, u32)> = vec![(source, labeling.identity(), usize::MAX, 0)];
    let mut index: HashMap<(usize, ClassWord), usize> = HashMap::new();
    index.insert((source, labeling.identity()), 0);
    let mut queue = VecDeque::from([0usize]);
    let mut found: Vec<usize> = Vec::new();
    if source == target {
        found.push(0);
    }
    while let Some(sid) = queue.pop_front() {
        let (v, w, _, depth) = states[sid].clone();
        for u in complex.neighbors(v) {
            if (depth + 1).saturating_add(d_t.distance(u)) > max_len {
                continue;
            }
            let mut w2 = w.clone();
            labeling.push_step(complex, &mut w2, v, u);
            let key = (u, w2);
            if index.contains_key(&key) {
                continue;
            }
            let id = states.len();
            index.insert(key.clone(), id);
            states.push((u, key.1, sid, depth + 1));
            if u == target {
                found.push(id);
            }
            queue.push_back(id);
            if states.len() > state_limit {
                return Err(Error::TooLarge { what: "number of (cell, word) search states".into(), size: format!("> {state_limit}"), limit: state_limit.to_string() });
            }
        }
    }
    let mut out: Vec<PathClass> = found
        .into_iter()
        .map(|id| {
            let mut path = Vec::new();
            let mut s = id;
            while s != usize::MAX {
                path.push(states[s].0);
                s = states[s].2;
            }
            path.reverse();
            PathClass {
                word: states[id].1.clone(),
                length: states[id].3,
                geodesic_count: 0,
                representative: path.iter().map(|&c| complex.grid().coords(c)).collect(),
            }
        })
        .collect();
    out.sort_by(|a, b| (a.length, &a.word).cmp(&(b.length, &b.word)));
    Ok(out)
}

/// The face flips of a path (the "local modifications" of thesis Algorithm 8.3): for an interior
/// index `i` with `path[i−1]`, `path[i+1]` diagonal corners of a face and `path[i]` a corner of it,
/// replace `path[i]` by the opposite corner. Flips preserve length and endpoints.
#[must_use]
pub fn face_flips(complex: &CubicalComplex, path: &[usize]) -> Vec<GridPath> {
    let mut out = Vec::new();
    for i in 1..path.len().saturating_sub(1) {
        let (a, b, c) = (path[i - 1], path[i], path[i + 1]);
        if a == c {
            continue;
        }
        // The four blocks having b as a corner: top-left cells b, left(b), up(b), up-left(b).
        let left = complex.step(b, 2);
        let up = complex.step(b, 3);
        let up_left = up.and_then(|u| complex.step(u, 2));
        for tl in [Some(b), left, up, up_left].into_iter().flatten() {
            if !complex.is_face(tl) {
                continue;
            }
            let Some(corners) = complex.block_corners(tl) else { continue };
            if !(corners.contains(&a) && corners.contains(&c)) {
                continue;
            }
            if let Some(&q) = corners.iter().find(|&&q| q != a && q != b && q != c) {
                let mut flipped = path.to_vec();
                flipped[i] = q;
                if !out.contains(&flipped) {
                    out.push(flipped);
                }
            }
        }
    }
    out
}

/// AREHOMOTOPIC of thesis Algorithm 8.3 as printed: breadth-first search over face flips from `a`
/// until `b` is reached.
#[must_use]
pub fn are_homotopic_by_flips(complex: &CubicalComplex, a: &[usize], b: &[usize]) -> bool {
    if a.first() != b.first() || a.last() != b.last() || a.len() != b.len() {
        return false;
    }
    let mut visited: HashSet<GridPath> = HashSet::from([a.to_vec()]);
    let mut queue = VecDeque::from([a.to_vec()]);
    while let Some(rho) = queue.pop_front() {
        if rho == b {
            return true;
        }
        for next in face_flips(complex, &rho) {
            if visited.insert(next.clone()) {
                queue.push_back(next);
            }
        }
    }
    false
}

/// Thesis Algorithm 8.3: partitions a set of shortest paths Π(s, t) into flip classes, as lists of
/// indices into `paths`. Implemented with an explicit "assigned" mark and one flip search per class
/// (cost O(|Π| d) with hashing instead of O(|Π|³ d)).
///
/// Deviation: the printed loop never marks paths as assigned (correct only with set semantics);
/// "local modification" is read as a face flip (docs/theory-notes.md §6).
#[must_use]
pub fn flip_classes(complex: &CubicalComplex, paths: &[GridPath]) -> Vec<Vec<usize>> {
    let index: HashMap<&[usize], usize> = paths.iter().enumerate().map(|(i, p)| (p.as_slice(), i)).collect();
    let mut assigned = vec![false; paths.len()];
    let mut classes = Vec::new();
    for start in 0..paths.len() {
        if assigned[start] {
            continue;
        }
        assigned[start] = true;
        let mut class = vec![start];
        let mut queue = VecDeque::from([start]);
        while let Some(i) = queue.pop_front() {
            for next in face_flips(complex, &paths[i]) {
                if let Some(&j) = index.get(next.as_slice())
                    && !assigned[j]
                {
                    assigned[j] = true;
                    class.push(j);
                    queue.push_back(j);
                }
            }
        }
        class.sort_unstable();
        classes.push(class);
    }
    classes
}

#[cfg(test)]
mod tests;
