//! Compressed sparse row matrices: the storage of transition and observation models.

use crate::error::{Error, Result};

/// A row-major compressed sparse matrix of `f64` (CSR).
///
/// Row `i` holds the entries `values[row_ptr[i]..row_ptr[i + 1]]` in the columns
/// `col_idx[row_ptr[i]..row_ptr[i + 1]]`, columns strictly increasing within a row. A transition
/// model stores one such matrix per action (rows: states, columns: successor states), so value
/// iteration is a sequence of sparse matrix-vector products.
#[derive(Debug, Clone, PartialEq)]
pub struct SparseMatrix {
    n_rows: usize,
    n_cols: usize,
    row_ptr: Vec<usize>,
    col_idx: Vec<u32>,
    values: Vec<f64>,
}

impl SparseMatrix {
    /// Builds a matrix from CSR parts, checking their consistency.
    pub fn from_csr(n_rows: usize, n_cols: usize, row_ptr: Vec<usize>, col_idx: Vec<u32>, values: Vec<f64>) -> Result<Self> {
        if row_ptr.len() != n_rows + 1 {
            return Err(Error::InvalidSparse(format!("row_ptr has length {}, expected {}", row_ptr.len(), n_rows + 1)));
        }
        if col_idx.len() != values.len() {
            return Err(Error::InvalidSparse(format!("{} column indices for {} values", col_idx.len(), values.len())));
        }
        if row_ptr[0] != 0 || row_ptr[n_rows] != values.len() {
            return Err(Error::InvalidSparse("row_ptr must start at 0 and end at the number of values".into()));
        }
        if n_cols > u32::MAX as usize {
            return Err(Error::InvalidSparse(format!("{n_cols} columns exceed the u32 index range")));
        }
        for row in 0..n_rows {
            let (lo, hi) = (row_ptr[row], row_ptr[row + 1]);
            if lo > hi {
                return Err(Error::InvalidSparse(format!("row {row}: row_ptr decreases")));
            }
            let cols = &col_idx[lo..hi];
            for (k, c) in cols.iter().enumerate() {
                if *c as usize >= n_cols {
                    return Err(Error::InvalidSparse(format!("row {row}: column {c} out of range 0..{n_cols}")));
                }
                if k > 0 && cols[k - 1] >= *c {
                    return Err(Error::InvalidSparse(format!("row {row}: columns not strictly increasing")));
                }
            }
        }
        Ok(SparseMatrix { n_rows, n_cols, row_ptr, col_idx, values })
    }

    /// Builds a matrix from `(row, col, value)` triplets; duplicates are summed.
    pub fn from_triplets(n_rows: usize, n_cols: usize, triplets: &[(usize, usize, f64)]) -> Result<Self> {
        let mut sorted: Vec<(usize, usize, f64)> = Vec::with_capacity(triplets.len());
        for &(r, c, v) in triplets {
            if r >= n_rows || c >= n_cols {
                return Err(Error::InvalidSparse(format!("entry ({r}, {c}) outside a {n_rows} x {n_cols} matrix")));
            }
            sorted.push((r, c, v));
        }
        sorted.sort_by_key(|&(r, c, _)| (r, c));
        let mut row_ptr = vec![0usize; n_rows + 1];
        let mut col_idx = Vec::with_capacity(sorted.len());
        let mut values: Vec<f64> = Vec::with_capacity(sorted.len());
        let mut last: Option<(usize, usize)> = None;
        for (r, c, v) in sorted {
            if last == Some((r, c)) {
                if let Some(x) = values.last_mut() {
                    *x += v;
                }
                continue;
            }
            last = Some((r, c));
            row_ptr[r + 1] += 1;
            col_idx.push(c as u32);
            values.push(v);
        }
        for r in 0..n_rows {
            row_ptr[r + 1] += row_ptr[r];
        }
        SparseMatrix::from_csr(n_rows, n_cols, row_ptr, col_idx, values)
    }

    /// Builds a matrix from dense rows, keeping the non-zero entries.
    pub fn from_dense(rows: &[Vec<f64>]) -> Result<Self> {
        let n_cols = rows.first().map_or(0, Vec::len);
        let mut triplets = Vec::new();
        for (r, row) in rows.iter().enumerate() {
            if row.len() != n_cols {
                return Err(Error::InvalidSparse(format!("row {r} has {} entries, expected {n_cols}", row.len())));
            }
            for (c, v) in row.iter().enumerate() {
                if *v != 0.0 {
                    triplets.push((r, c, *v));
                }
            }
        }
        SparseMatrix::from_triplets(rows.len(), n_cols, &triplets)
    }

    /// Number of rows.
    #[must_use]
    pub fn n_rows(&self) -> usize {
        self.n_rows
    }

    /// Number of columns.
    #[must_use]
    pub fn n_cols(&self) -> usize {
        self.n_cols
    }

    /// Number of stored entries.
    #[must_use]
    pub fn nnz(&self) -> usize {
        self.values.len()
    }

    /// Row `row` as parallel slices `(columns, values)`.
    #[must_use]
    pub fn row(&self, row: usize) -> (&[u32], &[f64]) {
        let (lo, hi) = (self.row_ptr[row], self.row_ptr[row + 1]);
        (&self.col_idx[lo..hi], &self.values[lo..hi])
    }

    /// The entry at `(row, col)`, zero when not stored.
    #[must_use]
    pub fn get(&self, row: usize, col: usize) -> f64 {
        let (cols, vals) = self.row(row);
        cols.binary_search(&(col as u32)).map_or(0.0, |k| vals[k])
    }

    /// `sum_j A[row, j] x[j]`.
    #[must_use]
    pub fn row_dot(&self, row: usize, x: &[f64]) -> f64 {
        let (cols, vals) = self.row(row);
        cols.iter().zip(vals).map(|(c, v)| v * x[*c as usize]).sum()
    }

    /// Row pointers (length `n_rows + 1`).
    #[must_use]
    pub fn row_ptr(&self) -> &[usize] {
        &self.row_ptr
    }

    /// Column indices of all entries.
    #[must_use]
    pub fn col_idx(&self) -> &[u32] {
        &self.col_idx
    }

    /// Values of all entries.
    #[must_use]
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// The matrix as dense rows (for small models and tests).
    #[must_use]
    pub fn to_dense(&self) -> Vec<Vec<f64>> {
        (0..self.n_rows)
            .map(|r| {
                let mut row = vec![0.0; self.n_cols];
                let (cols, vals) = self.row(r);
                for (c, v) in cols.iter().zip(vals) {
                    row[*c as usize] = *v;
                }
                row
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn triplets_sum_duplicates_and_round_trip() {
        let m = SparseMatrix::from_triplets(2, 3, &[(1, 2, 0.5), (0, 1, 1.0), (1, 2, 0.25), (1, 0, 0.25)]).unwrap();
        assert_eq!(m.to_dense(), vec![vec![0.0, 1.0, 0.0], vec![0.25, 0.0, 0.75]]);
        assert_eq!(SparseMatrix::from_dense(&m.to_dense()).unwrap(), m);
        assert_eq!(m.row_dot(1, &[4.0, 0.0, 4.0]), 4.0);
        assert_eq!(m.get(1, 2), 0.75);
        assert_eq!(m.get(0, 0), 0.0);
    }

    #[test]
    fn inconsistent_parts_are_rejected() {
        assert!(SparseMatrix::from_csr(1, 2, vec![0, 2], vec![1, 0], vec![0.5, 0.5]).is_err());
        assert!(SparseMatrix::from_csr(1, 2, vec![0, 1], vec![2], vec![1.0]).is_err());
        assert!(SparseMatrix::from_triplets(1, 1, &[(0, 1, 1.0)]).is_err());
    }
}
