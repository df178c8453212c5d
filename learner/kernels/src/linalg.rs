//! Safe strided matrix views over flat `f32` slices and the project's one `gemm` entry point,
//! shared by the RND networks here and the SAC networks of the `learner` crate.
//!
//! Transposes are strides, never copies: `Mat::t` swaps the row and column strides. The bounds
//! of every view are checked once when it is made, which is what makes the `unsafe` call to
//! `gemm::gemm` sound. The checks panic: shapes come from fixed network layouts, so a failed
//! check is a bug in the caller, never the result of bad input.

pub use gemm::Parallelism;

/// Number of elements a `rows x cols` view with these strides can touch (0 when empty).
#[inline]
fn extent(rows: usize, cols: usize, rs: usize, cs: usize) -> usize {
    if rows == 0 || cols == 0 {
        0
    } else {
        (rows - 1) * rs + (cols - 1) * cs + 1
    }
}

/// Read-only strided matrix view.
#[derive(Clone, Copy, Debug)]
pub struct Mat<'a> {
    data: &'a [f32],
    rows: usize,
    cols: usize,
    rs: usize,
    cs: usize,
}

impl<'a> Mat<'a> {
    /// View with explicit strides; panics if it would reach past `data` (a shape bug).
    #[inline]
    pub fn strided(data: &'a [f32], rows: usize, cols: usize, rs: usize, cs: usize) -> Self {
        assert!(
            extent(rows, cols, rs, cs) <= data.len(),
            "matrix view out of bounds"
        );
        Self {
            data,
            rows,
            cols,
            rs,
            cs,
        }
    }

    /// Dense row-major `rows x cols` view of the start of `data`.
    #[inline]
    pub fn rows(data: &'a [f32], rows: usize, cols: usize) -> Self {
        Self::strided(data, rows, cols, cols, 1)
    }

    /// The transpose (strides swapped).
    #[inline]
    pub fn t(self) -> Self {
        Self {
            rows: self.cols,
            cols: self.rows,
            rs: self.cs,
            cs: self.rs,
            ..self
        }
    }

    /// Columns `start..start + n`.
    #[inline]
    pub fn cols(self, start: usize, n: usize) -> Self {
        assert!(start + n <= self.cols, "column block out of range");
        let data = if n == 0 {
            &self.data[..0]
        } else {
            &self.data[start * self.cs..]
        };
        Self::strided(data, self.rows, n, self.rs, self.cs)
    }
}

/// Writable strided matrix view whose elements are pairwise distinct.
#[derive(Debug)]
pub struct MatMut<'a> {
    data: &'a mut [f32],
    rows: usize,
    cols: usize,
    rs: usize,
    cs: usize,
}

impl<'a> MatMut<'a> {
    /// View with explicit strides; panics if out of bounds or if two elements could alias.
    #[inline]
    pub fn strided(data: &'a mut [f32], rows: usize, cols: usize, rs: usize, cs: usize) -> Self {
        assert!(
            extent(rows, cols, rs, cs) <= data.len(),
            "matrix view out of bounds"
        );
        let row_major = cs >= 1 && rs >= cols * cs;
        let col_major = rs >= 1 && cs >= rows * rs;
        assert!(
            rows <= 1 || cols <= 1 || row_major || col_major,
            "aliasing matrix view"
        );
        Self {
            data,
            rows,
            cols,
            rs,
            cs,
        }
    }

    /// Dense row-major `rows x cols` view of the start of `data`.
    #[inline]
    pub fn rows(data: &'a mut [f32], rows: usize, cols: usize) -> Self {
        Self::strided(data, rows, cols, cols, 1)
    }
}

/// `dst = a · b` (or `dst += a · b` when `accumulate`).
pub fn matmul(dst: MatMut<'_>, a: Mat<'_>, b: Mat<'_>, accumulate: bool, par: Parallelism) {
    assert!(
        a.rows == dst.rows && b.cols == dst.cols && a.cols == b.rows,
        "matmul shape mismatch"
    );
    if dst.rows == 0 || dst.cols == 0 {
        return;
    }
    let s = |x: usize| isize::try_from(x).unwrap_or(isize::MAX);
    // SAFETY: every view was bounds-checked at construction for its rows, cols and strides;
    // `dst` is an exclusive borrow, so it does not overlap `a` or `b`, and its strides make
    // its elements distinct (checked in `MatMut::strided`), so gemm's threads never write one
    // element twice. Strides fit in isize because they index into an allocation.
    unsafe {
        gemm::gemm(
            dst.rows,
            dst.cols,
            a.cols,
            dst.data.as_mut_ptr(),
            s(dst.cs),
            s(dst.rs),
            accumulate,
            a.data.as_ptr(),
            s(a.cs),
            s(a.rs),
            b.data.as_ptr(),
            s(b.cs),
            s(b.rs),
            1.0,
            1.0,
            false,
            false,
            false,
            par,
        );
    }
}

/// `dst[..m*n] = a · b` (or `+=`) into a contiguous row-major destination, on the calling
/// thread.
#[inline]
pub fn matmul_into(dst: &mut [f32], a: Mat<'_>, b: Mat<'_>, accumulate: bool) {
    let (m, n) = (a.rows, b.cols);
    matmul(MatMut::rows(dst, m, n), a, b, accumulate, Parallelism::None);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive(
        m: usize,
        n: usize,
        k: usize,
        a: impl Fn(usize, usize) -> f32,
        b: impl Fn(usize, usize) -> f32,
    ) -> Vec<f32> {
        let mut out = vec![0.0; m * n];
        for i in 0..m {
            for j in 0..n {
                out[i * n + j] = (0..k).map(|p| a(i, p) * b(p, j)).sum();
            }
        }
        out
    }

    #[test]
    fn strided_products_match_naive() {
        let (m, n, k) = (5, 4, 3);
        let a: Vec<f32> = (0..m * k).map(|i| i as f32 * 0.5 - 3.0).collect();
        // b stored transposed: bt is n x k row-major.
        let bt: Vec<f32> = (0..n * k).map(|i| (i as f32).sin()).collect();
        let mut dst = vec![0.0; m * n];
        matmul(
            MatMut::rows(&mut dst, m, n),
            Mat::rows(&a, m, k),
            Mat::rows(&bt, n, k).t(),
            false,
            Parallelism::None,
        );
        let want = naive(m, n, k, |i, p| a[i * k + p], |p, j| bt[j * k + p]);
        for (x, y) in dst.iter().zip(&want) {
            assert!((x - y).abs() < 1e-5);
        }
        // Accumulate into a column block of a wider matrix.
        let mut wide = vec![1.0; m * (n + 2)];
        matmul(
            MatMut::strided(&mut wide[1..], m, n, n + 2, 1),
            Mat::rows(&a, m, k),
            Mat::rows(&bt, n, k).t(),
            true,
            Parallelism::None,
        );
        for i in 0..m {
            assert_eq!(wide[i * (n + 2)], 1.0);
            for j in 0..n {
                assert!((wide[i * (n + 2) + 1 + j] - 1.0 - want[i * n + j]).abs() < 1e-5);
            }
        }
        let blk = Mat::rows(&a, m, k).cols(1, 2);
        let mut d2 = vec![0.0; m];
        let ones = [1.0f32, 1.0];
        matmul(
            MatMut::rows(&mut d2, m, 1),
            blk,
            Mat::rows(&ones, 2, 1),
            false,
            Parallelism::None,
        );
        for i in 0..m {
            assert!((d2[i] - a[i * k + 1] - a[i * k + 2]).abs() < 1e-6);
        }
    }

    #[test]
    #[should_panic(expected = "out of bounds")]
    fn out_of_bounds_view_panics() {
        let v = [0.0f32; 5];
        let _ = Mat::rows(&v, 2, 3);
    }
}
