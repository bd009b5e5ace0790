//! Vertex subsets of a small cubical complex as `u64` bitsets (bit `i` = the `i`-th free cell in
//! row-major order), with the neighbour and face masks that the partition searches of Algorithm 8.5
//! need: connected components, induced edge and face counts, and the enumeration of connected
//! subsets and of induced subtrees.

use std::collections::HashMap;

use crate::complex::CubicalComplex;
use crate::error::{Error, Result};
use crate::homotopy::{PathLabeling, WordConvention};

/// The free cells of a complex as bit positions, with their neighbourhoods and the faces of `K`.
pub(crate) struct VertexBits {
    /// Cell index of each bit.
    pub(crate) vertices: Vec<usize>,
    /// Bit `j` of `adjacency[i]` is set iff vertices `i` and `j` are 4-neighbours.
    pub(crate) adjacency: Vec<u64>,
    /// The four corners of every face of `K`, one mask per face.
    faces: Vec<u64>,
    /// Whether `K` is the full torus (then `K[V]` has b2 = 1).
    full_torus: bool,
    /// Empty, or after [`VertexBits::with_homology`] `(j, c)` for every neighbour `j` of vertex `i`:
    /// the class `c` ∈ ℤ^m of the step i → j in H₁(K), the abelianised word of [`PathLabeling`].
    homology: Vec<Vec<(usize, Vec<i32>)>>,
}

impl VertexBits {
    /// The bitset form of `complex`; errors above 64 free cells.
    pub(crate) fn new(complex: &CubicalComplex) -> Result<Self> {
        let vertices = complex.vertices();
        if vertices.len() > 64 {
            return Err(Error::TooLarge { what: "number of free cells for a bitset search".into(), size: vertices.len().to_string(), limit: "64".into() });
        }
        let local: HashMap<usize, usize> = vertices.iter().enumerate().map(|(i, &v)| (v, i)).collect();
        let bit = |cell: usize| local.get(&cell).map_or(0, |&i| 1u64 << i);
        let adjacency = vertices.iter().map(|&v| complex.neighbors(v).fold(0u64, |m, u| m | bit(u))).collect();
        let faces = complex.faces().into_iter().filter_map(|f| complex.block_corners(f)).map(|corners| corners.iter().fold(0u64, |m, &c| m | bit(c))).collect();
        Ok(VertexBits { vertices, adjacency, faces, full_torus: complex.is_full_torus(), homology: Vec::new() })
    }

    /// The bitset form of `complex` with the homology classes of its edges, for [`VertexBits::has_essential_loop`].
    pub(crate) fn with_homology(complex: &CubicalComplex) -> Result<Self> {
        let mut bits = VertexBits::new(complex)?;
        let labeling = PathLabeling::new(complex)?;
        let m = labeling.n_generators();
        let class_of = |u: usize, v: usize| {
            let mut word = labeling.identity();
            labeling.push_step(complex, &mut word, u, v);
            if labeling.convention() == WordConvention::Winding {
                return word;
            }
            let mut class = vec![0; m];
            for letter in word {
                class[letter.unsigned_abs() as usize - 1] += letter.signum();
            }
            class
        };
        let vertices = &bits.vertices;
        bits.homology = (0..vertices.len()).map(|i| bits_iter(bits.adjacency[i]).map(|j| (j, class_of(vertices[i], vertices[j]))).collect()).collect();
        Ok(bits)
    }

    /// The mask of all free cells.
    pub(crate) fn all(&self) -> u64 {
        if self.vertices.len() == 64 { u64::MAX } else { (1u64 << self.vertices.len()) - 1 }
    }

    /// The bit of cell `cell`, if it is free.
    pub(crate) fn bit_of(&self, cell: usize) -> Option<usize> {
        self.vertices.iter().position(|&v| v == cell)
    }

    /// The cell mask (over all cells of the grid) of the vertex set `mask`.
    pub(crate) fn cell_mask(&self, mask: u64, n_cells: usize) -> Vec<bool> {
        let mut part = vec![false; n_cells];
        for (i, &v) in self.vertices.iter().enumerate() {
            if mask & (1 << i) != 0 {
                part[v] = true;
            }
        }
        part
    }

    /// The cells of the vertex set `mask`.
    pub(crate) fn cells(&self, mask: u64) -> impl Iterator<Item = usize> + '_ {
        bits_iter(mask).map(|i| self.vertices[i])
    }

    /// The number of connected components of the induced graph G[mask].
    pub(crate) fn components(&self, mask: u64) -> usize {
        let mut left = mask;
        let mut count = 0;
        while left != 0 {
            count += 1;
            left &= !self.component_of(left & left.wrapping_neg(), mask);
        }
        count
    }

    /// The vertex sets of the connected components of G[mask].
    pub(crate) fn component_masks(&self, mask: u64) -> Vec<u64> {
        let mut left = mask;
        let mut out = Vec::new();
        while left != 0 {
            let comp = self.component_of(left & left.wrapping_neg(), mask);
            out.push(comp);
            left &= !comp;
        }
        out
    }

    /// Whether G[mask] is connected and non-empty.
    pub(crate) fn is_connected(&self, mask: u64) -> bool {
        mask != 0 && self.component_of(mask & mask.wrapping_neg(), mask) == mask
    }

    /// |E| of the induced graph G[mask].
    pub(crate) fn n_edges(&self, mask: u64) -> u32 {
        bits_iter(mask).map(|i| (self.adjacency[i] & mask).count_ones()).sum::<u32>() / 2
    }

    /// Whether G[mask] is a tree (connected, |E| = |V| − 1): by docs/theory-notes.md §6 Prop. A, exactly the
    /// parts that pass Algorithms 8.3 + 8.4 as printed.
    pub(crate) fn is_induced_tree(&self, mask: u64) -> bool {
        self.n_edges(mask) + 1 == mask.count_ones() && self.is_connected(mask)
    }

    /// Whether G[mask] has no cycle (|E| = |V| − number of components).
    pub(crate) fn is_induced_forest(&self, mask: u64) -> bool {
        self.n_edges(mask) as usize + self.components(mask) == mask.count_ones() as usize
    }

    /// The vertices outside `set` with at least two neighbours in it.
    pub(crate) fn touching_twice(&self, set: u64) -> u64 {
        let (mut once, mut twice) = (0u64, 0u64);
        for i in bits_iter(set) {
            twice |= once & self.adjacency[i];
            once |= self.adjacency[i];
        }
        twice & !set
    }

    /// Whether the induced sub-complex K[mask] is connected and simply connected: b0 = 1 and
    /// b1 = b0 + b2 − χ = 0 with χ = |V| − |E| + |F| (docs/theory-notes.md §7), b2 = 1 only for the full torus.
    /// By docs/theory-notes.md §6 Prop. B, exactly the parts that pass Algorithms 8.3 + 8.4 as corrected.
    pub(crate) fn is_simply_connected(&self, mask: u64) -> bool {
        if !self.is_connected(mask) || (self.full_torus && mask == self.all()) {
            return false;
        }
        let n_faces = self.faces.iter().filter(|&&f| f & mask == f).count() as i64;
        i64::from(mask.count_ones()) - i64::from(self.n_edges(mask)) + n_faces == 1
    }

    /// Whether G[mask] contains an edge loop that is not null-homologous in `K` (a loop around a hole,
    /// or around the torus). Such a loop is non-trivial in π₁ of every sub-complex containing it
    /// (its image in H₁(K) is not zero), so no superset of `mask` is simply connected. Needs
    /// [`VertexBits::with_homology`]; false otherwise.
    pub(crate) fn has_essential_loop(&self, mask: u64) -> bool {
        if self.homology.is_empty() {
            return false;
        }
        // Lift each component of G[mask] along a spanning tree; an edge that does not close up in
        // the lift closes a loop with a non-zero class.
        let mut lift: Vec<Option<Vec<i32>>> = vec![None; self.vertices.len()];
        let mut left = mask;
        while left != 0 {
            let seed = left.trailing_zeros() as usize;
            let m = self.homology[seed].first().map_or(0, |(_, c)| c.len());
            lift[seed] = Some(vec![0; m]);
            left &= !(1 << seed);
            let mut stack = vec![seed];
            while let Some(i) = stack.pop() {
                for (j, class) in &self.homology[i] {
                    if mask & (1 << j) == 0 {
                        continue;
                    }
                    let at: Vec<i32> = lift[i].iter().flatten().zip(class).map(|(a, c)| a + c).collect();
                    match &lift[*j] {
                        Some(there) if *there != at => return true,
                        Some(_) => {}
                        None => {
                            lift[*j] = Some(at);
                            left &= !(1 << j);
                            stack.push(*j);
                        }
                    }
                }
            }
        }
        false
    }

    fn component_of(&self, seed: u64, mask: u64) -> u64 {
        let mut comp = seed;
        let mut frontier = seed;
        while frontier != 0 {
            let i = frontier.trailing_zeros() as usize;
            frontier &= frontier - 1;
            let new = self.adjacency[i] & mask & !comp;
            comp |= new;
            frontier |= new;
        }
        comp
    }
}

/// The indices of the set bits of `mask`, lowest first.
pub(crate) fn bits_iter(mask: u64) -> impl Iterator<Item = usize> {
    let mut left = mask;
    std::iter::from_fn(move || {
        (left != 0).then(|| {
            let i = left.trailing_zeros() as usize;
            left &= left - 1;
            i
        })
    })
}

/// The subset of `mask` whose bit indices satisfy `keep`.
pub(crate) fn select(mask: u64, keep: impl Fn(usize) -> bool) -> u64 {
    bits_iter(mask).filter(|&i| keep(i)).fold(0, |m, i| m | (1 << i))
}

/// Σ_{i ∈ mask} `weight(i)`.
pub(crate) fn sum_over(mask: u64, weight: impl Fn(usize) -> i64) -> i64 {
    bits_iter(mask).map(weight).sum()
}

/// Which vertex sets [`enumerate_parts`] reports.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum Growth {
    /// Every connected set.
    Connected,
    /// Only the sets that induce a tree: a vertex is added only with exactly one neighbour in the
    /// set. The pruning is exact: a vertex with two neighbours in a connected set closes a cycle,
    /// and a cycle of an induced graph stays in the graph induced by every superset.
    InducedTree,
}

/// Calls `report(set', excluded')` once for every subset `set'` of `allowed` of the kind `growth`
/// that contains `set` and is reached by adding vertices of `ext` (the candidates adjacent to
/// `set`) but none of `excluded`; each subset exactly once. `excluded'` is what the branch has ruled
/// out: those vertices never join `set'` below it. When `report` returns false the supersets
/// reached from `set'` are skipped.
pub(crate) fn enumerate_parts(growth: Growth, set: u64, ext: u64, excluded: u64, allowed: u64, adjacency: &[u64], report: &mut dyn FnMut(u64, u64) -> bool) {
    if !report(set, excluded) {
        return;
    }
    let mut ext_left = ext;
    let mut excl = excluded;
    while ext_left != 0 {
        let v = ext_left & ext_left.wrapping_neg();
        ext_left &= !v;
        let i = v.trailing_zeros() as usize;
        let new_set = set | v;
        let new_ext = match growth {
            Growth::Connected => (ext_left | (adjacency[i] & allowed)) & !new_set & !excl,
            // Candidates that already touch `set` now touch it twice: drop them (not into `excl`:
            // they can never be added below, and the enumeration stays the same).
            Growth::InducedTree => {
                let fresh = select(adjacency[i] & allowed & !new_set & !excl & !ext_left, |u| (adjacency[u] & new_set).count_ones() == 1);
                (ext_left & !adjacency[i]) | fresh
            }
        };
        enumerate_parts(growth, new_set, new_ext, excl, allowed, adjacency, report);
        excl |= v;
    }
}
