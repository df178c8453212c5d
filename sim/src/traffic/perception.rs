//! What surrounding drivers see of the ego: its recent states, so that a driver with a
//! reaction time of `k` steps responds to where the ego was `k` steps ago.

use crate::math::Real;

/// Longest reaction time that can be represented, in steps.
pub const MAX_REACTION_STEPS: usize = 15;
const LEN: usize = MAX_REACTION_STEPS + 1;

/// The ego as a surrounding driver sees it: its route, arc length and speed.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EgoSeen {
    /// Index of the ego's route in the task's path list.
    pub path: usize,
    /// Arc length of its centre on that route.
    pub s: Real,
    /// Speed.
    pub v: Real,
}

/// A ring of the ego's last states, newest at `head` (fixed size, no allocation).
#[derive(Clone, Copy, Debug, Default)]
pub struct EgoTrack {
    ring: [EgoSeen; LEN],
    head: usize,
}

impl EgoTrack {
    /// Forgets the past: the ego has always been at `now` (after a teleport).
    pub fn reset(&mut self, now: EgoSeen) {
        self.ring = [now; LEN];
        self.head = 0;
    }

    /// Records the ego's state after a step.
    pub fn push(&mut self, now: EgoSeen) {
        self.head = (self.head + 1) % LEN;
        self.ring[self.head] = now;
    }

    /// The ego as it was `steps` steps ago (at most [`MAX_REACTION_STEPS`]).
    #[inline]
    pub fn ago(&self, steps: usize) -> EgoSeen {
        let k = steps.min(MAX_REACTION_STEPS);
        self.ring[(self.head + LEN - k) % LEN]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delayed_states_come_back_in_order() {
        let at = |s: Real| EgoSeen { path: 0, s, v: 1.0 };
        let mut t = EgoTrack::default();
        t.reset(at(0.0));
        assert_eq!(t.ago(5).s, 0.0);
        for k in 1..=40 {
            t.push(at(k as Real));
        }
        assert_eq!(t.ago(0).s, 40.0);
        assert_eq!(t.ago(7).s, 33.0);
        assert_eq!(t.ago(MAX_REACTION_STEPS).s, 25.0);
        assert_eq!(t.ago(99).s, 25.0, "clamped to the longest reaction time");
    }
}
