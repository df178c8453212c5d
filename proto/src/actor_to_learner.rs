//! Hot-path batches of transitions (actors → learner, curriculum daemon).
//!
//! The transport sends `[Transition]` slices with a [`BatchHeader`] user header: the slice is
//! as long as the batch actually is, so a partial batch at an episode's end moves no dead
//! bytes. [`TransitionBatch`] is the fixed-array alternative the transport benchmark compares.

use iceoryx2::prelude::ZeroCopySend;

use crate::handshake::Handshake;
use crate::transition::Transition;

/// Records per fixed-array batch ([`TransitionBatch`]).
pub const BATCH_K: usize = 16;

/// User header of a transition sample.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ZeroCopySend)]
#[type_name("proto::BatchHeader")]
pub struct BatchHeader {
    /// The writer's protocol version and layout hash.
    pub handshake: Handshake,
    /// Per-publisher batch sequence number, from 0 without gaps: a gap at the subscriber is
    /// a batch the subscriber lost.
    pub seq: u64,
    /// `CLOCK_MONOTONIC` nanoseconds at send.
    pub stamp_ns: u64,
    /// Records in the payload.
    pub count: u32,
    /// The publishing actor.
    pub actor_id: u16,
    /// Which process of that actor (1 for the first, +1 per restart): a restarted actor's
    /// sequence starts again at 0.
    pub incarnation: u16,
}

/// A fixed-size batch of up to [`BATCH_K`] records (`count` of them valid).
#[repr(C)]
#[derive(Clone, Debug, ZeroCopySend)]
#[type_name("proto::TransitionBatch")]
pub struct TransitionBatch {
    /// Valid records at the front of `records`.
    pub count: u32,
    /// Explicit padding, zero.
    pub _reserved: u32,
    /// The records.
    pub records: [Transition; BATCH_K],
}

impl TransitionBatch {
    /// The valid records.
    pub fn valid(&self) -> &[Transition] {
        let n = (self.count as usize).min(BATCH_K);
        &self.records[..n]
    }
}
