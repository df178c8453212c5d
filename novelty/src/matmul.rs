//! The one place that calls the `gemm` crate: a bounds-checked matrix view and `dst (+)= a · b`.
//!
//! Every matrix product of the RND forward and backward pass goes through [`matmul`] on flat,
//! preallocated `f32` buffers. Transposes are strides ([`Mat::t`]), never copies.

/// A read-only strided view of a `rows × cols` matrix inside a flat slice:
/// element `(i, j)` is `data[i * rs + j * cs]`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Mat<'a> {
    data: &'a [f32],
    rows: usize,
    cols: usize,
    rs: usize,
    cs: usize,
}

impl<'a> Mat<'a> {
    /// A contiguous row-major `rows × cols` view of the front of `data`.
    pub(crate) fn new(data: &'a [f32], rows: usize, cols: usize) -> Self {
        Self {
            data,
            rows,
            cols,
            rs: cols,
            cs: 1,
        }
    }

    /// The transposed view (no copy).
    pub(crate) fn t(self) -> Self {
        Self {
            data: self.data,
            rows: self.cols,
            cols: self.rows,
            rs: self.cs,
            cs: self.rs,
        }
    }

    /// Largest index the view touches plus one (0 for an empty view).
    fn extent(&self) -> usize {
        if self.rows == 0 || self.cols == 0 {
            0
        } else {
            (self.rows - 1) * self.rs + (self.cols - 1) * self.cs + 1
        }
    }
}

/// How many threads one product may use. Every product runs on the thread that calls it:
/// the crate parallelises by splitting batches into per-thread shards instead (larger
/// products per thread, no synchronisation inside a layer), so `One` is the only variant.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Threads {
    /// On the calling thread only.
    One,
}

/// `dst[..m*n] = a · b` (or `+=` when `accumulate`), `dst` row-major `m × n`, `a` is `m × k`,
/// `b` is `k × n`.
///
/// # Panics
/// If the shapes disagree or a view reaches past its slice. The callers pass shapes fixed by
/// the network layout, so a panic here is a bug in this crate, never the result of bad input;
/// the checks are what make the `unsafe` call below sound.
pub(crate) fn matmul(dst: &mut [f32], a: Mat<'_>, b: Mat<'_>, accumulate: bool, threads: Threads) {
    assert_eq!(a.cols, b.rows, "inner dimensions differ");
    let (m, n, k) = (a.rows, b.cols, a.cols);
    assert!(dst.len() >= m * n, "destination too small");
    assert!(a.extent() <= a.data.len(), "lhs view out of bounds");
    assert!(b.extent() <= b.data.len(), "rhs view out of bounds");
    if m == 0 || n == 0 {
        return;
    }
    if k == 0 {
        if !accumulate {
            dst[..m * n].fill(0.0);
        }
        return;
    }
    let parallelism = match threads {
        Threads::One => gemm::Parallelism::None,
    };
    // SAFETY: `dst` is an exclusive borrow of at least m*n elements written at i*n + j; `a` and
    // `b` are shared borrows (so they cannot alias `dst`) whose every touched index, at most
    // `extent() - 1`, was checked to lie inside their slices above. All strides are
    // non-negative and fit in isize because they index existing allocations.
    unsafe {
        gemm::gemm(
            m,
            n,
            k,
            dst.as_mut_ptr(),
            1,
            n as isize,
            accumulate,
            a.data.as_ptr(),
            a.cs as isize,
            a.rs as isize,
            b.data.as_ptr(),
            b.cs as isize,
            b.rs as isize,
            1.0,
            1.0,
            false,
            false,
            false,
            parallelism,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive(a: &[f32], b: &[f32], m: usize, k: usize, n: usize) -> Vec<f32> {
        let mut out = vec![0.0; m * n];
        for i in 0..m {
            for j in 0..n {
                out[i * n + j] = (0..k).map(|p| a[i * k + p] * b[p * n + j]).sum();
            }
        }
        out
    }

    #[test]
    fn matches_naive_product_with_transposes_and_accumulation() {
        let (m, k, n) = (7, 5, 3);
        let a: Vec<f32> = (0..m * k).map(|i| (i as f32 * 0.37).sin()).collect();
        let b: Vec<f32> = (0..k * n).map(|i| (i as f32 * 0.11).cos()).collect();
        let want = naive(&a, &b, m, k, n);
        let mut dst = vec![0.0; m * n];
        matmul(
            &mut dst,
            Mat::new(&a, m, k),
            Mat::new(&b, k, n),
            false,
            Threads::One,
        );
        for (x, y) in dst.iter().zip(&want) {
            assert!((x - y).abs() < 1e-5);
        }
        // a stored transposed (k × m), b stored transposed (n × k)
        let mut at = vec![0.0; k * m];
        for i in 0..m {
            for p in 0..k {
                at[p * m + i] = a[i * k + p];
            }
        }
        let mut bt = vec![0.0; n * k];
        for p in 0..k {
            for j in 0..n {
                bt[j * k + p] = b[p * n + j];
            }
        }
        matmul(
            &mut dst,
            Mat::new(&at, k, m).t(),
            Mat::new(&bt, n, k).t(),
            true,
            Threads::One,
        );
        for (x, y) in dst.iter().zip(&want) {
            assert!((x - 2.0 * y).abs() < 1e-5);
        }
    }

    #[test]
    #[should_panic(expected = "out of bounds")]
    fn refuses_a_view_past_its_slice() {
        let a = vec![0.0; 5];
        let b = vec![0.0; 6];
        let mut dst = vec![0.0; 6];
        matmul(
            &mut dst,
            Mat::new(&a, 2, 3),
            Mat::new(&b, 3, 2),
            false,
            Threads::One,
        );
    }
}
