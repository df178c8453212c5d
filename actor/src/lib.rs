//! The actor side of a training run: Algorithm 1's episode state machine over the simulator,
//! the methods and baselines as strategy combinations, a local (single-process) training run
//! that wires the state machine to the learner and the curriculum, the experiment harness,
//! and the transport client over iceoryx2 (with its benchmark) that the distributed runtime
//! uses.
//!
//! ```no_run
//! use actor::{LocalConfig, Method, train_local};
//! let summary = train_local(sim::Task::FourWay, Method::Ours, 600, 1, &LocalConfig::default(), |_| {})?;
//! println!("{} manual resets, success rate {}", summary.counters.manual_resets, summary.success_rate);
//! # Ok::<(), actor::ActorError>(())
//! ```
//!
//! ```
//! use actor::transport::{TransitionPublisher, TransitionSubscriber, TransportSizing};
//! use iceoryx2::prelude::*;
//! let node = NodeBuilder::new().create::<local::Service>().unwrap();
//! let names = proto::ServiceNames::new("doc-example").unwrap();
//! let sizing = TransportSizing::for_actors(1);
//! let mut sub = TransitionSubscriber::open(&node, &names, &sizing).unwrap();
//! let mut publ = TransitionPublisher::open(&node, &names, &sizing, 0).unwrap();
//! publ.publish_with(2, |i, r| r.step = i as u32).unwrap();
//! let mut steps = vec![];
//! sub.drain(|_, recs| steps.extend(recs.iter().map(|r| r.step))).unwrap();
//! assert_eq!(steps, [0, 1]);
//! ```

/// The transport benchmark behind `transport-bench`.
pub mod bench;
/// Plumbing shared by the binaries (one-line errors, exit 2, config files).
pub mod cli;
/// A host-wide monotonic clock.
pub mod clock;
/// What a run records over time (learning curves, novelty maps).
pub mod curves;
/// The episode state machine (forward → abort → to the goal → return) and evaluation.
pub mod episode;
/// The actor crate's errors.
pub mod error;
/// The results figures (PNG) from the runs on disk.
pub mod figures;
/// Leave No Trace's reset agent (the `lnt` baseline).
pub mod lnt;
/// A training run in one process.
pub mod local;
/// Methods as strategy combinations.
pub mod method;
/// Rule-based drives that prime the RND normaliser and fix its novelty unit.
pub mod priming;
/// The experiment harness behind `reproduce`.
pub mod reproduce;
/// The distributed runtime: actor, learner and curriculum processes, and `spawn-actors`.
pub mod runtime;
/// iceoryx2 services of a run: transitions, weights, initial states, wake-up events.
pub mod transport;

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
pub use error::{ActorError, TransportError};
pub use lnt::{LntConfig, LntStats, ResetAgent, ResetRewardConfig};
pub use local::{LocalBrain, LocalConfig, LocalSummary, RuntimeConfig, train_local};
pub use method::{Method, MethodStrategies, Strategies};
