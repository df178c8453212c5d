//! Per-pixel running mean and variance of forward-phase BEV states, and the input
//! normalisation of the RND reference implementation: `clip((x − mean) / std, −5, 5)`.
//!
//! Statistics accumulate in `f64` (Chan et al.'s parallel merge, which for a single state is
//! Welford's update). What the networks see is derived from the `f32` snapshot of the
//! statistics only, so a network rebuilt from an exported blob (which carries that `f32`
//! snapshot) normalises bit for bit like the original.
//!
//! Derived with the normalisation: the *base image* — per pixel the more frequent of a mask's
//! two values, 0 or 255 (by the mean) — and its normalised values. The networks' first layer
//! only sees where a state differs from it (`rnd::sparse`); a generation number changes with
//! every change of the derived values, so cached products of the base image know when they
//! are stale.

/// Clip range of the normalised input.
pub(crate) const CLIP: f32 = 5.0;
/// Added to the variance before the square root, so constant pixels do not divide by zero.
pub(crate) const VAR_EPS: f32 = 1e-8;

/// Running per-pixel statistics and the derived normalisation.
#[derive(Clone, Debug)]
pub(crate) struct Normaliser {
    count: f64,
    mean: Vec<f64>,
    m2: Vec<f64>,
    mean32: Vec<f32>,
    var32: Vec<f32>,
    inv_std32: Vec<f32>,
    /// per pixel 255 where the mean is at least 127.5, else 0
    base: Vec<u8>,
    /// the base image normalised
    base_xn: Vec<f32>,
    /// changes whenever the derived values do (a clone keeps it: same values)
    generation: u64,
}

impl Normaliser {
    /// Statistics for `len` pixels, starting at mean 0 and variance 1 (the identity up to the
    /// clip) until the first state arrives.
    pub(crate) fn new(len: usize) -> Self {
        let mut n = Self {
            count: 0.0,
            mean: vec![0.0; len],
            m2: vec![0.0; len],
            mean32: vec![0.0; len],
            var32: vec![1.0; len],
            inv_std32: vec![0.0; len],
            base: vec![0; len],
            base_xn: vec![0.0; len],
            generation: 0,
        };
        n.derive();
        n
    }

    /// How many states the statistics were computed from.
    pub(crate) fn count(&self) -> f64 {
        self.count
    }

    /// Merges one state into the statistics (Welford).
    pub(crate) fn update(&mut self, x: &[u8]) {
        debug_assert_eq!(x.len(), self.mean.len());
        self.count += 1.0;
        let inv = 1.0 / self.count;
        for (((&xi, m), m2), (m32, v32)) in x
            .iter()
            .zip(self.mean.iter_mut())
            .zip(self.m2.iter_mut())
            .zip(self.mean32.iter_mut().zip(self.var32.iter_mut()))
        {
            let xi = f64::from(xi);
            let delta = xi - *m;
            *m += delta * inv;
            *m2 += delta * (xi - *m);
            *m32 = *m as f32;
            *v32 = (*m2 * inv) as f32;
        }
        self.derive();
    }

    /// Normalises one state into `out` (same length): the dense input the sparse loading
    /// stands for (tests compare against it).
    #[cfg(test)]
    pub(crate) fn normalise(&self, x: &[u8], out: &mut [f32]) {
        debug_assert_eq!(x.len(), out.len());
        for (((o, &xi), &m), &s) in out.iter_mut().zip(x).zip(&self.mean32).zip(&self.inv_std32) {
            *o = value(xi, m, s);
        }
    }

    /// Normalised value of pixel `p` holding `x`.
    #[inline]
    pub(crate) fn normalise_at(&self, p: usize, x: u8) -> f32 {
        value(x, self.mean32[p], self.inv_std32[p])
    }

    /// The base image (per pixel 0 or 255, whichever the mean is nearer).
    pub(crate) fn base(&self) -> &[u8] {
        &self.base
    }

    /// The base image normalised.
    pub(crate) fn base_normalised(&self) -> &[f32] {
        &self.base_xn
    }

    /// Changes whenever the normalisation does; equal generations normalise identically.
    pub(crate) fn generation(&self) -> u64 {
        self.generation
    }

    /// The `f32` snapshot `(mean, var)` that normalisation is derived from.
    pub(crate) fn snapshot(&self) -> (&[f32], &[f32]) {
        (&self.mean32, &self.var32)
    }

    /// Running `f64` statistics `(count, mean, variance)` for checkpoints.
    pub(crate) fn stats64(&self) -> (f64, Vec<f64>, Vec<f64>) {
        let var = if self.count > 0.0 {
            let inv = 1.0 / self.count;
            self.m2.iter().map(|m2| m2 * inv).collect()
        } else {
            vec![1.0; self.m2.len()]
        };
        (self.count, self.mean.clone(), var)
    }

    /// Rebuilds from `f64` statistics (checkpoint load). Lengths are checked by the caller.
    pub(crate) fn from_stats64(count: f64, mean: &[f64], var: &[f64]) -> Self {
        let mut n = Self::new(mean.len());
        n.count = count;
        n.mean.copy_from_slice(mean);
        for i in 0..mean.len() {
            n.m2[i] = var[i] * count;
            n.mean32[i] = mean[i] as f32;
            n.var32[i] = var[i] as f32;
        }
        n.derive();
        n
    }

    /// Rebuilds from the `f32` snapshot (blob import): normalisation is then bit-identical to
    /// the exporter's; the running statistics continue from the rounded values.
    pub(crate) fn from_snapshot(count: f64, mean: &[f32], var: &[f32]) -> Self {
        let mut n = Self::new(mean.len());
        n.count = count;
        n.mean32.copy_from_slice(mean);
        n.var32.copy_from_slice(var);
        for (((m, m2), &m32), &v32) in n.mean.iter_mut().zip(n.m2.iter_mut()).zip(mean).zip(var) {
            *m = f64::from(m32);
            *m2 = f64::from(v32) * count;
        }
        n.derive();
        n
    }

    fn derive(&mut self) {
        for (s, v) in self.inv_std32.iter_mut().zip(&self.var32) {
            *s = 1.0 / (v + VAR_EPS).sqrt();
        }
        for (((b, bx), &m), &s) in self
            .base
            .iter_mut()
            .zip(self.base_xn.iter_mut())
            .zip(&self.mean32)
            .zip(&self.inv_std32)
        {
            *b = if m >= 127.5 { 255 } else { 0 };
            *bx = value(*b, m, s);
        }
        self.generation = crate::rnd::sparse::next_generation();
    }
}

#[inline(always)]
fn value(x: u8, mean: f32, inv_std: f32) -> f32 {
    ((f32::from(x) - mean) * inv_std).clamp(-CLIP, CLIP)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn welford_matches_two_pass_statistics() {
        let states: Vec<Vec<u8>> = (0..50u32)
            .map(|i| (0..6u32).map(|p| ((i * 37 + p * 11) % 256) as u8).collect())
            .collect();
        let mut n = Normaliser::new(6);
        for s in &states {
            n.update(s);
        }
        let (count, mean, var) = n.stats64();
        assert_eq!(count, 50.0);
        for p in 0..6 {
            let xs: Vec<f64> = states.iter().map(|s| f64::from(s[p])).collect();
            let m = xs.iter().sum::<f64>() / 50.0;
            let v = xs.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / 50.0;
            assert!((mean[p] - m).abs() < 1e-9);
            assert!((var[p] - v).abs() < 1e-6 * v.max(1.0));
        }
    }

    #[test]
    fn normalises_and_clips() {
        let mut n = Normaliser::new(2);
        n.update(&[0, 0]);
        n.update(&[0, 255]);
        // pixel 0 constant 0: a 255 there clips to +5; pixel 1 mean 127.5, std 127.5
        let mut out = [0.0; 2];
        n.normalise(&[255, 255], &mut out);
        assert_eq!(out[0], CLIP);
        assert!((out[1] - 1.0).abs() < 1e-5);
        n.normalise(&[0, 0], &mut out);
        assert_eq!(out[0], 0.0);
        assert!((out[1] + 1.0).abs() < 1e-5);
    }

    #[test]
    fn snapshot_round_trip_normalises_identically() {
        let mut n = Normaliser::new(4);
        for i in 0..9u8 {
            n.update(&[i, 3 * i, 255 - i, 7]);
        }
        let (m, v) = n.snapshot();
        let back = Normaliser::from_snapshot(n.count(), m, v);
        let x = [5, 200, 100, 9];
        let (mut a, mut b) = ([0.0; 4], [0.0; 4]);
        n.normalise(&x, &mut a);
        back.normalise(&x, &mut b);
        assert_eq!(a.map(f32::to_bits), b.map(f32::to_bits));
        let (c, mean, var) = n.stats64();
        let back64 = Normaliser::from_stats64(c, &mean, &var);
        back64.normalise(&x, &mut b);
        assert_eq!(a.map(f32::to_bits), b.map(f32::to_bits));
    }
}
