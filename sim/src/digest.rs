//! A digest of a trajectory as a caller of the environment sees it: per step the action,
//! the reward, the events, the end flags and the policy vector, hashed with 64-bit FNV-1a
//! over their little-endian bytes. Simple enough to recompute in any language (the Python
//! package's tests do), so that a trajectory driven through a binding can be compared with
//! `sim drive` on the same seed.

use crate::events::{Command, StepResult};

const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const FNV_PRIME: u64 = 0x0000_0100_0000_01b3;

/// Running FNV-1a digest of a trajectory.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TrajectoryDigest(u64);

impl Default for TrajectoryDigest {
    fn default() -> Self {
        Self(FNV_OFFSET)
    }
}

impl TrajectoryDigest {
    /// An empty trajectory's digest.
    pub fn new() -> Self {
        Self::default()
    }

    #[inline]
    fn bytes(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(FNV_PRIME);
        }
    }

    /// Adds one step: `[command u8, reward f32, events u8, terminated u8, truncated u8]`
    /// followed by the policy vector written after the step (f32 each), all little-endian;
    /// the command byte is the action's index, or 3 for backing up ([`Command::code`]).
    pub fn push(&mut self, command: impl Into<Command>, r: &StepResult, policy_obs: &[f32]) {
        self.bytes(&[command.into().code()]);
        self.bytes(&r.reward.to_le_bytes());
        self.bytes(&[r.events.bits(), r.done as u8, r.truncated as u8]);
        for x in policy_obs {
            self.bytes(&x.to_le_bytes());
        }
    }

    /// The digest so far.
    pub fn value(self) -> u64 {
        self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::events::{Action, Events};

    #[test]
    fn is_fnv1a_over_the_documented_bytes() {
        // FNV-1a 64 of the empty input and of "a" (published test vectors).
        assert_eq!(TrajectoryDigest::new().value(), 0xcbf2_9ce4_8422_2325);
        let mut d = TrajectoryDigest::new();
        d.bytes(b"a");
        assert_eq!(d.value(), 0xaf63_dc4c_8601_ec8c);
        // A step changes it, and every field counts.
        let r = StepResult {
            reward: 0.5,
            events: Events::GOAL,
            done: true,
            truncated: false,
        };
        let mut a = TrajectoryDigest::new();
        a.push(Action::Go, &r, &[1.0, 2.0]);
        let mut b = TrajectoryDigest::new();
        b.push(Action::Crawl, &r, &[1.0, 2.0]);
        let mut c = TrajectoryDigest::new();
        c.push(Action::Go, &r, &[1.0, 2.5]);
        assert_ne!(a, b);
        assert_ne!(a, c);
        assert_ne!(a, TrajectoryDigest::new());
    }
}
