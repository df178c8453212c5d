//! `InferencePolicy`: the forward-only policy an actor runs, imported from a weight blob.
//! No training state; batch 1; no allocation after construction (a new blob is loaded into
//! the same buffers).
//!
//! Layers 1 and 2 are stored input-major (transposed once at import) so each input value
//! scales one contiguous weight row (`h += x_i · W[i, :]`), which vectorises and lets the
//! ReLU zeros of layer 1 skip whole rows of layer 2.

use crate::blob::check_blob;
use crate::config::NUM_ACTIONS;
use crate::error::{BlobError, Error, LayoutId};
use crate::layout::{policy_id, policy_len};

const A: usize = NUM_ACTIONS;

/// A forward-only copy of the policy network.
#[derive(Clone, Debug)]
pub struct InferencePolicy {
    obs: usize,
    hidden: usize,
    id: LayoutId,
    version: u64,
    w1t: Vec<f32>,
    b1: Vec<f32>,
    w2t: Vec<f32>,
    b2: Vec<f32>,
    w3: Vec<f32>,
    b3: [f32; A],
    h1: Vec<f32>,
    h2: Vec<f32>,
}

fn read_f32s(bytes: &[u8], out: &mut [f32]) {
    for (o, c) in out.iter_mut().zip(bytes.chunks_exact(4)) {
        *o = f32::from_le_bytes([c[0], c[1], c[2], c[3]]);
    }
}

/// Reads an `[out, in]` matrix into `[in, out]` order.
fn read_transposed(bytes: &[u8], rows_out: usize, cols_in: usize, out: &mut [f32]) {
    for (k, c) in bytes.chunks_exact(4).enumerate() {
        let (o, i) = (k / cols_in, k % cols_in);
        out[i * rows_out + o] = f32::from_le_bytes([c[0], c[1], c[2], c[3]]);
    }
}

/// `h = b + Σ_i x_i · W[i, :]` with `W` input-major; skips zero inputs. `FMA` selects fused
/// multiply-add (only where the CPU has it: elsewhere `mul_add` is a slow library call).
#[inline(always)]
fn axpy_body<const FMA: bool>(x: &[f32], wt: &[f32], b: &[f32], h: &mut [f32]) {
    h.copy_from_slice(b);
    let n = h.len();
    for (xi, row) in x.iter().zip(wt.chunks_exact(n)) {
        if *xi != 0.0 {
            for (hv, w) in h.iter_mut().zip(row) {
                *hv = if FMA {
                    xi.mul_add(*w, *hv)
                } else {
                    *hv + xi * w
                };
            }
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,fma")]
fn axpy_avx512(x: &[f32], wt: &[f32], b: &[f32], h: &mut [f32]) {
    axpy_body::<true>(x, wt, b, h);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn axpy_avx2(x: &[f32], wt: &[f32], b: &[f32], h: &mut [f32]) {
    axpy_body::<true>(x, wt, b, h);
}

/// One dense layer at batch 1, compiled for the widest vector unit the CPU reports.
fn axpy_layer(x: &[f32], wt: &[f32], b: &[f32], h: &mut [f32]) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the CPU supports the features this function was compiled for.
            return unsafe { axpy_avx512(x, wt, b, h) };
        }
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: as above.
            return unsafe { axpy_avx2(x, wt, b, h) };
        }
    }
    axpy_body::<false>(x, wt, b, h);
}

impl InferencePolicy {
    /// A zero policy of this shape (uniform over the actions until a blob is loaded).
    pub fn new(obs: usize, hidden: usize) -> Self {
        Self {
            obs,
            hidden,
            id: policy_id(obs, hidden),
            version: 0,
            w1t: vec![0.0; obs * hidden],
            b1: vec![0.0; hidden],
            w2t: vec![0.0; hidden * hidden],
            b2: vec![0.0; hidden],
            w3: vec![0.0; A * hidden],
            b3: [0.0; A],
            h1: vec![0.0; hidden],
            h2: vec![0.0; hidden],
        }
    }

    /// A policy of this shape loaded from `blob`.
    pub fn from_blob(obs: usize, hidden: usize, blob: &[u8]) -> Result<Self, BlobError> {
        let mut p = Self::new(obs, hidden);
        p.load_blob(blob)?;
        Ok(p)
    }

    /// Replaces the weights with those of `blob` (refused, and the old weights kept, if its
    /// layout hash or length does not match). Returns the blob's version.
    pub fn load_blob(&mut self, blob: &[u8]) -> Result<u64, BlobError> {
        let (header, payload) = check_blob(blob, &self.id, policy_len(self.obs, self.hidden))?;
        self.load_payload(payload);
        self.version = header.version;
        Ok(header.version)
    }

    /// Reads one network's parameters (`policy_len` little-endian `f32`, blob order).
    pub(crate) fn load_payload(&mut self, payload: &[u8]) {
        let (d, h) = (self.obs, self.hidden);
        let mut at = 0;
        let mut take = |n: usize| {
            let s = &payload[at * 4..(at + n) * 4];
            at += n;
            s
        };
        read_transposed(take(h * d), h, d, &mut self.w1t);
        read_f32s(take(h), &mut self.b1);
        read_transposed(take(h * h), h, h, &mut self.w2t);
        read_f32s(take(h), &mut self.b2);
        read_f32s(take(A * h), &mut self.w3);
        read_f32s(take(A), &mut self.b3);
    }

    /// Version of the loaded blob (0 before any).
    pub fn version(&self) -> u64 {
        self.version
    }

    /// Layout this policy accepts.
    pub fn layout(&self) -> &LayoutId {
        &self.id
    }

    /// The network's three raw outputs (logits for a policy, Q-values for a critic).
    pub(crate) fn outputs(&mut self, obs: &[f32]) -> Result<[f32; A], Error> {
        if obs.len() != self.obs {
            return Err(Error::Config(format!(
                "observation of length {}, policy takes {}",
                obs.len(),
                self.obs
            )));
        }
        axpy_layer(obs, &self.w1t, &self.b1, &mut self.h1);
        self.h1.iter_mut().for_each(|v| *v = v.max(0.0));
        axpy_layer(&self.h1, &self.w2t, &self.b2, &mut self.h2);
        self.h2.iter_mut().for_each(|v| *v = v.max(0.0));
        let mut z = self.b3;
        for (zj, row) in z.iter_mut().zip(self.w3.chunks_exact(self.hidden)) {
            *zj += row.iter().zip(&self.h2).map(|(w, x)| w * x).sum::<f32>();
        }
        Ok(z)
    }

    /// Action probabilities for one observation.
    pub fn probs(&mut self, obs: &[f32]) -> Result<[f32; A], Error> {
        let z = self.outputs(obs)?;
        let mx = z[0].max(z[1]).max(z[2]);
        let e = [(z[0] - mx).exp(), (z[1] - mx).exp(), (z[2] - mx).exp()];
        let s = e[0] + e[1] + e[2];
        Ok([e[0] / s, e[1] / s, e[2] / s])
    }

    /// The most probable action.
    pub fn greedy(&mut self, obs: &[f32]) -> Result<usize, Error> {
        let p = self.probs(obs)?;
        Ok(if p[0] >= p[1] && p[0] >= p[2] {
            0
        } else if p[1] >= p[2] {
            1
        } else {
            2
        })
    }

    /// An action drawn from the policy with a uniform number `u` in `[0, 1)`.
    pub fn sample(&mut self, obs: &[f32], u: f32) -> Result<usize, Error> {
        let p = self.probs(obs)?;
        Ok(if u < p[0] {
            0
        } else if u < p[0] + p[1] {
            1
        } else {
            2
        })
    }
}
