//! The one place that calls `matrixmultiply`'s raw-pointer sgemm, behind a bounds check.

/// A strided matrix view: `data[row * rs + col * cs]` for `row < rows`, `col < cols`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Strides {
    pub rows: usize,
    pub cols: usize,
    pub rs: usize,
    pub cs: usize,
}

impl Strides {
    /// Row-major `rows x cols`.
    pub fn row_major(rows: usize, cols: usize) -> Self {
        Strides { rows, cols, rs: cols, cs: 1 }
    }

    /// The transpose of a row-major `cols x rows` matrix, seen as `rows x cols`.
    pub fn transposed(rows: usize, cols: usize) -> Self {
        Strides { rows, cols, rs: 1, cs: rows }
    }

    fn fits(&self, len: usize) -> bool {
        self.rows == 0 || self.cols == 0 || (self.rows - 1) * self.rs + (self.cols - 1) * self.cs < len
    }
}

/// `C <- alpha A B + beta C` for `A: m x k`, `B: k x n`, `C: m x n` (C is not read when beta is 0).
///
/// Panics when a view does not fit its slice or the shapes disagree: callers check user input
/// first, so this only guards the crate's own invariants.
#[allow(unsafe_code)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn sgemm(alpha: f32, a: &[f32], sa: Strides, b: &[f32], sb: Strides, beta: f32, c: &mut [f32], sc: Strides) {
    assert!(sa.cols == sb.rows && sa.rows == sc.rows && sb.cols == sc.cols, "gemm shapes disagree");
    assert!(sa.fits(a.len()) && sb.fits(b.len()) && sc.fits(c.len()), "gemm view exceeds its buffer");
    assert!(sc.rows <= 1 || sc.rs > 0, "gemm output rows alias");
    assert!(sc.cols <= 1 || sc.cs > 0, "gemm output columns alias");
    let (m, k, n) = (sa.rows, sa.cols, sb.cols);
    if m == 0 || n == 0 {
        return;
    }
    // SAFETY: the asserts above check that every index the kernel touches,
    // `row * rs + col * cs` with `row < rows` and `col < cols`, lies inside its slice, that the
    // shapes agree, and that the strides of C do not alias; A and B are only read, C is borrowed
    // mutably and so is disjoint from A and B. Strides fit in isize because slices do.
    unsafe {
        matrixmultiply::sgemm(
            m,
            k,
            n,
            alpha,
            a.as_ptr(),
            sa.rs as isize,
            sa.cs as isize,
            b.as_ptr(),
            sb.rs as isize,
            sb.cs as isize,
            beta,
            c.as_mut_ptr(),
            sc.rs as isize,
            sc.cs as isize,
        );
    }
}
