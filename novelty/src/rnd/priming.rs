//! Before a run trains: the input normaliser primed (and frozen) on drives through the task,
//! the novelty unit measured on them ([`crate::Source::Primed`]), and the initial states
//! taught to the predictor so that an episode is not aborted where it starts.

use super::Rnd;
use crate::calibration::{Calibration, Novelty};
use crate::config::{RndConfig, UnitPooling};
use crate::error::{Error, Result};
use crate::{ForwardBuffer, TrainConfig, Trainer};
use kernels::rng::SplitMix64;

impl Rnd {
    /// Primes the input normaliser with `bevs` (states of drives through the task, as Burda
    /// et al. prime theirs with a random agent's) and freezes it: the networks' input, and so
    /// raw novelty, is in fixed units from the first training step on, and every cached
    /// target `f(s)` stays exact. Training states no longer move the statistics.
    pub fn prime_normaliser(&mut self, bevs: &[u8]) -> Result<()> {
        let len = self.bev_len();
        let n = self.check_batch(bevs, bevs.len() / len.max(1))?;
        for k in 0..n {
            self.normaliser.update(&bevs[k * len..(k + 1) * len]);
        }
        self.normaliser_primed = true;
        Ok(())
    }

    /// Fixes the novelty unit ([`crate::Source::Primed`]): calibrated novelty is raw divided
    /// by `unit` from now on.
    pub fn fix_unit(&mut self, unit: f32) -> Result<()> {
        if !(unit.is_finite() && unit > 0.0) {
            return Err(Error::Config(format!(
                "novelty unit must be positive, got {unit}"
            )));
        }
        self.calibration = Calibration::with_scale(unit);
        Ok(())
    }

    /// Measures and fixes the novelty unit from drives through the task (`states`, BEVs in
    /// drive order): a throwaway copy of this predictor takes `updates` updates on the first
    /// half with `train`'s batch size and optimiser, and the unit is the 90th percentile of
    /// its raw novelty on the second half — "a state of a kind the predictor knows well".
    /// Under [`UnitPooling::PerStart`] it is the lower quartile of the per-start 90th
    /// percentiles instead, with `starts` the initial state of every state's drive (an error
    /// if it does not have one per state; ignored, and may be empty, when pooled).
    /// The networks themselves are left untrained. Returns the unit, or `None` (and nothing
    /// changed) when `stop` turned true between two updates: at Table I sizes the
    /// measurement takes tens of seconds, and a process asked to stop must not wait for it.
    pub fn calibrate_unit(
        &mut self,
        states: &[u8],
        starts: &[u16],
        train: &TrainConfig,
        updates: u64,
        seed: u64,
        stop: &dyn Fn() -> bool,
    ) -> Result<Option<f32>> {
        let len = self.bev_len();
        let n = self.check_batch(states, states.len() / len.max(1))?;
        if n < 4 {
            return Err(Error::Config(format!(
                "need at least 4 priming states to measure the novelty unit, got {n}"
            )));
        }
        let half = n / 2;
        let mut copy = Rnd::new(
            RndConfig {
                threads: self.cfg.threads,
                ..self.cfg.clone()
            },
            self.channels(),
        )?;
        copy.target.copy_from_slice(&self.target);
        copy.predictor.copy_from_slice(&self.predictor);
        copy.weights_changed();
        copy.normaliser = self.normaliser.clone();
        copy.normaliser_primed = true;
        let taken = copy.train_on(&states[..half * len], train, seed, stop, |_, k| {
            Ok(k >= updates)
        })?;
        if taken.is_none() {
            return Ok(None);
        }
        let held = &states[half * len..n * len];
        let mut out = vec![Novelty::default(); n - half];
        copy.novelty_batch(held, &mut out)?;
        let raw: Vec<f32> = out.iter().map(|x| x.raw).collect();
        let per_start = self.cfg.unit_pooling == UnitPooling::PerStart;
        if per_start && starts.len() != n {
            return Err(Error::Config(format!(
                "unit-pooling per-start needs the initial state of each of the {n} priming \
                 states, got {}",
                starts.len()
            )));
        }
        let unit = if per_start {
            let held_starts = &starts[half..n];
            let mut groups = held_starts.to_vec();
            groups.sort_unstable();
            groups.dedup();
            let per_start = groups
                .iter()
                .map(|&g| {
                    let of_g = raw.iter().zip(held_starts).filter(|&(_, &s)| s == g);
                    quantile(of_g.map(|(&r, _)| r).collect(), 0.9)
                })
                .collect();
            quantile(per_start, 0.25)
        } else {
            quantile(raw, 0.9)
        };
        self.fix_unit(unit)?;
        Ok(Some(unit))
    }

    /// Trains this predictor on `states` (BEVs back to back) until every one of them scores
    /// at most `below` calibrated novelty, or `max_updates` updates have been taken, with
    /// `train`'s batch size and a fresh optimiser. For the initial states of a run: the
    /// rule-based agent hands the car over there, so an abort before the first action only
    /// gives it back, and an untrained predictor finds every start novel — without this the
    /// first 40–80 episodes of a run abort at step 0 (each inserts one state, and the
    /// predictor's schedule is per inserted state). Returns the updates taken and the largest
    /// calibrated novelty left, or `None` when `stop` turned true between two updates.
    pub fn learn_states(
        &mut self,
        states: &[u8],
        train: &TrainConfig,
        max_updates: u64,
        below: f32,
        seed: u64,
        stop: &dyn Fn() -> bool,
    ) -> Result<Option<(u64, f32)>> {
        let mut worst = 0.0;
        let taken = self.train_on(states, train, seed, stop, |rnd, k| {
            worst = rnd.max_calibrated(states)?;
            Ok(worst <= below || k >= max_updates)
        })?;
        Ok(taken.map(|k| (k, worst)))
    }

    /// The largest calibrated novelty over `states`.
    fn max_calibrated(&self, states: &[u8]) -> Result<f32> {
        let n = self.check_batch(states, states.len() / self.bev_len().max(1))?;
        let mut out = vec![Novelty::default(); n];
        self.novelty_batch(states, &mut out)?;
        Ok(out.iter().map(|x| x.calibrated).fold(0.0, f32::max))
    }

    /// Updates of this predictor on `states` until `done(self, updates so far)` (asked before
    /// every update); `None` when `stop` turned true first.
    fn train_on(
        &mut self,
        states: &[u8],
        train: &TrainConfig,
        seed: u64,
        stop: &dyn Fn() -> bool,
        mut done: impl FnMut(&Rnd, u64) -> Result<bool>,
    ) -> Result<Option<u64>> {
        let n = self.check_batch(states, states.len() / self.bev_len().max(1))?;
        let mut buf = ForwardBuffer::new(self, n)?;
        buf.push_batch(self, states)?;
        let mut trainer = Trainer::new(self, train.clone())?;
        let mut rng = SplitMix64::new(seed);
        let mut k = 0;
        while !done(self, k)? {
            if stop() {
                return Ok(None);
            }
            trainer.step(self, &mut buf, &mut rng)?;
            k += 1;
        }
        Ok(Some(k))
    }

    /// Whether the normaliser was primed and frozen ([`Rnd::prime_normaliser`]).
    pub fn normaliser_primed(&self) -> bool {
        self.normaliser_primed
    }
}

/// The `q` quantile of `xs` (nearest rank; `xs` non-empty).
fn quantile(mut xs: Vec<f32>, q: f64) -> f32 {
    xs.sort_by(f32::total_cmp);
    xs[((xs.len() - 1) as f64 * q).round() as usize]
}
