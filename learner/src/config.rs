//! Configuration of the SAC agent, its replay buffer and the trainer that drives both.
//!
//! Defaults are the paper's Table I. Every struct refuses unknown keys and uses kebab-case
//! names, so a TOML/JSON run config reads like `batch-size = 256`.

use serde::{Deserialize, Serialize};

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
}

impl Default for PredictorSchedule {
    fn default() -> Self {
        Self {
            updates_per_insert: novelty::TrainConfig::default().updates_per_inserted_state,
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

#[cfg(test)]
mod tests {
    use super::*;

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
