//! Calibrated novelty: raw RND error divided by a scale, so that the paper's thresholds
//! λ₀ = 1.4, λ₁ = 1.0, λ₂ = 1.7 keep a meaning that does not depend on network
//! initialisation, input statistics or training progress.
//!
//! `calibrated(s) = raw(s) / scale`. What the scale is anchored to is [`Source`]: by default
//! the mean raw novelty of the reset-buffer states (1.0 = "as novel as the average state past
//! the frontier"), and until the first reset state exists, as under
//! [`Source::TrainingStates`], an exponential moving average of the 90th percentile
//! (configurable) of the raw novelty in each forward-phase training batch (measured in the
//! training forward pass, before the update, so it costs nothing). Before the predictor's
//! first update the scale is unknown and every calibrated novelty is 0: nothing is aborted
//! and every initial state looks alike (the curriculum then keeps all of them). The crate
//! README has the measurements on simulator states behind these choices (raw units, a
//! mean-based training scale, and a training scale alone do not separate familiar from
//! unseen states at the paper's thresholds for a whole run).
use serde::{Deserialize, Serialize};

/// What the calibration scale is anchored to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Source {
    /// The mean raw novelty of the reset-buffer states (the states beyond the abort points
    /// that `e_i` averages), set by every `e_i` refresh: calibrated 1.0 is "as novel as the
    /// average state past the frontier", so the band λ₁..λ₂ = 1.0..1.7 keeps the initial
    /// states whose reset states are at least average and at most 1.7× it, and λ₀ = 1.4
    /// aborts only where the car is clearly further out than that. Until the first anchoring
    /// (no reset state yet: nothing has been aborted and no episode has timed out) the scale
    /// is the training-state quantile of `TrainingStates`, so that a policy that never times
    /// out can still be aborted — and so produce the reset states that anchor it. The crate
    /// README has the measurement behind this default.
    #[default]
    ResetStates,
    /// One fixed unit, set once before training and never moved: the novelty of a state
    /// the predictor has been trained on as much as a forward state will be
    /// (`Rnd::calibrate_unit`: a throwaway copy of the predictor trained on drives through
    /// the task, the 90th percentile of its error on held-out drives). Training lowers
    /// novelty in these units, so the abort frontier moves out as the predictor learns, and
    /// `e_i` is an absolute level, not a ratio to the other initial states'.
    Primed,
    /// An EMA of a quantile of each training batch's raw novelty (the first design). The
    /// predictor fits its own training states far better than anything else — on FOUR-WAY the
    /// scale fell 15× while reset-state novelty stayed put — so the threshold closes in on the
    /// states the car already visits.
    TrainingStates,
}

/// Which units a threshold is compared in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Units {
    /// `‖f̂θ(s) − f(s)‖₂` as the networks produce it.
    Raw,
    /// raw divided by the running 90th percentile of training-state novelty (module docs).
    #[default]
    Calibrated,
}

/// The novelty of one state (or the mean over a buffer) in both units.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Novelty {
    /// `‖f̂θ(s) − f(s)‖₂`
    pub raw: f32,
    /// `raw / scale` (0 before the first training step)
    pub calibrated: f32,
}

impl Novelty {
    /// The value in `units`.
    pub fn get(&self, units: Units) -> f32 {
        match units {
            Units::Raw => self.raw,
            Units::Calibrated => self.calibrated,
        }
    }
}

/// The running scale.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Calibration {
    /// running quantile of the raw novelty of training states; 0 = not measured yet
    pub(crate) scale: f32,
    /// EMA weight of each new batch
    pub(crate) rate: f32,
    /// the scale was set from reset states ([`Source::ResetStates`]); training batches and
    /// imported blobs no longer move it
    pub(crate) anchored: bool,
}

impl Calibration {
    pub(crate) fn new(rate: f32) -> Self {
        Self {
            scale: 0.0,
            rate,
            anchored: false,
        }
    }

    /// A calibration with a given scale.
    pub(crate) fn with_scale(scale: f32) -> Self {
        Self {
            scale,
            rate: 1.0,
            anchored: false,
        }
    }

    /// Whether training batches move the scale under `source`.
    pub(crate) fn follows_training(&self, source: Source) -> bool {
        match source {
            Source::TrainingStates => true,
            Source::ResetStates => !self.anchored,
            Source::Primed => false,
        }
    }

    /// Whether an imported blob's scale replaces this one under `source` (under `primed`
    /// the learner fixes the unit and every copy takes it).
    pub(crate) fn takes_imported(&self, source: Source) -> bool {
        source == Source::Primed || self.follows_training(source)
    }

    /// Folds in the raw-novelty quantile of one training batch.
    pub(crate) fn observe(&mut self, batch_quantile: f32) {
        if !batch_quantile.is_finite() || batch_quantile <= 0.0 {
            return;
        }
        self.scale = if self.scale > 0.0 {
            (1.0 - self.rate) * self.scale + self.rate * batch_quantile
        } else {
            batch_quantile
        };
    }

    pub(crate) fn novelty(&self, raw: f32) -> Novelty {
        let calibrated = if self.scale > 0.0 {
            raw / self.scale
        } else {
            0.0
        };
        Novelty { raw, calibrated }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uncalibrated_is_zero_then_ratio_to_scale() {
        let mut c = Calibration::new(0.5);
        assert_eq!(c.novelty(3.0).calibrated, 0.0);
        c.observe(2.0);
        assert_eq!(c.novelty(3.0).calibrated, 1.5);
        c.observe(4.0);
        assert_eq!(c.scale, 3.0);
        c.observe(f32::NAN);
        assert_eq!(c.scale, 3.0);
        assert_eq!(c.novelty(3.0).get(Units::Raw), 3.0);
    }
}
