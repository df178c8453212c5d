//! Adam (Kingma & Ba) as one fused pass over flat parameter vectors, shared by the RND
//! predictor here and the SAC networks of the `learner` crate (which folds the Polyak update
//! of its target critics into the same pass).
//!
//! The update is PyTorch's `Adam` (and candle's `AdamW` with weight decay 0):
//! `m ← β₁m + (1−β₁)g`, `v ← β₂v + (1−β₂)g²`, `θ ← θ − (lr/(1−β₁ᵗ)) · m / (√v/√(1−β₂ᵗ) + ε)`.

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
pub const MAX_SHARDS: usize = 16;
const CHUNK: usize = 1024;

/// Moment estimates and step count.
#[derive(Clone, Debug)]
pub struct Adam {
    /// Hyperparameters.
    pub cfg: AdamConfig,
    /// First moments, one per parameter.
    pub m: Vec<f32>,
    /// Second moments, one per parameter.
    pub v: Vec<f32>,
    /// Steps taken (for the bias corrections).
    pub t: u64,
}

impl Adam {
    /// Zero moments for `len` parameters.
    pub fn new(cfg: AdamConfig, len: usize) -> Self {
        Self {
            cfg,
            m: vec![0.0; len],
            v: vec![0.0; len],
            t: 0,
        }
    }

    /// One step on `params` with gradient `Σ grads[s]` (all slices as long as `params`).
    pub fn step(&mut self, params: &mut [f32], grads: &[&[f32]]) {
        debug_assert!(grads.iter().all(|g| g.len() == params.len()));
        self.t += 1;
        let AdamConfig {
            lr,
            beta1,
            beta2,
            eps,
        } = self.cfg;
        let coef = AdamCoef::new(lr, beta1, beta2, eps, 0.0, self.t);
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
            let slices = Slices {
                p: &mut params[start..end],
                g,
                m: &mut self.m[start..end],
                v: &mut self.v[start..end],
                tgt: None,
            };
            adam_step(slices, &coef);
            start = end;
        }
    }
}

/// Scalars of one Adam step.
#[derive(Clone, Copy, Debug)]
pub struct AdamCoef {
    beta1: f32,
    beta2: f32,
    one_m_beta1: f32,
    one_m_beta2: f32,
    step_size: f32,
    inv_bc2_sqrt: f32,
    eps: f32,
    tau: f32,
}

impl AdamCoef {
    /// Coefficients of step `t` (1-based), as `torch.optim.Adam` computes them.
    pub fn new(lr: f32, beta1: f32, beta2: f32, eps: f32, tau: f32, t: u64) -> Self {
        let ti = i32::try_from(t).unwrap_or(i32::MAX);
        let bc1 = 1.0 - f64::from(beta1).powi(ti);
        let bc2 = 1.0 - f64::from(beta2).powi(ti);
        Self {
            beta1,
            beta2,
            one_m_beta1: 1.0 - beta1,
            one_m_beta2: 1.0 - beta2,
            step_size: (f64::from(lr) / bc1) as f32,
            inv_bc2_sqrt: (1.0 / bc2.sqrt()) as f32,
            eps,
            tau,
        }
    }
}

/// One contiguous stretch of the online parameters, optionally mirrored by a target range.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Segment {
    pub start: usize,
    pub len: usize,
    /// Start of the target range (relative to the target slice) this stretch is blended into.
    pub target: Option<usize>,
}

/// The equal-length slices one Adam step works on: parameters, gradient, both moments and
/// an optional target range blended towards the new parameters.
#[derive(Debug)]
pub struct Slices<'a> {
    pub p: &'a mut [f32],
    pub g: &'a [f32],
    pub m: &'a mut [f32],
    pub v: &'a mut [f32],
    pub tgt: Option<&'a mut [f32]>,
}

impl<'a> Slices<'a> {
    /// The first `mid` elements of every slice, and the rest.
    fn split_at(self, mid: usize) -> (Slices<'a>, Slices<'a>) {
        let (p0, p1) = self.p.split_at_mut(mid);
        let (g0, g1) = self.g.split_at(mid);
        let (m0, m1) = self.m.split_at_mut(mid);
        let (v0, v1) = self.v.split_at_mut(mid);
        let (t0, t1) = match self.tgt {
            Some(t) => {
                let (a, b) = t.split_at_mut(mid);
                (Some(a), Some(b))
            }
            None => (None, None),
        };
        (
            Slices {
                p: p0,
                g: g0,
                m: m0,
                v: v0,
                tgt: t0,
            },
            Slices {
                p: p1,
                g: g1,
                m: m1,
                v: v1,
                tgt: t1,
            },
        )
    }
}

/// One Adam step over `s` (blending `s.tgt` towards the new `s.p` with `tau`), compiled for
/// the widest vector unit the CPU reports.
pub fn adam_step(s: Slices<'_>, c: &AdamCoef) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU supports the feature this function was compiled for.
            return unsafe { kernel_avx512(s, c) };
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: as above.
            return unsafe { kernel_avx2(s, c) };
        }
    }
    kernel_body(s, c);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn kernel_avx512(s: Slices<'_>, c: &AdamCoef) {
    kernel_body(s, c);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn kernel_avx2(s: Slices<'_>, c: &AdamCoef) {
    kernel_body(s, c);
}

/// The kernel body; zipped iterators so it vectorises (no fused multiply-add, so every
/// variant rounds identically and results do not depend on the CPU).
#[inline(always)]
fn kernel_body(s: Slices<'_>, c: &AdamCoef) {
    let Slices { p, g, m, v, tgt } = s;
    for (((p, g), m), v) in p.iter_mut().zip(g).zip(m.iter_mut()).zip(v.iter_mut()) {
        *m = c.beta1 * *m + c.one_m_beta1 * g;
        *v = c.beta2 * *v + c.one_m_beta2 * g * g;
        let denom = v.sqrt() * c.inv_bc2_sqrt + c.eps;
        *p -= c.step_size * *m / denom;
    }
    if let Some(t) = tgt {
        // Blend while `p` is still hot in cache.
        for (t, p) in t.iter_mut().zip(p.iter()) {
            *t += c.tau * (*p - *t);
        }
    }
}

/// Splits the work in halves with `rayon::join` (stack jobs, no allocation) down to `chunk`.
fn split(s: Slices<'_>, c: &AdamCoef, parts: usize) {
    if parts <= 1 || s.p.len() < 16_384 {
        adam_step(s, c);
        return;
    }
    let mid = s.p.len() / 2;
    let (a, b) = s.split_at(mid);
    let half = parts / 2;
    rayon::join(|| split(a, c, half), || split(b, c, parts - half));
}

/// Applies one Adam step to `params` (the online vector) from `grads`, and blends every
/// segment that has a target into `target` with coefficient `tau`.
#[allow(clippy::too_many_arguments)]
pub fn adam_polyak(
    params: &mut [f32],
    target: &mut [f32],
    grads: &[f32],
    m: &mut [f32],
    v: &mut [f32],
    segments: &[Segment],
    coef: &AdamCoef,
    threads: usize,
) {
    for s in segments {
        let r = s.start..s.start + s.len;
        let tgt = s.target.map(|t| &mut target[t..t + s.len]);
        let slices = Slices {
            p: &mut params[r.clone()],
            g: &grads[r.clone()],
            m: &mut m[r.clone()],
            v: &mut v[r],
            tgt,
        };
        split(slices, coef, threads);
    }
}

/// Adam on one scalar (the log-temperature).
pub fn adam_scalar(p: &mut f32, g: f32, m: &mut f32, v: &mut f32, c: &AdamCoef) {
    let slices = Slices {
        p: std::slice::from_mut(p),
        g: &[g],
        m: std::slice::from_mut(m),
        v: std::slice::from_mut(v),
        tgt: None,
    };
    adam_step(slices, c);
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

#[cfg(test)]
mod polyak_tests {
    use super::*;

    #[test]
    fn matches_reference_adam_and_polyak() {
        let n = 40_000;
        let mut p: Vec<f32> = (0..n).map(|i| (i as f32 * 0.001).sin()).collect();
        let g: Vec<f32> = (0..n).map(|i| (i as f32 * 0.0007).cos()).collect();
        let mut tgt = vec![0.5f32; n];
        let (mut m, mut v) = (vec![0.0f32; n], vec![0.0f32; n]);
        let (mut pr, mut mr, mut vr, mut tr) = (p.clone(), m.clone(), v.clone(), tgt.clone());
        let segs = [
            Segment {
                start: 0,
                len: n / 2,
                target: Some(0),
            },
            Segment {
                start: n / 2,
                len: n / 2,
                target: None,
            },
        ];
        for t in 1..=3u64 {
            let c = AdamCoef::new(1e-3, 0.9, 0.999, 1e-8, 0.005, t);
            adam_polyak(&mut p, &mut tgt, &g, &mut m, &mut v, &segs, &c, 2);
            // Reference in f64, PyTorch's formula.
            let (b1, b2) = (0.9f64, 0.999f64);
            for i in 0..n {
                let gi = f64::from(g[i]);
                let mi = b1 * f64::from(mr[i]) + (1.0 - b1) * gi;
                let vi = b2 * f64::from(vr[i]) + (1.0 - b2) * gi * gi;
                let bc1 = 1.0 - b1.powi(t as i32);
                let bc2 = 1.0 - b2.powi(t as i32);
                let pi = f64::from(pr[i]) - 1e-3 / bc1 * mi / (vi.sqrt() / bc2.sqrt() + 1e-8);
                mr[i] = mi as f32;
                vr[i] = vi as f32;
                pr[i] = pi as f32;
                if i < n / 2 {
                    tr[i] = (f64::from(tr[i]) + 0.005 * (pi - f64::from(tr[i]))) as f32;
                }
            }
        }
        for i in 0..n {
            assert!((p[i] - pr[i]).abs() < 1e-6, "{i}: {} vs {}", p[i], pr[i]);
            assert!((tgt[i] - tr[i]).abs() < 1e-6);
        }
        assert!(tgt[n / 2..].iter().all(|&x| x == 0.5));
    }
}
