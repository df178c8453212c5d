//! The actor side of a training run: Algorithm 1's episode state machine over the simulator,
//! the methods and baselines as strategy combinations, and a local (single-process) training
//! run that wires the state machine to the learner and the curriculum.
//!
//! ```no_run
//! use actor::{LocalConfig, Method, train_local};
//! let summary = train_local(sim::Task::FourWay, Method::Ours, 600, 1, &LocalConfig::default(), |_| {})?;
//! println!("{} manual resets, success rate {}", summary.counters.manual_resets, summary.success_rate);
//! # Ok::<(), actor::ActorError>(())
//! ```

/// The episode state machine (forward → abort → to the goal → return) and evaluation.
pub mod episode;
/// The actor crate's errors.
pub mod error;
/// A training run in one process.
pub mod local;
/// Methods as strategy combinations.
pub mod method;
/// The experiment harness behind `reproduce`.
pub mod reproduce;

pub use episode::{Brain, EpisodeOutcome, EpisodeRunner, ManualReset, RunCounters, evaluate};
pub use error::ActorError;
pub use local::{LocalBrain, LocalConfig, LocalSummary, train_local};
pub use method::{Method, Strategies};
