//! Algorithm 1 over the simulator: the episode state machine (forward → abort → on to the
//! goal → back to the next initial state, with manual-reset accounting), the methods and
//! baselines as strategy combinations, LNT's reset agent, and a whole training run in one
//! process ([`train_local`]: learner, RND and curriculum in the same address space, behind
//! the same [`Brain`] trait the distributed runtime implements over its transport).
//!
//! ```no_run
//! use actor::{LocalConfig, Method, train_local};
//! let summary = train_local(sim::Task::FourWay, Method::Ours, 600, 1, &LocalConfig::default(), |_| {})?;
//! println!("{} manual resets, success rate {}", summary.counters.manual_resets, summary.success_rate);
//! # Ok::<(), actor::ActorError>(())
//! ```

/// What a run records over time (learning curves, novelty maps).
pub mod curves;
/// The episode state machine (forward → abort → to the goal → return) and evaluation.
pub mod episode;
/// The crate's errors.
pub mod error;
/// Leave No Trace's reset agent (the `lnt` baseline).
pub mod lnt;
/// A training run in one process.
pub mod local;
/// Methods as strategy combinations.
pub mod method;
/// A policy's output as an action.
pub mod policy;
/// Rule-based drives that prime the RND normaliser and fix its novelty unit.
pub mod priming;
/// What SAC learns from the rule-based agent's drives (settings deviating from Algorithm 1).
pub mod reset_drive;
/// The whole configuration checked before a run starts (ranges, memory).
pub mod validate;

/// Version of what a training run computes on the actor side (Algorithm 1's episode loop,
/// the methods, the evaluation protocol): raised whenever a change makes the same settings
/// train or evaluate differently, so that stored results are recognised as stale
/// (`reproduce`'s settings digest). 2: the final evaluation drives held-out scenarios of its
/// own, apart from the periodic evaluations, and a collision on the goal step is a failure.
pub const ACTOR_VERSION: u32 = 2;

pub use episode::{
    AbortedState, Brain, EpisodeOutcome, EpisodeRunner, Evaluation, LATE_ABORT_STEPS, ManualReset,
    ResetStep, RunCounters, Scenarios, Step, evaluate, evaluation_episode,
};
pub use error::{ActorError, ConfigFileError};
pub use lnt::{LntConfig, LntStats, ResetAgent, ResetRewardConfig};
pub use local::{LocalBrain, LocalConfig, LocalSummary, RuntimeConfig, train_local};
pub use method::{Method, MethodStrategies, Strategies};
pub use reset_drive::{HandOverLearning, ResetDriveLearning};
