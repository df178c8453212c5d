//! # learner
//!
//! Discrete soft actor-critic on the CPU, its replay buffer, policy weight blobs and
//! checkpoints — independent of any transport. The hot path is a hand-written forward and
//! backward over flat, preallocated `f32` buffers with direct `gemm` calls (no autograd, no
//! allocation per update); candle is used only for safetensors checkpoints and, in the tests,
//! as the autograd reference the hand-written gradients are checked against.
//!
//! ```
//! use learner::{InferencePolicy, Trainer, TrainerConfig, Transition};
//!
//! let mut cfg = TrainerConfig::default();
//! cfg.sac.net.obs_dim = 4;
//! cfg.sac.net.hidden = 16;
//! cfg.sac.batch_size = 8;
//! cfg.sac.threads = 1;
//! cfg.warmup = 8;
//! let mut trainer = Trainer::new(cfg)?;
//! let (s, s2) = ([0.1f32; 4], [0.2f32; 4]);
//! for _ in 0..16 {
//!     let t = Transition { obs: &s, bev: &[], action: 0, reward: 1.0, next_obs: &s2, done: false, truncated: false };
//!     trainer.insert(&t)?;
//!     trainer.train_pending()?; // one gradient step per insert once warm
//! }
//! let mut blob = Vec::new();
//! trainer.export_policy(1, &mut blob);
//! let mut policy = InferencePolicy::from_blob(4, 16, &blob)?;
//! let probs = policy.probs(&s)?;
//! assert!((probs.iter().sum::<f32>() - 1.0).abs() < 1e-5);
//! # Ok::<(), learner::Error>(())
//! ```

/// Benchmark measurements behind the `learner-bench` binary.
pub mod bench;
/// Policy weight blob format (export side; import is [`InferencePolicy`]).
pub mod blob;
/// Safetensors checkpoints with a JSON manifest; atomic writes, exact resume.
mod checkpoint;
/// Thread control: gemm parallelism and a private rayon pool.
mod compute;
/// Configuration structs (Table I defaults).
mod config;
/// Forward-only critic pair (LNT's reset Q).
mod critic;
/// Error types.
mod error;
/// Forward states held back from the predictor until the drive proves safe.
mod held;
/// Parameter layout of the five networks and layout hashes.
mod layout;
/// Layers 2–3 of one MLP, forward and backward, and element-wise kernels.
mod mlp;
/// Forward-only policy for actors.
mod policy;
/// Hook for the forward-state (RND) predictor.
mod predictor;
/// Preallocated replay ring and batches.
mod replay;
/// The RND predictor of the `novelty` crate as the forward-state trainer.
mod rnd;
/// The discrete SAC agent.
mod sac;
/// Agent + replay + schedule.
mod trainer;

/// Version of what the learner computes (SAC, its replay and schedule): raised whenever a
/// change makes the same settings train differently, so that stored results are recognised
/// as stale (`reproduce`'s settings digest).
pub const LEARNER_VERSION: u32 = 1;

pub use checkpoint::{CHECKPOINT_FORMAT, Resumed, latest_checkpoint};
pub use config::{
    NUM_ACTIONS, NetConfig, PredictorSchedule, ReplayConfig, SacConfig, TrainerConfig,
};
pub use critic::InferenceCritic;
pub use error::{BlobError, CheckpointError, Error, LayoutId, ReplayError, Result, TrainError};
pub use kernels::Xoshiro256 as Rng;
pub use policy::InferencePolicy;
pub use predictor::{ForwardStateTrainer, PredictorError};
pub use replay::{Batch, ReplayBuffer, RingState, Transition};
pub use rnd::RndPredictor;
pub use sac::{NamedTensor, SacAgent, UpdateStats};
pub use trainer::{Trainer, WeightsMark};
