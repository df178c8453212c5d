//! The hand-written forward and backward passes checked against candle's autograd on the same
//! weights and random inputs (candle's `conv2d` in NCHW, our NHWC layout mapped onto it with
//! permutes, so the reference shares no code with the hot path).

use candle_core::{DType, Device, Tensor, Var};

use super::backward::backward;
use super::forward::{Net, forward};
use super::layout::{C1, C2, C3, FEATURES, FLAT, K1, K2, K3, Layout, S1};
use super::sparse::next_generation;
use super::workspace::Workspace;
use crate::normaliser::Normaliser;
use kernels::rng::{Rng64, SplitMix64};

fn rel_err(ours: &[f32], theirs: &[f32]) -> f64 {
    let num: f64 = ours
        .iter()
        .zip(theirs)
        .map(|(a, b)| f64::from(a - b).powi(2))
        .sum();
    let den: f64 = theirs.iter().map(|b| f64::from(*b).powi(2)).sum();
    (num / den.max(1e-300)).sqrt()
}

/// `masks`: 0 / 255 values, 10 % set (the simulator's kind); otherwise any byte.
fn check(channels: usize, n: usize, seed: u64, masks: bool) {
    let layout = Layout::new(channels).unwrap();
    let len = layout.bev_len();
    let mut rng = SplitMix64::new(seed);
    let params = layout.init(&mut rng);
    let mut ws = Workspace::new(&layout, n, true);
    let mut byte = || {
        if masks {
            if rng.next_f32() < 0.1 { 255 } else { 0 }
        } else {
            (rng.next_u64() % 256) as u8
        }
    };
    let bevs: Vec<u8> = (0..(n + 4) * len).map(|_| byte()).collect();
    let mut norm = Normaliser::new(len);
    for s in bevs.chunks_exact(len) {
        norm.update(s);
    }
    let bevs = &bevs[..n * len];
    let mut xn = vec![0.0; n * len];
    for (x, o) in bevs.chunks_exact(len).zip(xn.chunks_exact_mut(len)) {
        norm.normalise(x, o);
    }
    let yt: Vec<f32> = (0..n * FEATURES)
        .map(|_| rng.next_f32() * 0.2 - 0.1)
        .collect();
    ws.sparse.begin(&layout, &norm);
    for s in bevs.chunks_exact(len) {
        ws.sparse.push(&norm, s);
    }
    ws.yt.copy_from_slice(&yt);
    let params_gen = next_generation();
    forward(
        &layout,
        layout.split(&params),
        params_gen,
        &mut ws,
        n,
        Net::Predictor,
    );
    backward(&layout, layout.split(&params), &mut ws, n, n);
    let ours_y = ws.y[..n * FEATURES].to_vec();
    let ours_g = ws.back.as_ref().unwrap().grads.clone();

    // candle reference
    let dev = Device::Cpu;
    let mut vars = Vec::new();
    let mut at = 0;
    for (_, rows, cols, _) in layout.tensors() {
        let t = Tensor::from_slice(&params[at..at + rows * cols], (rows, cols), &dev).unwrap();
        vars.push(Var::from_tensor(&t).unwrap());
        at += rows * cols;
    }
    let v = |i: usize| vars[i].as_tensor();
    let conv_w = |i: usize, k: usize, cin: usize, cout: usize| {
        v(i).reshape((k, k, cin, cout))
            .unwrap()
            .permute((3, 2, 0, 1))
            .unwrap()
            .contiguous()
            .unwrap()
    };
    let bias4 = |i: usize, c: usize| v(i).reshape((1, c, 1, 1)).unwrap();
    let x = Tensor::from_slice(&xn, (n, 84, 84, channels), &dev)
        .unwrap()
        .permute((0, 3, 1, 2))
        .unwrap()
        .contiguous()
        .unwrap();
    let h1 = x.conv2d(&conv_w(0, K1, channels, C1), 0, S1, 1, 1).unwrap();
    let h1 = h1.broadcast_add(&bias4(1, C1)).unwrap().relu().unwrap();
    let h2 = h1.conv2d(&conv_w(2, K2, C1, C2), 0, K2, 1, 1).unwrap();
    let h2 = h2.broadcast_add(&bias4(3, C2)).unwrap().relu().unwrap();
    let h3 = h2.conv2d(&conv_w(4, K3, C2, C3), 0, 1, 1, 1).unwrap();
    let h3 = h3.broadcast_add(&bias4(5, C3)).unwrap().relu().unwrap();
    let flat = h3
        .permute((0, 2, 3, 1))
        .unwrap()
        .contiguous()
        .unwrap()
        .reshape((n, FLAT))
        .unwrap();
    let h4 = flat
        .matmul(v(6))
        .unwrap()
        .broadcast_add(v(7))
        .unwrap()
        .relu()
        .unwrap();
    let y = h4.matmul(v(8)).unwrap().broadcast_add(v(9)).unwrap();
    let t = Tensor::from_slice(&yt, (n, FEATURES), &dev).unwrap();
    let loss = y.sub(&t).unwrap().sqr().unwrap().mean_all().unwrap();
    let grads = loss.backward().unwrap();

    let theirs_y = y.flatten_all().unwrap().to_vec1::<f32>().unwrap();
    let ey = rel_err(&ours_y, &theirs_y);
    assert!(ey < 1e-5, "forward output relative error {ey}");

    let mut at = 0;
    for (i, (name, rows, cols, _)) in layout.tensors().into_iter().enumerate() {
        let g = grads.get(vars[i].as_tensor()).unwrap();
        let g = g
            .to_dtype(DType::F32)
            .unwrap()
            .flatten_all()
            .unwrap()
            .to_vec1::<f32>()
            .unwrap();
        let e = rel_err(&ours_g[at..at + rows * cols], &g);
        assert!(
            e < 1e-4,
            "C={channels}: gradient of {name} has relative error {e}"
        );
        at += rows * cols;
    }
}

#[test]
fn gradients_match_candle_autograd_one_channel_any_bytes() {
    check(1, 3, 11, false);
}

#[test]
fn gradients_match_candle_autograd_four_channel_masks() {
    check(4, 2, 12, true);
}
