//! The cubical complex of thesis Algorithm 8.1: vertices are free cells, edges join 4-neighbouring
//! free cells, faces are 2 x 2 blocks of free cells (with wrap-around on a periodic grid).
//!
//! This is the 4-foreground / 8-background convention: obstacle cells that touch only diagonally
//! merge into one hole. Vertex ids are cell indices (`y * width + x`); edge ids are `2 * cell + dir`
//! with `dir = 0` for the edge to the right neighbour and `dir = 1` for the edge to the neighbour
//! below; face ids are the index of the face's top-left cell.

use crate::error::{Error, Result};
use crate::grid::{Boundary, OccupancyGrid};

/// The cubical complex `K = (V, E, F)` of an occupancy grid, thesis Algorithm 8.1.
#[derive(Debug, Clone)]
pub struct CubicalComplex {
    grid: OccupancyGrid,
    boundary: Boundary,
}

/// Size of a cubical complex.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct ComplexCounts {
    /// |V|, free cells.
    pub vertices: usize,
    /// |E|, pairs of 4-neighbouring free cells.
    pub edges: usize,
    /// |F|, 2 x 2 blocks of free cells.
    pub faces: usize,
}

impl CubicalComplex {
    /// Builds the complex of `grid` (thesis Algorithm 8.1); cost O(W H).
    ///
    /// A periodic grid needs `W, H >= 3`: with 2 columns the left and right neighbours coincide and
    /// the complex would have double edges.
    pub fn new(grid: OccupancyGrid, boundary: Boundary) -> Result<Self> {
        if boundary == Boundary::Periodic && (grid.width() < 3 || grid.height() < 3) {
            return Err(Error::InvalidGrid(format!(
                "a periodic grid must be at least 3 x 3, got {} x {}",
                grid.width(),
                grid.height()
            )));
        }
        Ok(CubicalComplex { grid, boundary })
    }

    /// The underlying grid.
    #[must_use]
    pub fn grid(&self) -> &OccupancyGrid {
        &self.grid
    }

    /// Planar or periodic.
    #[must_use]
    pub fn boundary(&self) -> Boundary {
        self.boundary
    }

    /// Whether this is a periodic grid with every cell free (the full torus, b2 = 1).
    #[must_use]
    pub fn is_full_torus(&self) -> bool {
        self.boundary == Boundary::Periodic && self.grid.n_free() == self.grid.width() * self.grid.height()
    }

    /// Number of cell indices (`W * H`); vertex ids lie below it.
    #[must_use]
    pub fn n_cells(&self) -> usize {
        self.grid.width() * self.grid.height()
    }

    /// Whether cell `v` is a vertex (free).
    #[must_use]
    pub fn is_vertex(&self, v: usize) -> bool {
        self.grid.is_free_index(v)
    }

    /// The cell `dir` steps from `cell`: `dir` 0 right, 1 down, 2 left, 3 up; `None` outside a planar grid.
    #[must_use]
    pub fn step(&self, cell: usize, dir: usize) -> Option<usize> {
        let (w, h) = (self.grid.width(), self.grid.height());
        let (x, y) = (cell % w, cell / w);
        let periodic = self.boundary == Boundary::Periodic;
        let (nx, ny) = match dir {
            0 if x + 1 < w => (x + 1, y),
            0 if periodic => (0, y),
            1 if y + 1 < h => (x, y + 1),
            1 if periodic => (x, 0),
            2 if x > 0 => (x - 1, y),
            2 if periodic => (w - 1, y),
            3 if y > 0 => (x, y - 1),
            3 if periodic => (x, h - 1),
            _ => return None,
        };
        Some(ny * w + nx)
    }

    /// The free 4-neighbours of vertex `v` (edges of `K` at `v`), in the order right, down, left, up.
    pub fn neighbors(&self, v: usize) -> impl Iterator<Item = usize> + '_ {
        (0..4).filter_map(move |d| self.step(v, d)).filter(move |&u| self.grid.is_free_index(u))
    }

    /// Whether edge id `e = 2 * cell + dir` (dir 0 right, 1 down) is an edge of `K`.
    #[must_use]
    pub fn is_edge(&self, e: usize) -> bool {
        let (cell, dir) = (e / 2, e % 2);
        self.grid.is_free_index(cell) && self.step(cell, dir).is_some_and(|u| self.grid.is_free_index(u))
    }

    /// Endpoints `(from, to)` of edge id `e` in its canonical orientation (towards +x or +y).
    #[must_use]
    pub fn edge_endpoints(&self, e: usize) -> Option<(usize, usize)> {
        let (cell, dir) = (e / 2, e % 2);
        self.step(cell, dir).map(|u| (cell, u))
    }

    /// The edge joining neighbouring vertices `u` and `v`, with `+1` if `u -> v` is the canonical
    /// orientation and `-1` otherwise.
    #[must_use]
    pub fn edge_between(&self, u: usize, v: usize) -> Option<(usize, i32)> {
        for dir in 0..2 {
            if self.step(u, dir) == Some(v) {
                return Some((2 * u + dir, 1));
            }
            if self.step(v, dir) == Some(u) {
                return Some((2 * v + dir, -1));
            }
        }
        None
    }

    /// The four corners `[c00, c10, c01, c11]` of the block whose top-left cell is `cell`
    /// (`c10` right of `c00`, `c01` below it), if the block exists (always on a periodic grid).
    #[must_use]
    pub fn block_corners(&self, cell: usize) -> Option<[usize; 4]> {
        let c10 = self.step(cell, 0)?;
        let c01 = self.step(cell, 1)?;
        let c11 = self.step(c10, 1)?;
        Some([cell, c10, c01, c11])
    }

    /// Whether the block with top-left cell `cell` is a face of `K` (all four corners free).
    #[must_use]
    pub fn is_face(&self, cell: usize) -> bool {
        self.block_corners(cell).is_some_and(|c| c.iter().all(|&v| self.grid.is_free_index(v)))
    }

    /// The boundary of face `f` as canonical edge ids with orientation signs, traversed
    /// `c00 -> c10 -> c11 -> c01 -> c00` (top, right side, bottom reversed, left side reversed).
    #[must_use]
    pub fn face_boundary(&self, f: usize) -> Option<[(usize, i32); 4]> {
        let [c00, c10, c01, _] = self.block_corners(f)?;
        Some([(2 * c00, 1), (2 * c10 + 1, 1), (2 * c01, -1), (2 * c00 + 1, -1)])
    }

    /// |V|, |E|, |F|.
    #[must_use]
    pub fn counts(&self) -> ComplexCounts {
        let n = self.n_cells();
        let mut edges = 0;
        let mut faces = 0;
        let mut vertices = 0;
        for cell in 0..n {
            if !self.grid.is_free_index(cell) {
                continue;
            }
            vertices += 1;
            edges += usize::from(self.is_edge(2 * cell)) + usize::from(self.is_edge(2 * cell + 1));
            faces += usize::from(self.is_face(cell));
        }
        ComplexCounts { vertices, edges, faces }
    }

    /// Euler characteristic χ = |V| − |E| + |F|.
    #[must_use]
    pub fn euler_characteristic(&self) -> i64 {
        let c = self.counts();
        c.vertices as i64 - c.edges as i64 + c.faces as i64
    }

    /// All edges of `K` as canonical edge ids.
    #[must_use]
    pub fn edges(&self) -> Vec<usize> {
        (0..2 * self.n_cells()).filter(|&e| self.is_edge(e)).collect()
    }

    /// All faces of `K` as face ids.
    #[must_use]
    pub fn faces(&self) -> Vec<usize> {
        (0..self.n_cells()).filter(|&f| self.is_face(f)).collect()
    }

    /// All vertices of `K`.
    #[must_use]
    pub fn vertices(&self) -> Vec<usize> {
        (0..self.n_cells()).filter(|&v| self.is_vertex(v)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn open_grid_counts_match_closed_forms() {
        let k = CubicalComplex::new(OccupancyGrid::open(5, 4).unwrap(), Boundary::Planar).unwrap();
        // |E| = (W-1)H + W(H-1), |F| = (W-1)(H-1), χ = 1 (a disk).
        assert_eq!(k.counts(), ComplexCounts { vertices: 20, edges: 4 * 4 + 5 * 3, faces: 12 });
        assert_eq!(k.euler_characteristic(), 1);
        let t = CubicalComplex::new(OccupancyGrid::open(5, 4).unwrap(), Boundary::Periodic).unwrap();
        // Torus: |E| = 2WH, |F| = WH, χ = 0.
        assert_eq!(t.counts(), ComplexCounts { vertices: 20, edges: 40, faces: 20 });
        assert!(t.is_full_torus());
        assert!(CubicalComplex::new(OccupancyGrid::open(2, 5).unwrap(), Boundary::Periodic).is_err());
    }

    #[test]
    fn face_boundary_closes_up() {
        let k = CubicalComplex::new(OccupancyGrid::open(4, 4).unwrap(), Boundary::Periodic).unwrap();
        for f in k.faces() {
            let b = k.face_boundary(f).unwrap();
            // Walk the boundary and come back to the start.
            let mut at = f;
            for (e, sign) in b {
                let (from, to) = k.edge_endpoints(e).unwrap();
                at = if sign > 0 {
                    assert_eq!(from, at);
                    to
                } else {
                    assert_eq!(to, at);
                    from
                };
            }
            assert_eq!(at, f);
        }
    }
}
