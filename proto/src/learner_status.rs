//! The learner's status (learner → actors, supervisor), latest value: progress counters and,
//! per actor, how many batches of its current process the learner has fully processed —
//! the credit an actor in lossless mode waits for before it sends more.

use iceoryx2::prelude::ZeroCopySend;

use crate::handshake::Handshake;

/// Most actors one run can have (the credit table's length).
pub const MAX_ACTORS: usize = 64;

/// Progress and credit of the learner.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, ZeroCopySend)]
#[type_name("proto::LearnerStatus")]
pub struct LearnerStatus {
    /// The writer's protocol version and layout hash.
    pub handshake: Handshake,
    /// Identifies the learner process (changes when it is restarted).
    pub incarnation: u64,
    /// SAC updates so far (carried over a restart from a checkpoint).
    pub updates: u64,
    /// RND predictor updates so far.
    pub predictor_updates: u64,
    /// Forward transitions received by this process.
    pub received: u64,
    /// Transitions missing from the actors' batch sequences (lost before the learner saw them).
    pub lost: u64,
    /// Transitions in replay.
    pub replay_len: u64,
    /// Version of the newest published policy.
    pub policy_version: u64,
    /// `CLOCK_MONOTONIC` nanoseconds of this status.
    pub stamp_ns: u64,
    /// Per actor id: batches of process `acked_incarnation[id]` processed (its next expected
    /// batch sequence number).
    pub acked: [u64; MAX_ACTORS],
    /// Per actor id: the incarnation `acked` refers to (0: none seen yet).
    pub acked_incarnation: [u16; MAX_ACTORS],
}

impl LearnerStatus {
    /// Credit actor `id` (process `incarnation`) has been granted: `Some(batches processed)`
    /// once the learner has seen that process, else `None`.
    pub fn acked_for(&self, id: u16, incarnation: u16) -> Option<u64> {
        let i = usize::from(id);
        (i < MAX_ACTORS && self.acked_incarnation[i] == incarnation && incarnation != 0)
            .then(|| self.acked[i])
    }
}

impl Default for LearnerStatus {
    fn default() -> Self {
        LearnerStatus {
            handshake: Handshake::CURRENT,
            incarnation: 0,
            updates: 0,
            predictor_updates: 0,
            received: 0,
            lost: 0,
            replay_len: 0,
            policy_version: 0,
            stamp_ns: 0,
            acked: [0; MAX_ACTORS],
            acked_incarnation: [0; MAX_ACTORS],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn credit_is_per_process() {
        let mut s = LearnerStatus::default();
        assert_eq!(s.acked_for(3, 1), None);
        s.acked[3] = 7;
        s.acked_incarnation[3] = 1;
        assert_eq!(s.acked_for(3, 1), Some(7));
        assert_eq!(s.acked_for(3, 2), None, "a restarted actor starts over");
        assert_eq!(s.acked_for(200, 1), None, "out-of-range ids have no credit");
        assert_eq!(std::mem::size_of::<LearnerStatus>() % 8, 0);
    }
}
