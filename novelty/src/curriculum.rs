//! Choosing the next initial state: the informative set `I_{k+1} = {i : λ₁ ≤ e_i ≤ λ₂}`
//! (paper, eq. 1) with a uniform draw from it, and a uniform sampler with the same interface
//! for the baselines and the "w/o Curr" ablation.
//!
//! Edge cases, decided here:
//! - An initial state whose reset buffer is empty (`e_i` unknown) is **included**: the paper
//!   starts from a given `I₁` = all initial states, and a state is only excluded once there
//!   is evidence against it.
//! - If no state falls in the band, the set is never empty: by default
//!   ([`EmptyBand::Nearest`]) it is the states whose `e_i` is **nearest to the band**
//!   (distance `λ₁ − e_i` below it, `e_i − λ₂` above it; ties within 1e-6 relative all
//!   kept); with [`EmptyBand::Familiar`] it is every state below the band, and only when
//!   none is below, the nearest above.

use crate::calibration::{Novelty, Units};
use crate::config::{CurriculumConfig, EmptyBand, SamplerKind};
use crate::error::{Error, Result};
use kernels::rng::Rng64;

/// A set of initial-state indices (what a curriculum publishes as `I_k`).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct InitialStateSet {
    members: Vec<usize>,
}

impl InitialStateSet {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// The members in increasing order.
    pub fn members(&self) -> &[usize] {
        &self.members
    }

    /// Whether `i` is a member.
    pub fn contains(&self, i: usize) -> bool {
        self.members.binary_search(&i).is_ok()
    }

    /// Number of members.
    pub fn len(&self) -> usize {
        self.members.len()
    }

    /// Whether the set has no members.
    pub fn is_empty(&self) -> bool {
        self.members.is_empty()
    }

    /// A uniform draw from the set.
    pub fn sample(&self, rng: &mut impl Rng64) -> Result<usize> {
        if self.members.is_empty() {
            return Err(Error::NoInitialStates);
        }
        Ok(self.members[rng.below(self.members.len())])
    }

    fn clear(&mut self) {
        self.members.clear();
    }

    fn push(&mut self, i: usize) {
        self.members.push(i);
    }
}

/// Chooses the set of initial states the next one is drawn from.
pub trait InitialStateSampler: std::fmt::Debug + Send + Sync {
    /// Fills `set` with the candidates given each initial state's `e_i` (`None` where its
    /// reset buffer is empty). Errors only when `e` is empty.
    fn select(&self, e: &[Option<Novelty>], set: &mut InitialStateSet) -> Result<()>;

    /// `select`, then a uniform draw from the set.
    fn next_initial_state(
        &self,
        e: &[Option<Novelty>],
        set: &mut InitialStateSet,
        rng: &mut dyn FnMut() -> u64,
    ) -> Result<usize> {
        self.select(e, set)?;
        set.sample(&mut || rng())
    }
}

/// The paper's informative-initial-state rule.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Informative {
    /// lower bound λ₁
    pub lambda1: f32,
    /// upper bound λ₂
    pub lambda2: f32,
    /// units `e_i` is compared in
    pub units: Units,
    /// what to draw from when no `e_i` lies in the band
    pub empty_band: EmptyBand,
}

impl Default for Informative {
    fn default() -> Self {
        let c = CurriculumConfig::default();
        Self {
            lambda1: c.lambda1,
            lambda2: c.lambda2,
            units: c.units,
            empty_band: c.empty_band,
        }
    }
}

impl Informative {
    fn distance(&self, e: f32) -> f32 {
        if e < self.lambda1 {
            self.lambda1 - e
        } else if e > self.lambda2 {
            e - self.lambda2
        } else {
            0.0
        }
    }
}

impl InitialStateSampler for Informative {
    fn select(&self, e: &[Option<Novelty>], set: &mut InitialStateSet) -> Result<()> {
        if e.is_empty() {
            return Err(Error::NoInitialStates);
        }
        set.clear();
        for (i, ei) in e.iter().enumerate() {
            match ei {
                None => set.push(i),
                Some(n) if self.distance(n.get(self.units)) == 0.0 => set.push(i),
                Some(_) => {}
            }
        }
        if set.is_empty() && self.empty_band == EmptyBand::Familiar {
            // Every buffer is non-empty and outside the band: every too-familiar state.
            for (i, ei) in e.iter().enumerate() {
                if ei.is_some_and(|n| n.get(self.units) < self.lambda1) {
                    set.push(i);
                }
            }
        }
        if set.is_empty() {
            // Every buffer is non-empty and outside the band: keep the nearest ones. A NaN
            // e_i (never produced by this crate) counts as infinitely far.
            let dist = |n: &Novelty| {
                let d = self.distance(n.get(self.units));
                if d.is_nan() { f32::INFINITY } else { d }
            };
            let best = e.iter().flatten().map(dist).fold(f32::INFINITY, f32::min);
            let tol = 1e-6 * best.abs().max(1e-30);
            for (i, ei) in e.iter().enumerate() {
                if let Some(n) = ei {
                    let d = dist(n);
                    if d <= best + tol || (best.is_infinite() && d.is_infinite()) {
                        set.push(i);
                    }
                }
            }
        }
        Ok(())
    }
}

/// Every initial state, always (baselines and the ablation).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Uniform;

impl InitialStateSampler for Uniform {
    fn select(&self, e: &[Option<Novelty>], set: &mut InitialStateSet) -> Result<()> {
        if e.is_empty() {
            return Err(Error::NoInitialStates);
        }
        set.clear();
        (0..e.len()).for_each(|i| set.push(i));
        Ok(())
    }
}

/// The next initial state out of `n`: with probability `uniform_mix` a uniform draw from all
/// of them, otherwise a uniform draw from the members of `set` below `n` (from all of them if
/// there is none). `uniform_mix = 0` is the paper's `i_{k+1} ~ Unif(I_{k+1})` exactly and
/// draws one word per call; a positive mix keeps every start in the training distribution
/// when the informative set is small (`curriculum.uniform-mix`, a documented deviation).
pub fn draw_initial_state<I: Copy + Into<usize>>(
    set: &[I],
    n: usize,
    uniform_mix: f32,
    rng: &mut impl Rng64,
) -> usize {
    if uniform_mix > 0.0 && rng.next_f32() < uniform_mix {
        return rng.below(n);
    }
    let valid = set.iter().filter(|&&i| i.into() < n).count();
    if valid == 0 {
        return rng.below(n);
    }
    let k = rng.below(valid);
    set.iter()
        .map(|&i| i.into())
        .filter(|&i| i < n)
        .nth(k)
        .unwrap_or(0)
}

/// The sampler a [`CurriculumConfig`] names.
pub fn sampler(cfg: &CurriculumConfig) -> Result<Box<dyn InitialStateSampler>> {
    cfg.validate()?;
    Ok(match cfg.sampler {
        SamplerKind::Informative => Box::new(Informative {
            lambda1: cfg.lambda1,
            lambda2: cfg.lambda2,
            units: cfg.units,
            empty_band: cfg.empty_band,
        }),
        SamplerKind::Uniform => Box::new(Uniform),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use kernels::rng::SplitMix64;

    fn n(c: f32) -> Option<Novelty> {
        Some(Novelty {
            raw: 10.0 * c,
            calibrated: c,
        })
    }

    #[test]
    fn band_selects_states_between_lambda1_and_lambda2_inclusive() {
        let s = Informative::default();
        let e = [n(0.5), n(1.0), n(1.3), n(1.7), n(1.71), n(3.0)];
        let mut set = InitialStateSet::new();
        s.select(&e, &mut set).unwrap();
        assert_eq!(set.members(), &[1, 2, 3]);
    }

    #[test]
    fn raw_units_compare_raw_values() {
        let s = Informative {
            lambda1: 10.0,
            lambda2: 17.0,
            units: Units::Raw,
            ..Informative::default()
        };
        let e = [n(0.5), n(1.2), n(2.0)];
        let mut set = InitialStateSet::new();
        s.select(&e, &mut set).unwrap();
        assert_eq!(set.members(), &[1]);
    }

    #[test]
    fn empty_buffers_are_included() {
        let s = Informative::default();
        let e = [n(0.1), None, n(5.0), None];
        let mut set = InitialStateSet::new();
        s.select(&e, &mut set).unwrap();
        assert_eq!(set.members(), &[1, 3]);
        let all_empty = [None, None, None];
        s.select(&all_empty, &mut set).unwrap();
        assert_eq!(set.members(), &[0, 1, 2]);
    }

    #[test]
    fn empty_band_falls_back_to_the_nearest_states() {
        let s = Informative::default();
        // distances: 0.9, 0.3, 0.3 (above), 2.0
        let e = [n(0.1), n(0.7), n(2.0), n(3.7)];
        let mut set = InitialStateSet::new();
        s.select(&e, &mut set).unwrap();
        assert_eq!(set.members(), &[1, 2]);
        // all equal (e.g. uncalibrated: every e_i is 0) -> all of them
        let e = [n(0.0), n(0.0), n(0.0)];
        s.select(&e, &mut set).unwrap();
        assert_eq!(set.members(), &[0, 1, 2]);
    }

    #[test]
    fn an_empty_band_can_fall_back_to_every_familiar_state() {
        let s = Informative {
            empty_band: EmptyBand::Familiar,
            ..Informative::default()
        };
        let mut set = InitialStateSet::new();
        // Below the band (0.1, 0.7, 0.65) and above it (2.0, 3.7): every familiar state, not
        // the one nearest to λ₁, and never the too novel one nearer to the band.
        let e = [n(0.1), n(0.7), n(2.0), n(3.7), n(0.65)];
        s.select(&e, &mut set).unwrap();
        assert_eq!(set.members(), &[0, 1, 4]);
        // None below: the nearest above, as under `Nearest`.
        let e = [n(2.0), n(3.7), n(1.9)];
        s.select(&e, &mut set).unwrap();
        assert_eq!(set.members(), &[2]);
        // Something in the band: the band, whatever the fallback.
        let e = [n(0.1), n(1.2), n(3.7)];
        s.select(&e, &mut set).unwrap();
        assert_eq!(set.members(), &[1]);
    }

    #[test]
    fn nothing_to_choose_from_is_an_error() {
        let mut set = InitialStateSet::new();
        assert!(matches!(
            Informative::default().select(&[], &mut set),
            Err(Error::NoInitialStates)
        ));
        assert!(matches!(
            Uniform.select(&[], &mut set),
            Err(Error::NoInitialStates)
        ));
        assert!(set.sample(&mut SplitMix64::new(1)).is_err());
    }

    #[test]
    fn draws_are_uniform_over_the_set_and_seeded() {
        let s = Informative::default();
        let e = [n(0.0), n(1.2), n(9.0), n(1.5), n(1.1)];
        let mut set = InitialStateSet::new();
        let mut rng = SplitMix64::new(42);
        let mut counts = [0usize; 5];
        for _ in 0..3000 {
            counts[s
                .next_initial_state(&e, &mut set, &mut || rng.next_u64())
                .unwrap()] += 1;
        }
        assert_eq!(counts[0] + counts[2], 0);
        for c in [counts[1], counts[3], counts[4]] {
            assert!((850..1150).contains(&c), "{counts:?}");
        }
        let mut a = SplitMix64::new(5);
        let mut b = SplitMix64::new(5);
        let xs: Vec<usize> = (0..20).map(|_| set.sample(&mut a).unwrap()).collect();
        let ys: Vec<usize> = (0..20).map(|_| set.sample(&mut b).unwrap()).collect();
        assert_eq!(xs, ys);
    }

    #[test]
    fn draws_mix_the_informative_set_with_every_state() {
        let set: [usize; 2] = [1, 6];
        let mut rng = SplitMix64::new(7);
        let mut counts = [0u32; 8];
        for _ in 0..20_000 {
            counts[draw_initial_state(&set, 8, 0.0, &mut rng)] += 1;
        }
        assert_eq!(counts[1] + counts[6], 20_000, "no mix: only members");
        let mut counts = [0u32; 8];
        for _ in 0..40_000 {
            counts[draw_initial_state(&set, 8, 0.5, &mut rng)] += 1;
        }
        // half the draws from {1, 6}, half from all 8: members 10 000 + 2 500 each, others 2 500
        for (i, &c) in counts.iter().enumerate() {
            let expect = if set.contains(&i) { 12_500.0 } else { 2_500.0 };
            assert!((f64::from(c) - expect).abs() < 0.06 * expect, "{i}: {c}");
        }
        // members out of range are ignored, and an empty set means every state
        assert!(draw_initial_state(&[9u16, 12], 8, 0.0, &mut rng) < 8);
        assert!(draw_initial_state::<usize>(&[], 8, 0.0, &mut rng) < 8);
    }

    #[test]
    fn a_mix_outside_zero_to_one_is_a_config_error() {
        for mix in [-0.1, 1.5, f32::NAN] {
            let cfg = CurriculumConfig {
                uniform_mix: mix,
                ..CurriculumConfig::default()
            };
            assert!(sampler(&cfg).is_err(), "{mix}");
        }
    }

    #[test]
    fn uniform_sampler_takes_every_state() {
        let mut set = InitialStateSet::new();
        Uniform.select(&[n(100.0), None, n(0.0)], &mut set).unwrap();
        assert_eq!(set.members(), &[0, 1, 2]);
        let cfg = CurriculumConfig {
            sampler: SamplerKind::Uniform,
            ..CurriculumConfig::default()
        };
        sampler(&cfg)
            .unwrap()
            .select(&[n(100.0), n(0.0)], &mut set)
            .unwrap();
        assert_eq!(set.members(), &[0, 1]);
    }
}
