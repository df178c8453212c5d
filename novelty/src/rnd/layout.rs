//! Shapes of the paper's RND network, offsets of each layer in the flat parameter vector, the
//! layout hash that blobs and checkpoints carry, and PyTorch-style weight initialisation.
//!
//! Activations are NHWC. Weights are stored as `(patch × out)` row-major matrices whose patch
//! index runs `(kh, kw, c)`, so every convolution is `patches · W` with no reshuffling.

use crate::error::{Error, Result};
use kernels::rng::Rng64;

/// BEV side length in pixels (the network needs exactly 84 × 84).
pub const BEV_SIZE: usize = 84;
/// Length of the RND feature vector (the output of target and predictor).
pub const FEATURES: usize = 256;
/// Largest supported BEV channel count.
pub const MAX_CHANNELS: usize = 64;

pub(crate) const C1: usize = 32; // conv1 filters
pub(crate) const K1: usize = 8; // conv1 kernel side
pub(crate) const S1: usize = 4; // conv1 stride
pub(crate) const H1: usize = 20; // conv1 output side: (84 - 8) / 4 + 1
pub(crate) const P1: usize = H1 * H1; // conv1 output pixels per state
pub(crate) const C2: usize = 64; // conv2 filters
pub(crate) const K2: usize = 4; // conv2 kernel side = stride
pub(crate) const H2: usize = 5; // conv2 output side: (20 - 4) / 4 + 1
pub(crate) const P2: usize = H2 * H2;
pub(crate) const PATCH2: usize = K2 * K2 * C1; // 512
pub(crate) const C3: usize = 32; // conv3 filters
pub(crate) const K3: usize = 3; // conv3 kernel side, stride 1
pub(crate) const H3: usize = 3; // conv3 output side: 5 - 3 + 1
pub(crate) const P3: usize = H3 * H3;
pub(crate) const PATCH3: usize = K3 * K3 * C2; // 576
pub(crate) const FLAT: usize = P3 * C3; // 288
pub(crate) const HIDDEN: usize = 512;

/// The shape of one RND network for a given BEV channel count.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    channels: usize,
}

/// Offsets of each tensor in the flat parameter vector.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Offsets {
    pub(crate) w1: usize,
    pub(crate) b1: usize,
    pub(crate) w2: usize,
    pub(crate) b2: usize,
    pub(crate) w3: usize,
    pub(crate) b3: usize,
    pub(crate) w4: usize,
    pub(crate) b4: usize,
    pub(crate) w5: usize,
    pub(crate) b5: usize,
    pub(crate) total: usize,
}

/// Borrowed views of every tensor of one network.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Params<'a> {
    pub(crate) w1: &'a [f32],
    pub(crate) b1: &'a [f32],
    pub(crate) w2: &'a [f32],
    pub(crate) b2: &'a [f32],
    pub(crate) w3: &'a [f32],
    pub(crate) b3: &'a [f32],
    pub(crate) w4: &'a [f32],
    pub(crate) b4: &'a [f32],
    pub(crate) w5: &'a [f32],
    pub(crate) b5: &'a [f32],
}

/// Mutable views of every tensor of one network (used for gradients).
#[derive(Debug)]
pub(crate) struct ParamsMut<'a> {
    pub(crate) w1: &'a mut [f32],
    pub(crate) b1: &'a mut [f32],
    pub(crate) w2: &'a mut [f32],
    pub(crate) b2: &'a mut [f32],
    pub(crate) w3: &'a mut [f32],
    pub(crate) b3: &'a mut [f32],
    pub(crate) w4: &'a mut [f32],
    pub(crate) b4: &'a mut [f32],
    pub(crate) w5: &'a mut [f32],
    pub(crate) b5: &'a mut [f32],
}

impl Layout {
    /// The layout for BEVs with `channels` channels (1 ..= 64).
    pub fn new(channels: usize) -> Result<Self> {
        if channels == 0 || channels > MAX_CHANNELS {
            return Err(Error::Channels(channels));
        }
        Ok(Self { channels })
    }

    /// BEV channel count.
    pub fn channels(&self) -> usize {
        self.channels
    }

    /// Bytes of one BEV mask: `84 × 84 × channels`.
    pub fn bev_len(&self) -> usize {
        BEV_SIZE * BEV_SIZE * self.channels
    }

    /// Length of one conv1 patch: `8 × 8 × channels`.
    pub(crate) fn patch1(&self) -> usize {
        K1 * K1 * self.channels
    }

    /// `(name, rows, cols, fan_in)` of every tensor in storage order.
    pub(crate) fn tensors(&self) -> [(&'static str, usize, usize, usize); 10] {
        let p1 = self.patch1();
        [
            ("conv1.weight", p1, C1, p1),
            ("conv1.bias", 1, C1, p1),
            ("conv2.weight", PATCH2, C2, PATCH2),
            ("conv2.bias", 1, C2, PATCH2),
            ("conv3.weight", PATCH3, C3, PATCH3),
            ("conv3.bias", 1, C3, PATCH3),
            ("fc1.weight", FLAT, HIDDEN, FLAT),
            ("fc1.bias", 1, HIDDEN, FLAT),
            ("fc2.weight", HIDDEN, FEATURES, HIDDEN),
            ("fc2.bias", 1, FEATURES, HIDDEN),
        ]
    }

    pub(crate) fn offsets(&self) -> Offsets {
        let t = self.tensors();
        let mut at = [0usize; 11];
        for (i, (_, r, c, _)) in t.iter().enumerate() {
            at[i + 1] = at[i] + r * c;
        }
        Offsets {
            w1: at[0],
            b1: at[1],
            w2: at[2],
            b2: at[3],
            w3: at[4],
            b3: at[5],
            w4: at[6],
            b4: at[7],
            w5: at[8],
            b5: at[9],
            total: at[10],
        }
    }

    /// Number of `f32` parameters of one network.
    pub fn param_count(&self) -> usize {
        self.offsets().total
    }

    /// The human-readable shape description the layout hash is computed over.
    pub fn description(&self) -> String {
        let mut s = format!("rnd-v1;bev={BEV_SIZE}x{BEV_SIZE}x{};nhwc", self.channels);
        for (name, rows, cols, _) in self.tensors() {
            s.push_str(&format!(";{name}={rows}x{cols}"));
        }
        s.push_str(";relu;normaliser=mean,var;calibration=scale");
        s
    }

    /// FNV-1a (64-bit) over [`Layout::description`]: equal exactly when two networks have the
    /// same layer shapes, channel count and stored state.
    pub fn hash(&self) -> u64 {
        fnv1a64(self.description().as_bytes())
    }

    pub(crate) fn split<'a>(&self, p: &'a [f32]) -> Params<'a> {
        let o = self.offsets();
        Params {
            w1: &p[o.w1..o.b1],
            b1: &p[o.b1..o.w2],
            w2: &p[o.w2..o.b2],
            b2: &p[o.b2..o.w3],
            w3: &p[o.w3..o.b3],
            b3: &p[o.b3..o.w4],
            w4: &p[o.w4..o.b4],
            b4: &p[o.b4..o.w5],
            w5: &p[o.w5..o.b5],
            b5: &p[o.b5..o.total],
        }
    }

    pub(crate) fn split_mut<'a>(&self, p: &'a mut [f32]) -> ParamsMut<'a> {
        let o = self.offsets();
        let (w1, rest) = p.split_at_mut(o.b1 - o.w1);
        let (b1, rest) = rest.split_at_mut(o.w2 - o.b1);
        let (w2, rest) = rest.split_at_mut(o.b2 - o.w2);
        let (b2, rest) = rest.split_at_mut(o.w3 - o.b2);
        let (w3, rest) = rest.split_at_mut(o.b3 - o.w3);
        let (b3, rest) = rest.split_at_mut(o.w4 - o.b3);
        let (w4, rest) = rest.split_at_mut(o.b4 - o.w4);
        let (b4, rest) = rest.split_at_mut(o.w5 - o.b4);
        let (w5, rest) = rest.split_at_mut(o.b5 - o.w5);
        let (b5, _) = rest.split_at_mut(o.total - o.b5);
        ParamsMut {
            w1,
            b1,
            w2,
            b2,
            w3,
            b3,
            w4,
            b4,
            w5,
            b5,
        }
    }

    /// Fresh parameters with PyTorch's default initialisation for `Conv2d` and `Linear`
    /// (weights and biases uniform in `±1/√fan_in`), so raw novelty is on the scale the
    /// paper's PyTorch networks produced.
    pub(crate) fn init(&self, rng: &mut impl Rng64) -> Vec<f32> {
        let mut p = Vec::with_capacity(self.param_count());
        for (_, rows, cols, fan_in) in self.tensors() {
            let bound = 1.0 / (fan_in as f32).sqrt();
            for _ in 0..rows * cols {
                p.push((rng.next_f32() * 2.0 - 1.0) * bound);
            }
        }
        p
    }
}

/// 64-bit FNV-1a.
pub(crate) fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;
    use kernels::rng::SplitMix64;

    #[test]
    fn shapes_follow_the_paper_stack() {
        let l = Layout::new(1).unwrap();
        assert_eq!((BEV_SIZE - K1) / S1 + 1, H1);
        assert_eq!((H1 - K2) / K2 + 1, H2);
        assert_eq!(H2 - K3 + 1, H3);
        assert_eq!(FLAT, 288);
        let expected =
            64 * 32 + 32 + 512 * 64 + 64 + 576 * 32 + 32 + 288 * 512 + 512 + 512 * 256 + 256;
        assert_eq!(l.param_count(), expected);
        let l4 = Layout::new(4).unwrap();
        assert_eq!(l4.param_count(), expected + 3 * 64 * 32);
    }

    #[test]
    fn hash_separates_channel_counts() {
        let a = Layout::new(1).unwrap().hash();
        let b = Layout::new(4).unwrap().hash();
        assert_ne!(a, b);
        assert_eq!(a, Layout::new(1).unwrap().hash());
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
    }

    #[test]
    fn bad_channel_counts_are_errors() {
        assert!(matches!(Layout::new(0), Err(Error::Channels(0))));
        assert!(matches!(Layout::new(65), Err(Error::Channels(65))));
    }

    #[test]
    fn init_is_seeded_and_bounded() {
        let l = Layout::new(1).unwrap();
        let a = l.init(&mut SplitMix64::new(1));
        let b = l.init(&mut SplitMix64::new(1));
        let c = l.init(&mut SplitMix64::new(2));
        assert_eq!(a, b);
        assert_ne!(a, c);
        let p = l.split(&a);
        assert!(p.w1.iter().all(|w| w.abs() <= 1.0 / 8.0));
        assert!(p.w5.iter().all(|w| w.abs() <= 1.0 / 512f32.sqrt()));
    }
}
