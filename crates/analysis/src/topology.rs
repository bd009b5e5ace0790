//! Betti numbers, holes and the topological-complexity estimate of a navigation space
//! (thesis §3.3 and appendix 8.1; docs/theory-notes.md §5 and §7).

use crate::complex::CubicalComplex;
use crate::error::{Error, Result};
use crate::grid::Boundary;

/// Betti numbers and Euler characteristic of a cubical complex.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct BettiNumbers {
    /// Number of connected components.
    pub b0: usize,
    /// Rank of the first homology (number of independent loops; holes for a planar grid).
    pub b1: usize,
    /// Rank of the second homology (1 only for the full torus).
    pub b2: usize,
    /// χ = |V| − |E| + |F| = b0 − b1 + b2.
    pub euler: i64,
}

/// Exact Betti numbers by union-find and the Euler characteristic (docs/theory-notes.md §7 step 2): b0 from
/// union-find over the edges, b2 = 1 iff the grid is periodic and every cell is free, and
/// b1 = b0 + b2 − χ. Cost O(W H α(W H)).
#[must_use]
pub fn betti_numbers(complex: &CubicalComplex) -> BettiNumbers {
    let n = complex.n_cells();
    let mut uf = UnionFind::new(n);
    let (mut vertices, mut edges, mut faces) = (0i64, 0i64, 0i64);
    for cell in 0..n {
        if !complex.is_vertex(cell) {
            continue;
        }
        vertices += 1;
        for dir in 0..2 {
            if let Some(u) = complex.step(cell, dir)
                && complex.is_vertex(u)
            {
                edges += 1;
                uf.union(cell, u);
            }
        }
        faces += i64::from(complex.is_face(cell));
    }
    let b0 = (0..n).filter(|&c| complex.is_vertex(c) && uf.find(c) == c).count();
    let b2 = usize::from(complex.is_full_torus());
    let euler = vertices - edges + faces;
    let b1 = (b0 as i64 + b2 as i64 - euler).max(0) as usize;
    BettiNumbers { b0, b1, b2, euler }
}

/// The holes of a planar complex: bounded components of ℝ² ∖ |K| on the dual lattice
/// (docs/theory-notes.md §7 step 3, §8 numbering).
///
/// Dual squares `(sx, sy)` for `sx ∈ [−1, W−1]`, `sy ∈ [−1, H−1]` have corners at the cell centres
/// `(sx, sy) .. (sx+1, sy+1)`; a square is missing when it is not a face of `K`, and two missing
/// squares are joined across a side that is not an edge of `K`. The outer ring is the exterior.
#[derive(Debug, Clone)]
pub struct Holes {
    width: usize,
    /// Component label per dual square: 0 = face of `K`, 1 = exterior, `i + 1` = hole `i` (1-based `i`).
    label: Vec<u32>,
    /// Number of holes.
    count: usize,
    /// For hole `i` (0-based), its first dual square in row-major order: the leftmost of its topmost squares.
    first_square: Vec<(i64, i64)>,
    /// Number of dual squares in each hole.
    area: Vec<usize>,
}

impl Holes {
    /// Finds the holes of a planar complex.
    pub fn of(complex: &CubicalComplex) -> Result<Self> {
        if complex.boundary() != Boundary::Planar {
            return Err(Error::Unsupported("holes on the dual lattice are defined for planar grids".into()));
        }
        let grid = complex.grid();
        let (w, h) = (grid.width() as i64, grid.height() as i64);
        let dw = (w + 1) as usize;
        let n_sq = dw * (h + 1) as usize;
        let sq = |sx: i64, sy: i64| ((sy + 1) as usize) * dw + (sx + 1) as usize;
        let free = |x: i64, y: i64| x >= 0 && y >= 0 && grid.is_free(x as usize, y as usize);
        let missing = |sx: i64, sy: i64| !(free(sx, sy) && free(sx + 1, sy) && free(sx, sy + 1) && free(sx + 1, sy + 1));
        let mut uf = UnionFind::new(n_sq);
        for sy in -1..h {
            for sx in -1..w {
                if !missing(sx, sy) {
                    continue;
                }
                // Right neighbour square shares the vertical side (sx+1, sy)-(sx+1, sy+1).
                if sx + 1 < w && missing(sx + 1, sy) && !(free(sx + 1, sy) && free(sx + 1, sy + 1)) {
                    uf.union(sq(sx, sy), sq(sx + 1, sy));
                }
                // Square below shares the horizontal side (sx, sy+1)-(sx+1, sy+1).
                if sy + 1 < h && missing(sx, sy + 1) && !(free(sx, sy + 1) && free(sx + 1, sy + 1)) {
                    uf.union(sq(sx, sy), sq(sx, sy + 1));
                }
            }
        }
        let mut root_label = vec![0u32; n_sq];
        let mut label = vec![0u32; n_sq];
        let mut first_square = Vec::new();
        let mut area = Vec::new();
        let mut next = 1u32;
        for sy in -1..h {
            for sx in -1..w {
                if !missing(sx, sy) {
                    continue;
                }
                let r = uf.find(sq(sx, sy));
                if root_label[r] == 0 {
                    root_label[r] = next;
                    if next > 1 {
                        first_square.push((sx, sy));
                        area.push(0);
                    }
                    next += 1;
                }
                let l = root_label[r];
                label[sq(sx, sy)] = l;
                if l > 1 {
                    area[(l - 2) as usize] += 1;
                }
            }
        }
        Ok(Holes { width: dw, count: first_square.len(), label, first_square, area })
    }

    /// Number of holes (= b1 of a planar complex).
    #[must_use]
    pub fn count(&self) -> usize {
        self.count
    }

    /// Hole (1-based) containing dual square `(sx, sy)`, 0 for a face, `None` for the exterior.
    #[must_use]
    pub fn hole_at(&self, sx: i64, sy: i64) -> Option<usize> {
        let idx = ((sy + 1) as usize) * self.width + (sx + 1) as usize;
        match self.label.get(idx).copied() {
            Some(1) | None => None,
            Some(l) => Some(if l == 0 { 0 } else { (l - 1) as usize }),
        }
    }

    /// First dual square (leftmost of the topmost) of each hole, in hole order.
    #[must_use]
    pub fn first_squares(&self) -> &[(i64, i64)] {
        &self.first_square
    }

    /// Number of dual squares of each hole, in hole order.
    #[must_use]
    pub fn areas(&self) -> &[usize] {
        &self.area
    }
}

/// Betti numbers over Z/2 by rank of the boundary matrices (column reduction of ∂2), an independent
/// check of [`betti_numbers`] that also works on periodic grids. Cost up to O(|F|²), so limited to
/// `max_faces` faces.
pub fn betti_numbers_mod2(complex: &CubicalComplex, max_faces: usize) -> Result<BettiNumbers> {
    let counts = complex.counts();
    if counts.faces > max_faces {
        return Err(Error::TooLarge {
            what: "number of faces for the Z/2 rank computation".into(),
            size: counts.faces.to_string(),
            limit: max_faces.to_string(),
        });
    }
    // rank ∂1 = |V| − b0 over any field; b0 by graph search (independent of union-find).
    let n = complex.n_cells();
    let mut seen = vec![false; n];
    let mut b0 = 0;
    for start in 0..n {
        if !complex.is_vertex(start) || seen[start] {
            continue;
        }
        b0 += 1;
        let mut stack = vec![start];
        seen[start] = true;
        while let Some(v) = stack.pop() {
            for u in complex.neighbors(v) {
                if !seen[u] {
                    seen[u] = true;
                    stack.push(u);
                }
            }
        }
    }
    let rank1 = counts.vertices - b0;
    // Column reduction of ∂2 over Z/2: columns are sorted edge-id sets; pivot = largest edge id.
    let mut pivot_owner: std::collections::HashMap<usize, Vec<usize>> = std::collections::HashMap::new();
    let mut rank2 = 0;
    for f in complex.faces() {
        let mut col: Vec<usize> = complex.face_boundary(f).map(|b| b.iter().map(|(e, _)| *e).collect()).unwrap_or_default();
        col.sort_unstable();
        col.dedup();
        while let Some(&pivot) = col.last() {
            match pivot_owner.get(&pivot) {
                Some(other) => col = symmetric_difference(&col, other),
                None => break,
            }
        }
        if let Some(&pivot) = col.last() {
            pivot_owner.insert(pivot, col);
            rank2 += 1;
        }
    }
    let b2 = counts.faces - rank2;
    let b1 = counts.edges - rank1 - rank2;
    let euler = counts.vertices as i64 - counts.edges as i64 + counts.faces as i64;
    Ok(BettiNumbers { b0, b1, b2, euler })
}

/// The homotopy type of a connected cubical complex on a grid (docs/theory-notes.md §7 step 4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case", tag = "kind", content = "circles")]
pub enum HomotopyType {
    /// No free cell.
    Empty,
    /// More than one component: TC is undefined.
    Disconnected(usize),
    /// A wedge of `k` circles (a point for `k = 0`): every connected planar complex and every proper
    /// sub-complex of the torus.
    WedgeOfCircles(usize),
    /// The full torus T².
    Torus,
}

/// The topological-complexity estimate of a navigation space (docs/theory-notes.md §7), non-reduced convention
/// as in the thesis (TC(disk) = 1, TC(S¹) = 2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct TcEstimate {
    /// Betti numbers of the complex.
    pub betti: BettiNumbers,
    /// Homotopy type read off the Betti numbers.
    pub homotopy_type: HomotopyType,
    /// TC: 1, 2, 3 for a wedge of 0, 1, ≥ 2 circles; 3 for the torus; `None` when empty or disconnected.
    pub tc: Option<u32>,
    /// Lusternik–Schnirelmann category (non-reduced): 1 for a point, 2 for a non-trivial wedge, 3 for the torus.
    pub cat: Option<u32>,
}

/// Estimates TC from the homotopy type (docs/theory-notes.md §7 steps 1–5), the scalable replacement of
/// thesis Algorithm 8.5.
///
/// Deviation: the thesis estimates TC by Algorithm 8.5, which partitions `V` rather than `V × V`
/// and does not compute TC (docs/theory-notes.md §6); this reads TC off the homotopy type instead, which is exact
/// for grids (TC is a homotopy invariant; TC(∨_k S¹) = 1, 2, 3 for k = 0, 1, ≥ 2; TC(T²) = 3).
#[must_use]
pub fn estimate_tc(complex: &CubicalComplex) -> TcEstimate {
    let betti = betti_numbers(complex);
    let homotopy_type = if betti.b0 == 0 {
        HomotopyType::Empty
    } else if betti.b0 > 1 {
        HomotopyType::Disconnected(betti.b0)
    } else if betti.b2 == 1 {
        HomotopyType::Torus
    } else {
        HomotopyType::WedgeOfCircles(betti.b1)
    };
    let (tc, cat) = match homotopy_type {
        HomotopyType::Empty | HomotopyType::Disconnected(_) => (None, None),
        HomotopyType::Torus => (Some(3), Some(3)),
        HomotopyType::WedgeOfCircles(0) => (Some(1), Some(1)),
        HomotopyType::WedgeOfCircles(1) => (Some(2), Some(2)),
        HomotopyType::WedgeOfCircles(_) => (Some(3), Some(2)),
    };
    TcEstimate { betti, homotopy_type, tc, cat }
}

fn symmetric_difference(a: &[usize], b: &[usize]) -> Vec<usize> {
    let (mut i, mut j) = (0, 0);
    let mut out = Vec::with_capacity(a.len() + b.len());
    while i < a.len() || j < b.len() {
        match (a.get(i), b.get(j)) {
            (Some(x), Some(y)) if x == y => {
                i += 1;
                j += 1;
            }
            (Some(x), Some(y)) if x < y => {
                out.push(*x);
                i += 1;
            }
            (Some(_), Some(y)) => {
                out.push(*y);
                j += 1;
            }
            (Some(x), None) => {
                out.push(*x);
                i += 1;
            }
            (None, Some(y)) => {
                out.push(*y);
                j += 1;
            }
            (None, None) => break,
        }
    }
    out
}

/// Disjoint-set forest with path halving and union by size.
pub(crate) struct UnionFind {
    parent: Vec<u32>,
    size: Vec<u32>,
}

impl UnionFind {
    pub(crate) fn new(n: usize) -> Self {
        UnionFind { parent: (0..n as u32).collect(), size: vec![1; n] }
    }

    pub(crate) fn find(&mut self, mut x: usize) -> usize {
        while self.parent[x] as usize != x {
            let p = self.parent[x] as usize;
            self.parent[x] = self.parent[p];
            x = self.parent[x] as usize;
        }
        x
    }

    pub(crate) fn union(&mut self, a: usize, b: usize) {
        let (mut ra, mut rb) = (self.find(a), self.find(b));
        if ra == rb {
            return;
        }
        if self.size[ra] < self.size[rb] {
            std::mem::swap(&mut ra, &mut rb);
        }
        self.parent[rb] = ra as u32;
        self.size[ra] += self.size[rb];
    }
}

#[cfg(test)]
mod tests;
