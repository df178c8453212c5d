//! Forward pass of one RND network (target or predictor) over a batch loaded into a
//! [`Workspace`]: conv1 (over the values that differ from the base image, [`super::sparse`])
//! → conv2 → conv3 → fc1 → fc2, every later layer one `gemm` call plus a fused bias(+ReLU)
//! pass.

use super::im2col::conv3_patches;
use super::layout::{
    C1, C2, C3, FEATURES, FLAT, HIDDEN, Layout, P1, P2, P3, PATCH2, PATCH3, Params,
};
use super::sparse::conv1_forward;
use super::workspace::Workspace;
use kernels::linalg::{Mat, matmul_into};

/// Which feature buffer of the workspace the forward pass writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Net {
    /// write `ws.yt` (target features)
    Target,
    /// write `ws.y` (predictor features), keeping the activations for the backward pass
    Predictor,
}

/// Runs one network (weights `p` of generation `weights_gen`) over the first `n` states
/// loaded into `ws.sparse`.
pub(crate) fn forward(
    layout: &Layout,
    p: Params<'_>,
    weights_gen: u64,
    ws: &mut Workspace,
    n: usize,
    net: Net,
) {
    debug_assert!(n <= ws.cap);
    let Workspace {
        sparse,
        a1,
        a2,
        p3,
        a3,
        a4,
        y,
        yt,
        ..
    } = ws;
    let which = match net {
        Net::Target => 0,
        Net::Predictor => 1,
    };
    conv1_forward(layout, sparse, which, p.w1, weights_gen, n, a1);
    bias_relu(&mut a1[..n * P1 * C1], p.b1);

    let rows2 = n * P2;
    matmul_into(
        a2,
        Mat::rows(a1, rows2, PATCH2),
        Mat::rows(p.w2, PATCH2, C2),
        false,
    );
    bias_relu(&mut a2[..rows2 * C2], p.b2);

    conv3_patches(a2, n, p3);
    let rows3 = n * P3;
    matmul_into(
        a3,
        Mat::rows(p3, rows3, PATCH3),
        Mat::rows(p.w3, PATCH3, C3),
        false,
    );
    bias_relu(&mut a3[..rows3 * C3], p.b3);

    matmul_into(
        a4,
        Mat::rows(a3, n, FLAT),
        Mat::rows(p.w4, FLAT, HIDDEN),
        false,
    );
    bias_relu(&mut a4[..n * HIDDEN], p.b4);

    let out = match net {
        Net::Target => yt,
        Net::Predictor => y,
    };
    matmul_into(
        out,
        Mat::rows(a4, n, HIDDEN),
        Mat::rows(p.w5, HIDDEN, FEATURES),
        false,
    );
    bias(&mut out[..n * FEATURES], p.b5);
}

/// Raw novelty `‖y − yt‖₂` of the first `n` states into `ws.err`.
pub(crate) fn novelty(ws: &mut Workspace, n: usize) {
    for ((e, y), t) in ws.err[..n]
        .iter_mut()
        .zip(ws.y.chunks_exact(FEATURES))
        .zip(ws.yt.chunks_exact(FEATURES))
    {
        let s: f32 = y.iter().zip(t).map(|(a, b)| (a - b) * (a - b)).sum();
        *e = s.sqrt();
    }
}

fn bias_relu(a: &mut [f32], b: &[f32]) {
    for row in a.chunks_exact_mut(b.len()) {
        for (v, bb) in row.iter_mut().zip(b) {
            *v = (*v + bb).max(0.0);
        }
    }
}

fn bias(a: &mut [f32], b: &[f32]) {
    for row in a.chunks_exact_mut(b.len()) {
        for (v, bb) in row.iter_mut().zip(b) {
            *v += bb;
        }
    }
}
