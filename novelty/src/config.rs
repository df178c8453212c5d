//! Configuration of the network, its training and the curriculum (serde, kebab-case keys,
//! unknown keys refused, every field defaulted).

use serde::{Deserialize, Serialize};

use crate::calibration::{Source, Units};
use crate::error::{Error, Result};
use kernels::adam::AdamConfig;

/// How the networks' weights are drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Init {
    /// Orthogonal weights with gain √2, zero biases (Burda et al.).
    #[default]
    Orthogonal,
    /// PyTorch's default uniform initialisation.
    Uniform,
}

/// Everything the crate can be configured with, as one TOML/JSON table.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields, rename_all = "kebab-case")]
pub struct NoveltyConfig {
    /// networks, normaliser, calibration and threads
    pub rnd: RndConfig,
    /// predictor training
    pub train: TrainConfig,
    /// reset buffers and initial-state selection
    pub curriculum: CurriculumConfig,
}

/// The RND networks and how novelty is computed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields, rename_all = "kebab-case")]
pub struct RndConfig {
    /// Seed of the frozen target and of the predictor's initial weights.
    pub seed: u64,
    /// How both networks' weights are drawn (default orthogonal with gain √2, zero biases,
    /// as Burda et al.'s RND).
    pub init: Init,
    /// Threads for batched inference and training (inference of one state always runs on the
    /// calling thread). Default 2, the machine's core count.
    pub threads: usize,
    /// States one thread pushes through the networks at once in batched inference (any batch
    /// size is accepted; each thread works through its share in chunks of this size). Small
    /// keeps the conv1 patch matrix in cache; see the README for the measurement.
    pub infer_chunk: usize,
    /// Forward-phase states after which the input normaliser stops updating (0 = never).
    /// Cached targets `f(s)` were computed under the statistics of their insertion time, so
    /// freezing makes every cache entry written afterwards exact; default 50 000, one forward
    /// buffer's worth.
    pub normaliser_freeze_after: u64,
    /// What the calibration scale is anchored to (default `primed`: one unit fixed before
    /// training, [`Source::Primed`]).
    pub calibration_source: Source,
    /// Rule-based drives per initial state, from it to the goal, whose BEVs prime (and
    /// freeze) the input normaliser and measure the `primed` unit before training.
    pub prime_drives: usize,
    /// Updates of the throwaway training on priming drives that measures the `primed` unit:
    /// enough that the predictor knows those states well (the first updates only remove the
    /// networks' initial offset, which lowers novelty everywhere), so 1.0 is the novelty of a
    /// well-known state and λ₀ = 1.4 aborts where the car is clearly beyond what it knows.
    pub unit_updates: u64,
    /// Which held-out priming states the `primed` unit is the 90th percentile of.
    #[serde(skip_serializing_if = "UnitPooling::is_pooled")]
    pub unit_pooling: UnitPooling,
    /// Most updates the predictor takes, before training, on the initial states (their BEVs
    /// at the hand-over of every priming drive) until each scores at most 1.0 — as well known
    /// as the unit's well-known states — so that an episode is not aborted before its first
    /// action; default 200 (0 = none: the first 40–80 episodes of a run then abort at step
    /// 0). `primed` units only.
    pub start_updates: u64,
    /// EMA weight of each training batch in the calibration scale (`training-states` only).
    pub calibration_rate: f32,
    /// Quantile of each training batch's raw novelty that the calibration scale tracks
    /// (default 0.9: calibrated novelty 1.0 is the 90th percentile of familiar states).
    pub calibration_quantile: f32,
    /// Predictor updates after which the calibration scale stops moving (0 = never): from
    /// then on λ₀ acts on the raw error in fixed units, as the paper's absolute λ₀ does, so
    /// the novelty of the frontier can fall as the predictor generalises. Under
    /// `reset-states` the abort check keeps the anchor it has then (`e_i` stays relative to
    /// the reset states' current mean).
    pub calibration_freeze_after: u64,
    /// Abort threshold λ₀ (paper: 1.4), compared in `units`.
    pub lambda0: f32,
    /// Units `lambda0` is compared in.
    pub units: Units,
    /// No abort check while the car is within this arc length (m) of the goal on its route;
    /// 0 (the default) checks every forward state, as the paper does. A documented deviation
    /// for probes: the states just before the goal are the last the predictor learns, so
    /// under the paper's rule the forward policy may never be shown the goal.
    pub abort_spare_goal_m: f32,
    /// The abort preview: when above 0 (m/s²), a moving car's abort check also judges the
    /// state at its stopping point at this deceleration (the BEV with the ego moved
    /// `v² / 2a` on along its route, everything else where it is), and aborts if either
    /// state reaches λ₀; the predictor then learns the state that fired. 0 (the default)
    /// judges the car's own state alone, as the paper does. A documented deviation: a car
    /// that comes at the abort frontier fast is past the point where it could stop short of
    /// it (docs/RESULTS.md, "The late aborts come after the point of no return").
    pub abort_preview_decel: f32,
    /// With the abort preview on: the preview also moves every other vehicle on along its
    /// route at its present speed for the time the car takes to stop (`v / a`), so that the
    /// state it judges is where the traffic will be when the car stands at its stopping
    /// point (off by default: the traffic stays where it is).
    pub abort_preview_traffic: bool,
}

impl Default for RndConfig {
    fn default() -> Self {
        Self {
            seed: 0x5EED,
            init: Init::Orthogonal,
            threads: 2,
            infer_chunk: 8,
            normaliser_freeze_after: 50_000,
            calibration_source: Source::Primed,
            prime_drives: 2,
            unit_updates: 400,
            unit_pooling: UnitPooling::Pooled,
            start_updates: 200,
            calibration_rate: 0.05,
            calibration_quantile: 0.9,
            calibration_freeze_after: 0,
            lambda0: 1.4,
            abort_spare_goal_m: 0.0,
            abort_preview_decel: 0.0,
            abort_preview_traffic: false,
            units: Units::Calibrated,
        }
    }
}

impl RndConfig {
    pub fn validate(&self) -> Result<()> {
        if self.threads == 0 || self.threads > kernels::adam::MAX_SHARDS {
            return Err(Error::Config(format!(
                "threads must be 1..={}, got {}",
                kernels::adam::MAX_SHARDS,
                self.threads
            )));
        }
        if self.infer_chunk == 0 {
            return Err(Error::Config("infer-chunk must be at least 1".into()));
        }
        if !(self.calibration_rate > 0.0 && self.calibration_rate <= 1.0) {
            return Err(Error::Config(format!(
                "calibration-rate must be in (0, 1], got {}",
                self.calibration_rate
            )));
        }
        if !(0.0..=1.0).contains(&self.calibration_quantile) {
            return Err(Error::Config(format!(
                "calibration-quantile must be in [0, 1], got {}",
                self.calibration_quantile
            )));
        }
        if self.unit_updates == 0 {
            return Err(Error::Config("unit-updates must be at least 1".into()));
        }
        if self.calibration_source == Source::Primed && self.prime_drives == 0 {
            return Err(Error::Config(
                "calibration-source primed needs prime-drives of at least 1".into(),
            ));
        }
        if !self.lambda0.is_finite() {
            return Err(Error::Config("lambda0 must be finite".into()));
        }
        if !(self.abort_spare_goal_m.is_finite() && self.abort_spare_goal_m >= 0.0) {
            return Err(Error::Config(format!(
                "abort-spare-goal-m must be a distance >= 0, got {}",
                self.abort_spare_goal_m
            )));
        }
        if !(self.abort_preview_decel.is_finite() && self.abort_preview_decel >= 0.0) {
            return Err(Error::Config(format!(
                "abort-preview-decel must be a deceleration >= 0 (m/s^2; 0 is off), got {}",
                self.abort_preview_decel
            )));
        }
        Ok(())
    }
}

/// How the predictor is trained.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields, rename_all = "kebab-case")]
pub struct TrainConfig {
    /// States per predictor update (paper: 256).
    pub batch_size: usize,
    /// Predictor updates owed per forward-phase state inserted. Default 0.125: one update of
    /// 256 per 8 new states, i.e. every state is drawn about 32 times while the buffer turns
    /// over; see the README for the throughput arithmetic behind it.
    pub updates_per_inserted_state: f64,
    /// Forward-phase states kept for training (paper: 50 000).
    pub forward_buffer_capacity: usize,
    /// Optimiser.
    pub adam: AdamConfig,
}

impl Default for TrainConfig {
    fn default() -> Self {
        Self {
            batch_size: 256,
            updates_per_inserted_state: 0.125,
            forward_buffer_capacity: 50_000,
            adam: AdamConfig::default(),
        }
    }
}

impl TrainConfig {
    pub fn validate(&self) -> Result<()> {
        if self.batch_size == 0 {
            return Err(Error::Config("batch-size must be at least 1".into()));
        }
        if !(self.updates_per_inserted_state >= 0.0 && self.updates_per_inserted_state.is_finite())
        {
            return Err(Error::Config(
                "updates-per-inserted-state must be finite and non-negative".into(),
            ));
        }
        if self.forward_buffer_capacity == 0 {
            return Err(Error::Config(
                "forward-buffer-capacity must be at least 1".into(),
            ));
        }
        let a = &self.adam;
        let ok = a.lr > 0.0
            && a.lr.is_finite()
            && (0.0..1.0).contains(&a.beta1)
            && (0.0..1.0).contains(&a.beta2)
            && a.eps > 0.0;
        if !ok {
            return Err(Error::Config(format!("adam settings out of range: {a:?}")));
        }
        Ok(())
    }
}

/// Which initial-state sampler a run uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SamplerKind {
    /// `I = {i : λ₁ ≤ e_i ≤ λ₂}` (the paper's method)
    #[default]
    Informative,
    /// every initial state (baselines and the "w/o Curr" ablation)
    Uniform,
}

/// Which held-out priming states the `primed` unit is measured on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum UnitPooling {
    /// The 90th percentile over every held-out state (the first rule). States the predictor
    /// cannot learn — the ablation's shuffled BEVs — raise it to their own level, and then
    /// nothing else is ever novel.
    #[default]
    Pooled,
    /// The 90th percentile per initial state, and the unit the lower quartile of those: the
    /// novelty of states of the starts the predictor learned best, unmoved by up to three
    /// quarters of starts it cannot learn.
    PerStart,
}

impl UnitPooling {
    /// Whether this is the first rule (left out of the settings digest then, so runs made
    /// before the choice existed keep theirs).
    pub fn is_pooled(&self) -> bool {
        *self == Self::Pooled
    }
}

/// What the informative rule draws from when no initial state's `e_i` lies in [λ₁, λ₂]
/// (the paper does not say; every non-empty buffer is then outside the band).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EmptyBand {
    /// The states whose `e_i` is nearest to the band (ties all kept). Once every `e_i` has
    /// fallen below λ₁ this is the single state with the highest `e_i`, whatever the margin.
    #[default]
    Nearest,
    /// Every state below the band (too familiar: nothing to prefer among them), drawn
    /// uniformly; only when none is below, the states nearest to the band from above (the
    /// least under-explored). A start too novel is never chosen while a familiar one exists.
    Familiar,
}

impl EmptyBand {
    /// Whether this is the first rule (left out of the settings digest then, so runs made
    /// before the choice existed keep theirs).
    pub fn is_nearest(&self) -> bool {
        *self == Self::Nearest
    }
}

/// Reset buffers and the informative-initial-state rule.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields, rename_all = "kebab-case")]
pub struct CurriculumConfig {
    /// Which sampler.
    pub sampler: SamplerKind,
    /// Lower bound λ₁ on `e_i` (paper: 1.0).
    pub lambda1: f32,
    /// Upper bound λ₂ on `e_i` (paper: 1.7).
    pub lambda2: f32,
    /// Units λ₁ and λ₂ are compared in.
    pub units: Units,
    /// States kept per initial state (paper: 1000).
    pub reset_buffer_capacity: usize,
    /// States sampled per buffer to estimate `e_i` (eq. 2 is an expectation over `s ~ D_r^i`);
    /// 0 evaluates every state. Each estimate is the mean of this many uniform draws.
    pub e_samples: usize,
    /// Probability that the next initial state is drawn from all of them instead of from the
    /// informative set (0: the paper's rule, eq. 1; a deviation some profiles make, see
    /// [`crate::draw_initial_state`]).
    pub uniform_mix: f32,
    /// What to draw from when no `e_i` lies in the band.
    #[serde(skip_serializing_if = "EmptyBand::is_nearest")]
    pub empty_band: EmptyBand,
}

impl Default for CurriculumConfig {
    fn default() -> Self {
        Self {
            sampler: SamplerKind::Informative,
            lambda1: 1.0,
            lambda2: 1.7,
            units: Units::Calibrated,
            reset_buffer_capacity: 1000,
            e_samples: 128,
            uniform_mix: 0.0,
            empty_band: EmptyBand::Nearest,
        }
    }
}

impl CurriculumConfig {
    pub fn validate(&self) -> Result<()> {
        if !(self.lambda1.is_finite() && self.lambda2.is_finite() && self.lambda1 <= self.lambda2) {
            return Err(Error::Config(format!(
                "need finite lambda1 <= lambda2, got {} and {}",
                self.lambda1, self.lambda2
            )));
        }
        if self.reset_buffer_capacity == 0 {
            return Err(Error::Config(
                "reset-buffer-capacity must be at least 1".into(),
            ));
        }
        if !(0.0..=1.0).contains(&self.uniform_mix) {
            return Err(Error::Config(format!(
                "uniform-mix must be a probability in [0, 1], got {}",
                self.uniform_mix
            )));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_round_trip_and_unknown_keys_are_refused() {
        let cfg = NoveltyConfig::default();
        let json = serde_json::to_string(&cfg).unwrap();
        assert!(json.contains("updates-per-inserted-state"));
        let back: NoveltyConfig = serde_json::from_str(&json).unwrap();
        assert_eq!(back, cfg);
        let partial: NoveltyConfig =
            serde_json::from_str(r#"{"train":{"batch-size":64}}"#).unwrap();
        assert_eq!(partial.train.batch_size, 64);
        assert_eq!(partial.rnd, RndConfig::default());
        assert!(serde_json::from_str::<NoveltyConfig>(r#"{"train":{"batchsize":64}}"#).is_err());
        let sampler: CurriculumConfig =
            serde_json::from_str(r#"{"sampler":"uniform","units":"raw"}"#).unwrap();
        assert_eq!(sampler.sampler, SamplerKind::Uniform);
        assert_eq!(sampler.units, Units::Raw);
    }

    #[test]
    fn validation_rejects_out_of_range_values() {
        let bad = CurriculumConfig {
            lambda1: 2.0,
            lambda2: 1.0,
            ..CurriculumConfig::default()
        };
        assert!(bad.validate().is_err());
        let bad = RndConfig {
            threads: 0,
            ..RndConfig::default()
        };
        assert!(bad.validate().is_err());
        let bad = TrainConfig {
            updates_per_inserted_state: -1.0,
            ..TrainConfig::default()
        };
        assert!(bad.validate().is_err());
        assert!(NoveltyConfig::default().rnd.validate().is_ok());
        assert!(NoveltyConfig::default().train.validate().is_ok());
        assert!(NoveltyConfig::default().curriculum.validate().is_ok());
    }
}
