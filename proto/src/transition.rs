//! The transition record (actor → learner and curriculum daemon): fixed size, `#[repr(C)]`,
//! no pointers, no implicit padding, written in place into shared memory.

use iceoryx2::prelude::ZeroCopySend;

use crate::layout::{BEV_LEN, POLICY_OBS_LEN};

/// Which part of Algorithm 1 produced a transition.
#[repr(u8)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Phase {
    /// The learning policy drives toward the goal.
    Forward = 0,
    /// The rule-based agent drives on to the goal after an abort or a forward time-out: on
    /// the reset-state stream a state for the curriculum's reset buffers; on the forward
    /// stream a transition for SAC's replay only, never for the RND predictor (the
    /// `learn-from-reset-drive`, `hand-over-failure-reward` and `bootstrap-aborts` settings).
    ResetToGoal = 1,
    /// The rule-based agent drives back to the next initial state.
    Return = 2,
}

impl Phase {
    /// The phase from its two-bit code.
    pub const fn from_bits(bits: u8) -> Option<Phase> {
        match bits {
            0 => Some(Phase::Forward),
            1 => Some(Phase::ResetToGoal),
            2 => Some(Phase::Return),
            _ => None,
        }
    }
}

/// Phase (bits 0–1) and end-of-step flags of a transition.
#[repr(C)]
#[derive(Clone, Copy, Default, PartialEq, Eq, Hash, ZeroCopySend)]
pub struct TransitionFlags(pub u8);

impl TransitionFlags {
    const PHASE_MASK: u8 = 0b11;
    /// The episode (or phase) ended in a terminal state.
    pub const DONE: u8 = 1 << 2;
    /// The phase's step limit ended it (not terminal).
    pub const TRUNCATED: u8 = 1 << 3;
    /// The novelty rule aborted the episode at this step.
    pub const ABORT: u8 = 1 << 4;
    /// The ego collided at this step.
    pub const COLLISION: u8 = 1 << 5;

    /// Flags of a step in `phase` with the given bits (`DONE | ABORT`, …).
    pub const fn new(phase: Phase, bits: u8) -> TransitionFlags {
        TransitionFlags((phase as u8) | (bits & !Self::PHASE_MASK))
    }

    /// The phase; `None` for a corrupt code.
    pub const fn phase(self) -> Option<Phase> {
        Phase::from_bits(self.0 & Self::PHASE_MASK)
    }

    /// Whether every bit of `bits` is set.
    pub const fn contains(self, bits: u8) -> bool {
        self.0 & bits == bits
    }

    /// Terminal state reached.
    pub const fn done(self) -> bool {
        self.contains(Self::DONE)
    }

    /// Time limit reached.
    pub const fn truncated(self) -> bool {
        self.contains(Self::TRUNCATED)
    }

    /// Aborted by the novelty rule.
    pub const fn abort(self) -> bool {
        self.contains(Self::ABORT)
    }

    /// Collision at this step.
    pub const fn collision(self) -> bool {
        self.contains(Self::COLLISION)
    }
}

impl std::fmt::Debug for TransitionFlags {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TransitionFlags")
            .field("phase", &self.phase())
            .field("done", &self.done())
            .field("truncated", &self.truncated())
            .field("abort", &self.abort())
            .field("collision", &self.collision())
            .finish()
    }
}

/// One environment step `(s, a, r, s')` plus the BEV mask of `s` (RND trains on `s` only).
///
/// Field order puts the small scalars between the two policy vectors and the mask so that the
/// struct has no implicit padding (`_reserved` is explicit and always zero): every byte is
/// initialised, and the layout is pinned by [`crate::layout_hash()`].
#[repr(C)]
#[derive(Clone, PartialEq, ZeroCopySend)]
#[type_name("proto::Transition")]
pub struct Transition {
    /// Policy vector of `s`.
    pub obs: [f32; POLICY_OBS_LEN],
    /// Policy vector of `s'`.
    pub next_obs: [f32; POLICY_OBS_LEN],
    /// Reward of the step.
    pub reward: f32,
    /// Step index within the episode (or phase).
    pub step: u32,
    /// Episode id, unique per actor.
    pub episode_id: u64,
    /// Version of the policy weights that chose the action.
    pub policy_version: u64,
    /// `CLOCK_MONOTONIC` nanoseconds when the actor wrote the record (host-wide clock).
    pub stamp_ns: u64,
    /// The actor that produced it.
    pub actor_id: u16,
    /// The initial state the episode started from.
    pub initial_state: u16,
    /// Action index (`sim::Action as u8`).
    pub action: u8,
    /// Phase and end-of-step flags.
    pub flags: TransitionFlags,
    /// Explicit padding, zero.
    pub _reserved: [u8; 2],
    /// BEV mask of `s`, HWC, `BEV_LEN` bytes.
    pub bev: [u8; BEV_LEN],
}

impl Transition {
    /// An all-zero record (a valid value: every field is plain numbers).
    pub const ZERO: Transition = Transition {
        obs: [0.0; POLICY_OBS_LEN],
        next_obs: [0.0; POLICY_OBS_LEN],
        reward: 0.0,
        step: 0,
        episode_id: 0,
        policy_version: 0,
        stamp_ns: 0,
        actor_id: 0,
        initial_state: 0,
        action: 0,
        flags: TransitionFlags(0),
        _reserved: [0; 2],
        bev: [0; BEV_LEN],
    };

    /// A boxed all-zero record (keeps 29 KB off the stack).
    pub fn boxed_zero() -> Box<Transition> {
        Box::new(Transition::ZERO)
    }
}

impl Default for Transition {
    fn default() -> Self {
        Transition::ZERO
    }
}

impl std::fmt::Debug for Transition {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Transition")
            .field("actor_id", &self.actor_id)
            .field("episode_id", &self.episode_id)
            .field("initial_state", &self.initial_state)
            .field("step", &self.step)
            .field("action", &self.action)
            .field("reward", &self.reward)
            .field("flags", &self.flags)
            .field("policy_version", &self.policy_version)
            .field("stamp_ns", &self.stamp_ns)
            .finish_non_exhaustive()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn size_and_align_have_no_implicit_padding() {
        let fields = 2 * POLICY_OBS_LEN * 4 + 4 + 4 + 8 + 8 + 8 + 2 + 2 + 1 + 1 + 2 + BEV_LEN;
        assert_eq!(std::mem::size_of::<Transition>(), fields);
        assert_eq!(std::mem::align_of::<Transition>(), 8);
        assert_eq!(std::mem::size_of::<Transition>(), 29_288);
    }

    #[test]
    fn flags_pack_phase_and_bits() {
        let f = TransitionFlags::new(
            Phase::Return,
            TransitionFlags::DONE | TransitionFlags::COLLISION,
        );
        assert_eq!(f.phase(), Some(Phase::Return));
        assert!(f.done() && f.collision() && !f.abort() && !f.truncated());
        // Phase bits given in `bits` are ignored, not mixed in.
        let g = TransitionFlags::new(Phase::Forward, 0b11 | TransitionFlags::ABORT);
        assert_eq!(g.phase(), Some(Phase::Forward));
        assert!(g.abort());
        assert_eq!(TransitionFlags(3).phase(), None);
    }
}
