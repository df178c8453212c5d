//! Forward and backward of one `hidden -> hidden -> 3` MLP tail (layers 2 and 3) on flat,
//! preallocated buffers, plus the element-wise kernels the SAC update shares.
//!
//! Layer 1 is not here: the SAC update runs the first layers of three networks as one fused
//! product (see `layout`), then hands each network its column block of the fused activations.

use crate::config::NUM_ACTIONS;
use crate::layout::NetOffsets;
use kernels::linalg::{Mat, MatMut, Parallelism, matmul};

const A: usize = NUM_ACTIONS;

/// `x[r, start..start+n] = max(0, x[r, start..start+n] + bias)` for every row of a matrix with
/// row stride `ld`.
pub(crate) fn bias_relu(x: &mut [f32], ld: usize, start: usize, bias: &[f32]) {
    let n = bias.len();
    for row in x.chunks_exact_mut(ld) {
        for (v, b) in row[start..start + n].iter_mut().zip(bias) {
            *v = (*v + b).max(0.0);
        }
    }
}

/// `x[r, :] += bias` for a dense matrix with `bias.len()` columns.
pub(crate) fn bias_add(x: &mut [f32], bias: &[f32]) {
    for row in x.chunks_exact_mut(bias.len()) {
        for (v, b) in row.iter_mut().zip(bias) {
            *v += b;
        }
    }
}

/// `d[r, start..start+n] *= (h[r, start..start+n] > 0)`, both with row stride `ld`, and
/// `out = Σ_r` of the masked rows (the bias gradient) in the same pass. Branch-free so it
/// vectorises.
pub(crate) fn relu_mask_col_sum(
    d: &mut [f32],
    h: &[f32],
    ld: usize,
    start: usize,
    out: &mut [f32],
) {
    out.fill(0.0);
    let n = out.len();
    for (drow, hrow) in d.chunks_exact_mut(ld).zip(h.chunks_exact(ld)) {
        for ((dv, hv), o) in drow[start..start + n]
            .iter_mut()
            .zip(&hrow[start..start + n])
            .zip(out.iter_mut())
        {
            *dv = if *hv > 0.0 { *dv } else { 0.0 };
            *o += *dv;
        }
    }
}

/// `out = Σ_r d[r, start..start+out.len()]` over the rows of a matrix with row stride `ld`.
pub(crate) fn col_sum(out: &mut [f32], d: &[f32], ld: usize, start: usize) {
    out.fill(0.0);
    let n = out.len();
    for row in d.chunks_exact(ld) {
        for (o, v) in out.iter_mut().zip(&row[start..start + n]) {
            *o += v;
        }
    }
}

/// Forward of layers 2 and 3 of one network for a batch of `b` rows.
///
/// `h1` is this network's (post-ReLU) first-layer activations, `h2` receives `[b, hidden]`
/// post-ReLU activations and `z3` the `[b, 3]` outputs (logits or Q-values).
pub(crate) fn forward_tail(
    params: &[f32],
    net: &NetOffsets,
    hidden: usize,
    h1: Mat<'_>,
    h2: &mut [f32],
    z3: &mut [f32],
    par: Parallelism,
) {
    let b = z3.len() / A;
    let h = hidden;
    let w2 = Mat::rows(&params[net.w2..net.w2 + h * h], h, h).t();
    matmul(MatMut::rows(h2, b, h), h1, w2, false, par);
    bias_relu(h2, h, 0, &params[net.b2..net.b2 + h]);
    let w3 = Mat::rows(&params[net.w3..net.w3 + A * h], A, h).t();
    matmul(MatMut::rows(z3, b, A), Mat::rows(h2, b, h), w3, false, par);
    bias_add(z3, &params[net.b3..net.b3 + A]);
}

/// Buffers of one network's backward pass.
#[derive(Debug)]
pub(crate) struct TailBackward<'a> {
    /// This network's first-layer activations (a column block of the fused matrix).
    pub h1: Mat<'a>,
    /// Its second-layer activations `[b, hidden]`.
    pub h2: &'a [f32],
    /// Gradient of the loss with respect to its outputs `[b, 3]`.
    pub dz3: &'a [f32],
    /// Scratch `[b, hidden]` for the layer-2 gradient.
    pub dh2: &'a mut [f32],
    /// The fused first-layer gradient buffer `[b, ld]`; this network writes its block.
    pub dh1: &'a mut [f32],
    /// Row stride of `dh1` (3·hidden).
    pub ld: usize,
    /// First column of this network's block in `dh1`.
    pub block: usize,
}

/// Backward of layers 3 and 2: writes the gradients of `W3, b3, W2, b2` into `grads` (same
/// offsets as `params`) and the ReLU-masked gradient w.r.t. the first-layer activations into
/// this network's block of `dh1`.
pub(crate) fn backward_tail(
    params: &[f32],
    grads: &mut [f32],
    net: &NetOffsets,
    hidden: usize,
    bw: TailBackward<'_>,
    par: Parallelism,
) {
    let h = hidden;
    let b = bw.dz3.len() / A;
    let dz3 = Mat::rows(bw.dz3, b, A);
    // dW3 = dz3ᵀ · h2, db3 = Σ_rows dz3
    matmul(
        MatMut::rows(&mut grads[net.w3..net.w3 + A * h], A, h),
        dz3.t(),
        Mat::rows(bw.h2, b, h),
        false,
        par,
    );
    col_sum(&mut grads[net.b3..net.b3 + A], bw.dz3, A, 0);
    // dh2 = dz3 · W3, masked by the ReLU
    let w3 = Mat::rows(&params[net.w3..net.w3 + A * h], A, h);
    matmul(MatMut::rows(bw.dh2, b, h), dz3, w3, false, par);
    relu_mask_col_sum(bw.dh2, bw.h2, h, 0, &mut grads[net.b2..net.b2 + h]);
    // dW2 = dh2ᵀ · h1
    let dh2 = Mat::rows(bw.dh2, b, h);
    matmul(
        MatMut::rows(&mut grads[net.w2..net.w2 + h * h], h, h),
        dh2.t(),
        bw.h1,
        false,
        par,
    );
    // dh1 = dh2 · W2 into this network's block (the caller masks it by the first ReLU)
    let w2 = Mat::rows(&params[net.w2..net.w2 + h * h], h, h);
    matmul(
        MatMut::strided(&mut bw.dh1[bw.block..], b, h, bw.ld, 1),
        dh2,
        w2,
        false,
        par,
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kernels() {
        let mut x = vec![-1.0, 2.0, 3.0, -4.0, 5.0, 6.0];
        bias_relu(&mut x, 3, 1, &[1.0, -10.0]);
        assert_eq!(x, vec![-1.0, 3.0, 0.0, -4.0, 6.0, 0.0]);
        let mut d = vec![1.0, 1.0, 2.0, 1.0, 3.0, 4.0];
        let mut db = vec![9.0; 2];
        relu_mask_col_sum(&mut d, &x, 3, 1, &mut db);
        assert_eq!(d, vec![1.0, 1.0, 0.0, 1.0, 3.0, 0.0]);
        assert_eq!(db, vec![4.0, 0.0]);
        let mut s = vec![9.0; 2];
        col_sum(&mut s, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0], 3, 1);
        assert_eq!(s, vec![7.0, 9.0]);
        let mut y = vec![1.0, 2.0, 3.0, 4.0];
        bias_add(&mut y, &[0.5, -0.5]);
        assert_eq!(y, vec![1.5, 1.5, 3.5, 3.5]);
    }
}
