//! Configuration of the SAC agent, its replay buffer and the trainer that drives both.
//!
//! Defaults are the paper's Table I. Every struct refuses unknown keys and uses kebab-case
//! names, so a TOML/JSON run config reads like `batch-size = 256`.

use serde::{Deserialize, Serialize};

use crate::error::Error;

/// Number of high-level actions (go, crawl, stop).
pub const NUM_ACTIONS: usize = 3;

/// Shapes of the policy and critic networks (all three share one body shape).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields, rename_all = "kebab-case")]
pub struct NetConfig {
    /// Length of the policy observation vector.
    pub obs_dim: usize,
    /// Width of both hidden layers.
    pub hidden: usize,
}

impl Default for NetConfig {
    fn default() -> Self {
        Self {
            obs_dim: 128,
            hidden: 512,
        }
    }
}

/// Discrete SAC hyperparameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields, rename_all = "kebab-case")]
pub struct SacConfig {
    /// Network shapes.
    pub net: NetConfig,
    /// Mini-batch size of one gradient step (also sizes the preallocated work buffers).
    pub batch_size: usize,
    /// Adam learning rate, shared by actor, critics and (if tuned) the temperature.
    pub lr: f32,
    /// Adam first-moment decay.
    pub beta1: f32,
    /// Adam second-moment decay.
    pub beta2: f32,
    /// Adam epsilon (added to the bias-corrected root of the second moment, as PyTorch does).
    pub adam_eps: f32,
    /// Discount factor.
    pub gamma: f32,
    /// Polyak coefficient of the target critics, applied every gradient step.
    pub tau: f32,
    /// Entropy temperature (the initial one when `auto-alpha` is on).
    pub alpha: f32,
    /// Tune the temperature automatically towards `target-entropy-scale * ln |A|`.
    pub auto_alpha: bool,
    /// Target entropy as a fraction of the maximum entropy ln |A|.
    pub target_entropy_scale: f32,
    /// Worker threads for the update: 1 runs on the calling thread, n > 1 uses a private
    /// rayon pool of n threads, 0 uses every available core.
    pub threads: usize,
    /// Seed of the parameter initialisation.
    pub init_seed: u64,
}

impl Default for SacConfig {
    fn default() -> Self {
        Self {
            net: NetConfig::default(),
            batch_size: 256,
            lr: 1e-3,
            beta1: 0.9,
            beta2: 0.999,
            adam_eps: 1e-8,
            gamma: 0.99,
            tau: 0.005,
            alpha: 0.4,
            auto_alpha: false,
            target_entropy_scale: 0.98,
            threads: 0,
            init_seed: 0,
        }
    }
}

/// Replay buffer sizes.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields, rename_all = "kebab-case")]
pub struct ReplayConfig {
    /// Number of transitions kept (oldest overwritten first).
    pub capacity: usize,
    /// Bytes of BEV mask stored with each state (0: none stored).
    pub bev_len: usize,
}

impl Default for ReplayConfig {
    fn default() -> Self {
        Self {
            capacity: 50_000,
            bev_len: 0,
        }
    }
}

/// How often the optional forward-state predictor (RND) is trained.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields, rename_all = "kebab-case")]
pub struct PredictorSchedule {
    /// Predictor gradient steps per inserted transition (may be fractional, e.g. 0.25; the
    /// predictor's own configuration sets its batch size).
    pub updates_per_insert: f64,
    /// Forward steps a state waits before the predictor learns it; the states of the last
    /// `hold-back` steps before a manual reset are never learned (a deviation from the
    /// paper; 0, the default, shows every state at once). See `Trainer::end_forward_drive`.
    #[serde(skip_serializing_if = "is_zero")]
    pub hold_back: usize,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

/// Most forward steps a state may be held back from the predictor (a forward episode is at
/// most a task's step limit, 750 steps).
pub const MAX_HOLD_BACK: usize = 1000;

impl Default for PredictorSchedule {
    fn default() -> Self {
        Self {
            updates_per_insert: novelty::TrainConfig::default().updates_per_inserted_state,
            hold_back: 0,
        }
    }
}

/// One trainer: an agent, its replay buffer and its update schedule. LNT's reset agent is a
/// second `TrainerConfig`, not a second implementation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields, rename_all = "kebab-case")]
pub struct TrainerConfig {
    /// Name used in logs and checkpoint manifests (e.g. "forward", "reset").
    pub name: String,
    /// The agent.
    pub sac: SacConfig,
    /// Its replay buffer.
    pub replay: ReplayConfig,
    /// SAC gradient steps per inserted transition (Table I: 1).
    pub updates_per_insert: f64,
    /// No gradient step before the buffer holds this many transitions.
    pub warmup: usize,
    /// Seed of the replay sampler.
    pub sample_seed: u64,
    /// Schedule of the forward-state predictor, if one is attached.
    pub predictor: PredictorSchedule,
    /// Save the replay contents with every checkpoint (large; see the crate README).
    pub checkpoint_replay: bool,
    /// Complete checkpoints kept on disk (older ones are deleted after a successful save).
    pub keep_checkpoints: usize,
}

impl Default for TrainerConfig {
    fn default() -> Self {
        Self {
            name: "forward".to_owned(),
            sac: SacConfig::default(),
            replay: ReplayConfig::default(),
            updates_per_insert: 1.0,
            warmup: 256,
            sample_seed: 1,
            predictor: PredictorSchedule::default(),
            checkpoint_replay: false,
            keep_checkpoints: 2,
        }
    }
}

/// The refusal of one key: `Error::Config("learner.sac.lr must be ...")`.
fn bad(key: &str, what: &str, got: impl std::fmt::Display) -> Error {
    Error::Config(format!("{key} must be {what}, got {got}"))
}

impl SacConfig {
    /// Checks every value's range (keys named under `prefix`, e.g. `learner.sac`): positive
    /// shapes and batch, a finite positive learning rate, Adam decays in [0, 1), a positive
    /// epsilon, 0 ≤ γ ≤ 1, 0 < τ ≤ 1, a finite positive temperature, a thread count the
    /// optimiser can shard.
    pub fn validate(&self, prefix: &str) -> Result<(), Error> {
        let k = |name: &str| format!("{prefix}.{name}");
        if self.net.obs_dim == 0 {
            return Err(bad(&k("net.obs-dim"), "at least 1", self.net.obs_dim));
        }
        if self.net.hidden == 0 {
            return Err(bad(&k("net.hidden"), "at least 1", self.net.hidden));
        }
        if self.batch_size == 0 {
            return Err(bad(&k("batch-size"), "at least 1", self.batch_size));
        }
        if !(self.lr.is_finite() && self.lr > 0.0) {
            return Err(bad(&k("lr"), "finite and positive", self.lr));
        }
        if !(0.0..1.0).contains(&self.beta1) {
            return Err(bad(&k("beta1"), "in [0, 1)", self.beta1));
        }
        if !(0.0..1.0).contains(&self.beta2) {
            return Err(bad(&k("beta2"), "in [0, 1)", self.beta2));
        }
        if !(self.adam_eps.is_finite() && self.adam_eps > 0.0) {
            return Err(bad(&k("adam-eps"), "finite and positive", self.adam_eps));
        }
        if !(0.0..=1.0).contains(&self.gamma) {
            return Err(bad(&k("gamma"), "in [0, 1]", self.gamma));
        }
        if !(self.tau > 0.0 && self.tau <= 1.0) {
            return Err(bad(&k("tau"), "in (0, 1]", self.tau));
        }
        if !(self.alpha.is_finite() && self.alpha > 0.0) {
            return Err(bad(&k("alpha"), "finite and positive", self.alpha));
        }
        if !(self.target_entropy_scale.is_finite() && self.target_entropy_scale >= 0.0) {
            return Err(bad(
                &k("target-entropy-scale"),
                "finite and non-negative",
                self.target_entropy_scale,
            ));
        }
        if self.threads > kernels::adam::MAX_SHARDS {
            return Err(bad(
                &k("threads"),
                &format!("at most {}", kernels::adam::MAX_SHARDS),
                self.threads,
            ));
        }
        Ok(())
    }
}

impl TrainerConfig {
    /// Checks every value's range (keys named under `prefix`, e.g. `learner`): the agent's,
    /// a replay of at least one transition and at least one batch before the first step, and
    /// finite non-negative update rates.
    pub fn validate(&self, prefix: &str) -> Result<(), Error> {
        self.sac.validate(&format!("{prefix}.sac"))?;
        if self.replay.capacity == 0 {
            return Err(bad(
                &format!("{prefix}.replay.capacity"),
                "at least 1",
                self.replay.capacity,
            ));
        }
        let rate_ok = |r: f64| r.is_finite() && r >= 0.0;
        if !rate_ok(self.updates_per_insert) {
            return Err(bad(
                &format!("{prefix}.updates-per-insert"),
                "finite and non-negative",
                self.updates_per_insert,
            ));
        }
        if !rate_ok(self.predictor.updates_per_insert) {
            return Err(bad(
                &format!("{prefix}.predictor.updates-per-insert"),
                "finite and non-negative",
                self.predictor.updates_per_insert,
            ));
        }
        if self.predictor.hold_back > MAX_HOLD_BACK {
            return Err(bad(
                &format!("{prefix}.predictor.hold-back"),
                &format!("at most {MAX_HOLD_BACK}"),
                self.predictor.hold_back,
            ));
        }
        if self.keep_checkpoints == 0 {
            return Err(bad(
                &format!("{prefix}.keep-checkpoints"),
                "at least 1",
                self.keep_checkpoints,
            ));
        }
        Ok(())
    }

    /// Bytes the replay buffer allocates up front (observations, next observations, masks
    /// and the per-record scalars), saturating: for checking against the machine's memory
    /// before anything is allocated.
    pub fn replay_bytes(&self) -> u64 {
        let per = 2 * self.sac.net.obs_dim as u64 * 4 + self.replay.bev_len as u64 + 16;
        (self.replay.capacity as u64).saturating_mul(per)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_range_is_checked_and_the_key_named() {
        assert!(TrainerConfig::default().validate("learner").is_ok());
        type Break = fn(&mut TrainerConfig);
        let cases: [(&str, Break); 9] = [
            ("learner.sac.net.hidden", |c| c.sac.net.hidden = 0),
            ("learner.sac.batch-size", |c| c.sac.batch_size = 0),
            ("learner.sac.lr", |c| c.sac.lr = f32::NAN),
            ("learner.sac.lr", |c| c.sac.lr = -1.0),
            ("learner.sac.alpha", |c| c.sac.alpha = f32::INFINITY),
            ("learner.sac.tau", |c| c.sac.tau = 0.0),
            ("learner.replay.capacity", |c| c.replay.capacity = 0),
            ("learner.updates-per-insert", |c| {
                c.updates_per_insert = f64::NAN
            }),
            ("learner.keep-checkpoints", |c| c.keep_checkpoints = 0),
        ];
        for (key, break_it) in cases {
            let mut c = TrainerConfig::default();
            break_it(&mut c);
            let e = c.validate("learner").unwrap_err().to_string();
            assert!(e.contains(key), "{key}: {e}");
        }
    }

    #[test]
    fn replay_bytes_count_what_the_buffer_allocates() {
        let c = TrainerConfig::default();
        assert_eq!(c.replay_bytes(), 50_000 * (2 * 128 * 4 + 16));
        let mut huge = c.clone();
        huge.replay.capacity = usize::MAX;
        assert_eq!(huge.replay_bytes(), u64::MAX);
    }

    #[test]
    fn defaults_are_table_one() {
        let c = TrainerConfig::default();
        assert_eq!(c.sac.batch_size, 256);
        assert_eq!(c.replay.capacity, 50_000);
        assert_eq!(c.sac.lr, 1e-3);
        assert_eq!(c.sac.gamma, 0.99);
        assert_eq!(c.sac.alpha, 0.4);
        assert_eq!(c.sac.tau, 0.005);
        assert_eq!(c.updates_per_insert, 1.0);
        assert_eq!(c.sac.net.hidden, 512);
    }

    #[test]
    fn kebab_case_and_unknown_keys() -> Result<(), serde_json::Error> {
        let c: TrainerConfig =
            serde_json::from_str(r#"{"sac": {"batch-size": 64, "auto-alpha": true}}"#)?;
        assert_eq!(c.sac.batch_size, 64);
        assert!(c.sac.auto_alpha);
        assert_eq!(c.sac.gamma, 0.99);
        assert!(serde_json::from_str::<TrainerConfig>(r#"{"batch-size": 64}"#).is_err());
        Ok(())
    }
}
