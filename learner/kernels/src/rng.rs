//! A tiny deterministic random number generator (SplitMix64) and the trait the crate draws from.
//!
//! Nothing in this crate uses global or thread-local randomness: every random choice (weight
//! initialisation, training batches, the next initial state) draws from an [`Rng64`] the caller
//! passes in, so the same seed gives the same result bit for bit.

/// A source of uniformly distributed 64-bit words.
///
/// Implemented by [`SplitMix64`] and by every `FnMut() -> u64` closure, so callers can plug in
/// their own generator (`&mut || my_rng.next_u64()`).
pub trait Rng64 {
    /// The next uniformly distributed 64-bit word.
    fn next_u64(&mut self) -> u64;

    /// A uniform index in `0..n` without modulo bias (Lemire's multiply-shift with rejection).
    /// Returns 0 when `n` is 0.
    fn below(&mut self, n: usize) -> usize {
        if n <= 1 {
            return 0;
        }
        let n = n as u64;
        let threshold = n.wrapping_neg() % n;
        loop {
            let product = u128::from(self.next_u64()) * u128::from(n);
            if (product as u64) >= threshold {
                return (product >> 64) as usize;
            }
        }
    }

    /// A uniform `f32` in `[0, 1)` built from the top 24 bits.
    fn next_f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
    }
}

impl<F: FnMut() -> u64> Rng64 for F {
    fn next_u64(&mut self) -> u64 {
        self()
    }
}

/// SplitMix64 (Steele, Lea, Flood 2014): one 64-bit word of state, passes BigCrush, and is the
/// generator Java's `SplittableRandom` and xoshiro's seeding use.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// A generator seeded with `seed`.
    #[inline]
    pub fn new(seed: u64) -> Self {
        Self { state: seed }
    }
}

impl Rng64 for SplitMix64 {
    #[inline]
    fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix_matches_reference_values() {
        // First outputs for seed 0 from the reference C implementation.
        let mut r = SplitMix64::new(0);
        assert_eq!(r.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(r.next_u64(), 0x6E78_9E6A_A1B9_65F4);
    }

    #[test]
    fn below_is_in_range_and_covers_all_values() {
        let mut r = SplitMix64::new(7);
        let mut seen = [0usize; 5];
        for _ in 0..5000 {
            seen[r.below(5)] += 1;
        }
        assert!(seen.iter().all(|&c| c > 800), "{seen:?}");
        assert_eq!(r.below(0), 0);
        assert_eq!(r.below(1), 0);
    }

    #[test]
    fn closures_are_generators() {
        let mut inner = SplitMix64::new(3);
        let mut expected = inner.clone();
        let mut f = || inner.next_u64();
        assert_eq!(Rng64::next_u64(&mut f), expected.next_u64());
    }

    #[test]
    fn next_f32_is_in_unit_interval() {
        let mut r = SplitMix64::new(11);
        for _ in 0..1000 {
            let x = r.next_f32();
            assert!((0.0..1.0).contains(&x));
        }
    }
}
