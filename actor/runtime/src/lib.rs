//! The distributed runtime: learner, curriculum daemon and actor processes over iceoryx2,
//! and the `spawn-actors` supervisor that starts, watches and restarts them.
//!
//! ```text
//!                    ┌──────────── spawn-actors (supervisor) ────────────┐
//!                    │ starts/restarts children, progress, summary.json  │
//!                    └───────────────────────────────────────────────────┘
//!  actor 0..N-1 ──forward transitions (zero-copy batches)──▶ learner (SAC + RND predictor)
//!     ▲   │                                                     │
//!     │   └──reset-phase states──▶ curriculum daemon ◀──────────┤ predictor weights
//!     │                                 │                       │
//!     └──── informative set (latest) ───┘   policy weights, status + credit (latest)
//! ```

/// The actor process and its remote brain.
pub mod actor_proc;
/// An actor process's books of its forward records across learner restarts.
mod books;
/// Actor hosts joined over the network (both sides of the bridge).
pub mod bridge;
/// The supervisors' child processes: start, stop, reap.
pub(crate) mod children;
/// The `spawn-actors` command line.
pub mod cli;
/// The curriculum daemon.
pub mod curriculum_proc;
/// Per-actor episode logs (exact counts under crashes).
pub mod episode_log;
/// The runtime's errors.
pub mod error;
/// The learner process.
pub mod learner_proc;
/// Disk room kept for the run's last files.
pub mod reserve;
/// The run folder's exclusive lock.
pub mod run_lock;
/// SIGINT/SIGTERM as a polled flag.
pub mod signals;
/// The run manifest every process reads.
pub mod spec;
/// Run summaries, books and the ingest result.
pub mod summary;
/// The `spawn-actors` supervisor.
pub mod supervisor;

pub use actor_proc::{ActorReport, RemoteBrain, run_actor};
pub use children::MAX_RESTARTS;
pub use curriculum_proc::{CurriculumReport, run_curriculum};
pub use error::RuntimeError;
pub use learner_proc::{LearnerReport, run_learner};
pub use run_lock::RunLock;
pub use spec::RunSpec;
pub use summary::{Accounting, IngestResult, SpawnSummary, ingest_result};
pub use supervisor::{SpawnOptions, prepare, spawn_actors};
