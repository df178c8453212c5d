//! Adam (Kingma & Ba) as one fused pass over the flat parameter vector: the per-shard
//! gradients are summed, the moments updated and the parameters stepped in a single sweep.
//!
//! The update is the one candle's `AdamW` applies with weight decay 0 (and PyTorch's `Adam`):
//! `m ← β₁m + (1−β₁)g`, `v ← β₂v + (1−β₂)g²`, `θ ← θ − lr · m̂ / (√v̂ + ε)` with the bias
//! corrections `m̂ = m / (1−β₁ᵗ)`, `v̂ = v / (1−β₂ᵗ)`.

use serde::{Deserialize, Serialize};

/// Adam hyperparameters (paper: lr 1e-3; β and ε PyTorch's defaults; no weight decay).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields, rename_all = "kebab-case")]
pub struct AdamConfig {
    /// learning rate
    pub lr: f32,
    /// first-moment decay β₁
    pub beta1: f32,
    /// second-moment decay β₂
    pub beta2: f32,
    /// ε added to √v̂
    pub eps: f32,
}

impl Default for AdamConfig {
    fn default() -> Self {
        Self {
            lr: 1e-3,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
        }
    }
}

/// Most gradient shards one step can sum (the trainer uses one per thread).
pub(crate) const MAX_SHARDS: usize = 16;
const CHUNK: usize = 1024;

/// Moment estimates and step count.
#[derive(Clone, Debug)]
pub(crate) struct Adam {
    pub(crate) cfg: AdamConfig,
    pub(crate) m: Vec<f32>,
    pub(crate) v: Vec<f32>,
    pub(crate) t: u64,
}

impl Adam {
    pub(crate) fn new(cfg: AdamConfig, len: usize) -> Self {
        Self {
            cfg,
            m: vec![0.0; len],
            v: vec![0.0; len],
            t: 0,
        }
    }

    /// One step on `params` with gradient `Σ grads[s]` (all slices as long as `params`).
    pub(crate) fn step(&mut self, params: &mut [f32], grads: &[&[f32]]) {
        debug_assert!(grads.iter().all(|g| g.len() == params.len()));
        self.t += 1;
        let AdamConfig {
            lr,
            beta1,
            beta2,
            eps,
        } = self.cfg;
        let t = self.t.min(i32::MAX as u64) as i32;
        let scale_m = (1.0 / (1.0 - f64::from(beta1).powi(t))) as f32;
        let scale_v = (1.0 / (1.0 - f64::from(beta2).powi(t))) as f32;
        let mut g = [0.0f32; CHUNK];
        let mut start = 0;
        while start < params.len() {
            let end = (start + CHUNK).min(params.len());
            let g = &mut g[..end - start];
            match grads.split_first() {
                Some((first, rest)) => {
                    g.copy_from_slice(&first[start..end]);
                    for other in rest {
                        for (a, b) in g.iter_mut().zip(&other[start..end]) {
                            *a += b;
                        }
                    }
                }
                None => g.fill(0.0),
            }
            for (((p, m), v), &gi) in params[start..end]
                .iter_mut()
                .zip(&mut self.m[start..end])
                .zip(&mut self.v[start..end])
                .zip(g.iter())
            {
                *m = beta1 * *m + (1.0 - beta1) * gi;
                *v = beta2 * *v + (1.0 - beta2) * gi * gi;
                let m_hat = *m * scale_m;
                let v_hat = *v * scale_v;
                *p -= lr * m_hat / (v_hat.sqrt() + eps);
            }
            start = end;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use candle_core::{Device, Tensor, Var};
    use candle_nn::{AdamW, Optimizer, ParamsAdamW};

    #[test]
    fn matches_candle_adamw_without_weight_decay() {
        let n = 3000; // spans several chunks
        let init: Vec<f32> = (0..n).map(|i| ((i as f32) * 0.013).sin()).collect();
        let mut ours = init.clone();
        let mut adam = Adam::new(AdamConfig::default(), n);
        let var = Var::from_vec(init, n, &Device::Cpu).unwrap();
        let mut opt = AdamW::new(
            vec![var.clone()],
            ParamsAdamW {
                weight_decay: 0.0,
                ..ParamsAdamW::default()
            },
        )
        .unwrap();
        for step in 0..5 {
            let g0: Vec<f32> = (0..n)
                .map(|i| ((i * (step + 3)) as f32 * 0.007).cos())
                .collect();
            let g1: Vec<f32> = (0..n)
                .map(|i| ((i + step) as f32 * 0.011).sin() * 0.5)
                .collect();
            adam.step(&mut ours, &[&g0, &g1]);
            // candle: loss = Σ θ·(g0+g1) has gradient g0+g1
            let gsum: Vec<f32> = g0.iter().zip(&g1).map(|(a, b)| a + b).collect();
            let gt = Tensor::from_vec(gsum, n, &Device::Cpu).unwrap();
            let loss = (var.as_tensor() * &gt).unwrap().sum_all().unwrap();
            opt.backward_step(&loss).unwrap();
        }
        let theirs = var.as_tensor().to_vec1::<f32>().unwrap();
        for (a, b) in ours.iter().zip(&theirs) {
            assert!((a - b).abs() <= 1e-6, "{a} vs {b}");
        }
    }
}
