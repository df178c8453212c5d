//! Every type that crosses a process boundary in a training run, or is written to disk and
//! read back.
//!
//! Hot-path payloads are `#[repr(C)]`, fixed-size, pointer-free [`ZeroCopySend`] types written
//! in place into iceoryx2 shared memory; each service carries a [`Handshake`] (protocol
//! version + [`layout_hash()`]) so a peer from another build fails with a typed error. Control
//! plane messages are serde types encoded only through [`codec`]. Run files (manifest,
//! reports, summaries, logs, run records) are serde types read and written only through
//! [`json_file`]; the two weight blobs' headers are [`weight_blob`]'s.
//!
//! ```
//! use proto::{ServiceNames, Transition, TransitionFlags, Phase, codec};
//! let names = ServiceNames::new("demo-1").unwrap();
//! assert_eq!(names.transitions(), "demo-1/transitions");
//! let mut t = Transition::boxed_zero();
//! t.flags = TransitionFlags::new(Phase::Forward, TransitionFlags::DONE);
//! let bytes = codec::encode(&*t).unwrap();
//! let back: Transition = codec::decode(&bytes).unwrap();
//! assert!(back.flags.done());
//! ```
//!
//! [`ZeroCopySend`]: iceoryx2::prelude::ZeroCopySend

/// Transition batches (actor → learner): header, fixed-array variant.
pub mod actor_to_learner;
/// The one encode/decode pair (bincode via serde).
pub mod codec;
/// The informative initial-state set (curriculum daemon → actors).
pub mod curriculum_to_actor;
/// Learning curves of a run: per-episode points, evaluations, novelty maps.
pub mod curves;
/// What the state machine ended an episode with; episode records (actor → supervisor, one
/// JSON line per episode).
pub mod episode_summary;
/// Error types.
pub mod error;
/// What an evaluation measured.
pub mod evaluation;
/// Protocol version and the per-sample handshake.
pub mod handshake;
/// Reading and writing run files: typed JSON, atomic writes.
pub mod json_file;
/// Size constants shared with the simulator.
pub mod layout;
/// The layout hash over every payload's size, alignment and field offsets.
pub mod layout_hash;
/// Learner status: progress and per-actor flow-control credit (learner → actors, supervisor).
pub mod learner_status;
/// Weight blob header (learner → actors).
pub mod learner_to_actor;
/// Messages between hosts: the join, batches, latest values, an actor host's books.
pub mod remote;
/// What each process leaves when it ends (actor, learner, curriculum reports).
pub mod reports;
/// Run configuration and manifest (serde).
pub mod run_config;
/// The line-per-event logs of a run folder and `pids.json`.
pub mod run_logs;
/// A local run's summary and `reproduce`'s per-run record.
pub mod run_record;
/// `spawn-actors`' `summary.json` and the ingest benchmark's result.
pub mod run_summary;
/// Per-run service names and run-id validation.
pub mod service_names;
/// The transition record and its flags.
pub mod transition;
/// serde for the transition record.
mod transition_serde;
/// Headers and magics of the policy and RND weight blobs.
pub mod weight_blob;

pub use actor_to_learner::{BATCH_K, BatchHeader, TransitionBatch};
/// The five tasks, defined once for the simulator and the records alike.
pub use av_task::{Task, UnknownTask};
pub use curriculum_to_actor::InitialStateSet;
pub use curves::{CurriculumPoint, Curves, EpisodePoint, EvalPoint, NoveltyMap, NoveltyState};
pub use episode_summary::{EpisodeOutcome, EpisodeRecord, LATE_ABORT_STEPS, ManualReset};
pub use error::{CodecError, HandshakeError, InitialStateSetError, RunConfigError, RunIdError};
pub use evaluation::Evaluation;
pub use handshake::{Handshake, PROTOCOL_VERSION};
pub use json_file::FileError;
pub use layout::{BEV_CHANNELS, BEV_LEN, BEV_SIZE, MAX_INITIAL_STATES, POLICY_OBS_LEN};
pub use layout_hash::{LAYOUT_HASH, layout_description, layout_hash};
pub use learner_status::{LearnerStatus, MAX_ACTORS};
pub use learner_to_actor::WeightBlobHeader;
pub use reports::{ActorReport, CurriculumReport, LearnerReport, SourceStats};
pub use run_config::{
    ActorEntry, LearnerMode, Method, RunConfig, RunKind, RunManifest, UnknownMethod,
};
pub use run_logs::{ChildPid, CurriculumLine, LearnerMetricsLine, LocalEpisodeLine, ProgressLine};
pub use run_record::{LntStats, LocalSummary, RunCounters, RunRecord};
pub use run_summary::{Accounting, HostBooks, IngestResult, Segment, SpawnSummary};
pub use service_names::{MAX_RUN_ID_LEN, RunId, ServiceNames};
pub use transition::{Phase, Transition, TransitionFlags};
pub use weight_blob::{BlobHeaderError, PolicyBlobHeader, RndBlobHeader};
