//! Every type that crosses a process boundary in a training run.
//!
//! Hot-path payloads are `#[repr(C)]`, fixed-size, pointer-free [`ZeroCopySend`] types written
//! in place into iceoryx2 shared memory; each service carries a [`Handshake`] (protocol
//! version + [`layout_hash`]) so a peer from another build fails with a typed error. Control
//! plane messages are serde types encoded only through [`codec`].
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
/// Episode records (actor → supervisor, one JSON line per episode).
pub mod episode_summary;
/// Error types.
pub mod error;
/// Protocol version and the per-sample handshake.
pub mod handshake;
/// Size constants shared with the simulator.
pub mod layout;
/// The layout hash over every payload's size, alignment and field offsets.
pub mod layout_hash;
/// Learner status: progress and per-actor flow-control credit (learner → actors, supervisor).
pub mod learner_status;
/// Weight blob header (learner → actors).
pub mod learner_to_actor;
/// Run configuration and manifest (serde).
pub mod run_config;
/// Per-run service names and run-id validation.
pub mod service_names;
/// The transition record and its flags.
pub mod transition;
/// serde for the transition record.
mod transition_serde;

pub use actor_to_learner::{BATCH_K, BatchHeader, TransitionBatch};
pub use curriculum_to_actor::InitialStateSet;
pub use episode_summary::EpisodeRecord;
pub use error::{CodecError, HandshakeError, InitialStateSetError, RunIdError};
pub use handshake::{Handshake, PROTOCOL_VERSION};
pub use layout::{BEV_CHANNELS, BEV_LEN, BEV_SIZE, MAX_INITIAL_STATES, POLICY_OBS_LEN};
pub use layout_hash::{LAYOUT_HASH, layout_description, layout_hash};
pub use learner_status::{LearnerStatus, MAX_ACTORS};
pub use learner_to_actor::WeightBlobHeader;
pub use run_config::{ActorEntry, LearnerMode, Method, RunConfig, RunManifest, UnknownMethod};
pub use service_names::{MAX_RUN_ID_LEN, RunId, ServiceNames};
pub use transition::{Phase, Transition, TransitionFlags};
