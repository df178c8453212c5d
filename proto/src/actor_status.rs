//! An actor's periodic status (actor → supervisor's live progress).

use iceoryx2::prelude::ZeroCopySend;
use serde::{Deserialize, Serialize};

/// Counters and state of one actor.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ZeroCopySend, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[type_name("proto::ActorStatus")]
pub struct ActorStatus {
    /// Environment steps so far.
    pub steps: u64,
    /// Episodes finished.
    pub episodes: u64,
    /// Manual resets so far.
    pub manual_resets: u64,
    /// Transitions the transport could not deliver (counted, never silent).
    pub dropped_transitions: u64,
    /// Policy weights in use.
    pub policy_version: u64,
    /// Initial-state set in use.
    pub initial_set_version: u64,
    /// `CLOCK_MONOTONIC` nanoseconds of this status.
    pub stamp_ns: u64,
    /// The actor.
    pub actor_id: u16,
    /// Current [`crate::Phase`] code.
    pub phase: u8,
    /// 0 running, 1 waiting for weights, 2 stopping.
    pub state: u8,
    /// Explicit padding, zero.
    pub _reserved: [u8; 4],
}
