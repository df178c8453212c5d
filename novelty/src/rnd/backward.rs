//! Backward pass of the predictor for the MSE loss `mean((ŷ − f)²)` over a shard of a batch,
//! written by hand: every weight gradient and every input gradient a `gemm` call with the
//! transposes as strides, but conv1's weight gradient: the base image's product plus the
//! differing values' ([`super::sparse`]). conv1's input gradient is never formed (nothing
//! needs it).

use super::im2col::conv3_patches_adjoint;
use super::layout::{
    C1, C2, C3, FEATURES, FLAT, HIDDEN, Layout, P1, P2, P3, PATCH2, PATCH3, Params,
};
use super::sparse::conv1_weight_grad;
use super::workspace::{Backward, Workspace};
use kernels::linalg::{Mat, matmul_into};

/// Writes into `ws.back.grads` the gradient of `Σ_shard (ŷ − f)² / (total · 256)` — this
/// shard's share of the batch-mean MSE over `total` states — after [`super::forward::forward`]
/// ran on the same `n` states as the predictor and `ws.yt` holds their targets.
///
/// Returns the shard's sum of squared errors (for the loss report). Does nothing and returns
/// 0 when the workspace was built without backward buffers.
pub(crate) fn backward(
    layout: &Layout,
    p: Params<'_>,
    ws: &mut Workspace,
    n: usize,
    total: usize,
) -> f64 {
    let Workspace {
        sparse,
        a1,
        a2,
        p3,
        a3,
        a4,
        y,
        yt,
        back,
        ..
    } = ws;
    let Some(Backward {
        g5,
        ga4,
        ga3,
        gp3,
        ga2,
        ga1,
        ga1_sum,
        grads,
    }) = back
    else {
        return 0.0;
    };
    let g = layout.split_mut(grads);
    let scale = 2.0 / (total * FEATURES) as f32;

    // d loss / d ŷ
    let mut sse = 0.0f64;
    for ((gi, yi), ti) in g5[..n * FEATURES].iter_mut().zip(&y[..]).zip(&yt[..]) {
        let d = yi - ti;
        sse += f64::from(d * d);
        *gi = scale * d;
    }

    // fc2: ŷ = a4 · W5 + b5
    matmul_into(
        g.w5,
        Mat::rows(a4, n, HIDDEN).t(),
        Mat::rows(g5, n, FEATURES),
        false,
    );
    col_sum(&g5[..n * FEATURES], g.b5);
    matmul_into(
        ga4,
        Mat::rows(g5, n, FEATURES),
        Mat::rows(p.w5, HIDDEN, FEATURES).t(),
        false,
    );
    relu_mask(&mut ga4[..n * HIDDEN], &a4[..n * HIDDEN]);

    // fc1: a4 = relu(a3 · W4 + b4)
    matmul_into(
        g.w4,
        Mat::rows(a3, n, FLAT).t(),
        Mat::rows(ga4, n, HIDDEN),
        false,
    );
    col_sum(&ga4[..n * HIDDEN], g.b4);
    matmul_into(
        ga3,
        Mat::rows(ga4, n, HIDDEN),
        Mat::rows(p.w4, FLAT, HIDDEN).t(),
        false,
    );
    relu_mask(&mut ga3[..n * FLAT], &a3[..n * FLAT]);

    // conv3: a3 = relu(P3 · W3 + b3), P3 = patches of a2
    let rows3 = n * P3;
    matmul_into(
        g.w3,
        Mat::rows(p3, rows3, PATCH3).t(),
        Mat::rows(ga3, rows3, C3),
        false,
    );
    col_sum(&ga3[..rows3 * C3], g.b3);
    matmul_into(
        gp3,
        Mat::rows(ga3, rows3, C3),
        Mat::rows(p.w3, PATCH3, C3).t(),
        false,
    );
    conv3_patches_adjoint(gp3, n, ga2);
    relu_mask(&mut ga2[..n * P2 * C2], &a2[..n * P2 * C2]);

    // conv2: a2 = relu(a1' · W2 + b2), a1' = a1 viewed as (n·25 × 512)
    let rows2 = n * P2;
    matmul_into(
        g.w2,
        Mat::rows(a1, rows2, PATCH2).t(),
        Mat::rows(ga2, rows2, C2),
        false,
    );
    col_sum(&ga2[..rows2 * C2], g.b2);
    matmul_into(
        ga1,
        Mat::rows(ga2, rows2, C2),
        Mat::rows(p.w2, PATCH2, C2).t(),
        false,
    );
    relu_mask(&mut ga1[..n * P1 * C1], &a1[..n * P1 * C1]);

    // conv1: a1 = relu(P1 · W1 + b1); only the weight gradient, over the values that differ
    // from the base image
    conv1_weight_grad(layout, sparse, n, ga1, ga1_sum, g.w1);
    col_sum(&ga1[..n * P1 * C1], g.b1);
    sse
}

fn relu_mask(g: &mut [f32], a: &[f32]) {
    for (gi, ai) in g.iter_mut().zip(a) {
        if *ai <= 0.0 {
            *gi = 0.0;
        }
    }
}

/// `out[j] = Σ_i m[i, j]` for a row-major matrix with `out.len()` columns.
fn col_sum(m: &[f32], out: &mut [f32]) {
    out.fill(0.0);
    for row in m.chunks_exact(out.len()) {
        for (o, v) in out.iter_mut().zip(row) {
            *o += v;
        }
    }
}
