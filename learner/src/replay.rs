//! Preallocated ring buffer of fixed-size transitions with seeded uniform sampling into a
//! preallocated batch: no allocation per insert or per sample.
//!
//! The next policy vector is stored as a copy rather than as an index of the following record:
//! with several actors interleaving their transitions, aborted and truncated episodes, and the
//! ring overwriting old records, "the next record" is not the next state, and an index would
//! need a side table of terminal states plus invalidation on overwrite. The copy costs
//! `obs_dim · 4` bytes per record (25.6 MB at 50 000 × 128). The BEV mask is stored for `s`
//! only: the RND predictor trains on states, never on `s'`, so copying the next mask would
//! double by far the largest field for nothing.

use serde::{Deserialize, Serialize};

use crate::Rng;
use crate::config::{NUM_ACTIONS, ReplayConfig};
use crate::error::ReplayError;

/// One transition to insert (borrowed; copied into the ring).
#[derive(Clone, Copy, Debug)]
pub struct Transition<'a> {
    /// Policy observation of `s` (`obs_dim` values).
    pub obs: &'a [f32],
    /// BEV mask of `s` (`bev_len` bytes; empty when the buffer stores none).
    pub bev: &'a [u8],
    /// Action index (0 go, 1 crawl, 2 stop).
    pub action: usize,
    /// Reward.
    pub reward: f32,
    /// Policy observation of `s'`.
    pub next_obs: &'a [f32],
    /// `s'` is terminal (goal, collision): no bootstrap.
    pub done: bool,
    /// The episode was cut by a time limit (or an abort) at `s'`: bootstrap from `s'`.
    pub truncated: bool,
}

/// A sampled mini-batch, allocated once and refilled by [`ReplayBuffer::sample`].
#[derive(Clone, Debug)]
pub struct Batch {
    size: usize,
    obs_dim: usize,
    bev_len: usize,
    /// Ring indices that were drawn.
    pub indices: Vec<usize>,
    /// `[size, obs_dim]` observations of `s`.
    pub obs: Vec<f32>,
    /// `[size, obs_dim]` observations of `s'`.
    pub next_obs: Vec<f32>,
    /// `[size, bev_len]` masks of `s` (empty when built with `bev_len = 0`).
    pub bev: Vec<u8>,
    /// Actions.
    pub action: Vec<u8>,
    /// Rewards.
    pub reward: Vec<f32>,
    /// Terminal flags.
    pub done: Vec<bool>,
    /// Time-limit flags.
    pub truncated: Vec<bool>,
}

impl Batch {
    /// A batch of `size` transitions; `bev_len = 0` skips gathering masks.
    pub fn new(size: usize, obs_dim: usize, bev_len: usize) -> Self {
        Self {
            size,
            obs_dim,
            bev_len,
            indices: vec![0; size],
            obs: vec![0.0; size * obs_dim],
            next_obs: vec![0.0; size * obs_dim],
            bev: vec![0; size * bev_len],
            action: vec![0; size],
            reward: vec![0.0; size],
            done: vec![false; size],
            truncated: vec![false; size],
        }
    }

    /// Number of transitions.
    pub fn size(&self) -> usize {
        self.size
    }

    /// Observation length.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }
}

/// Position of the ring (saved in checkpoints).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct RingState {
    /// Records held.
    pub len: usize,
    /// Next slot to write.
    pub head: usize,
    /// Transitions inserted since creation.
    pub inserted: u64,
}

/// The replay buffer: struct-of-arrays of fixed-size records, preallocated at construction.
#[derive(Clone, Debug)]
pub struct ReplayBuffer {
    capacity: usize,
    obs_dim: usize,
    bev_len: usize,
    ring: RingState,
    pub(crate) obs: Vec<f32>,
    pub(crate) next_obs: Vec<f32>,
    pub(crate) bev: Vec<u8>,
    pub(crate) action: Vec<u8>,
    pub(crate) reward: Vec<f32>,
    pub(crate) done: Vec<u8>,
    pub(crate) truncated: Vec<u8>,
}

impl ReplayBuffer {
    /// Allocates the whole ring (zeroed pages are only touched when written).
    pub fn new(cfg: &ReplayConfig, obs_dim: usize) -> Self {
        let c = cfg.capacity.max(1);
        Self {
            capacity: c,
            obs_dim,
            bev_len: cfg.bev_len,
            ring: RingState {
                len: 0,
                head: 0,
                inserted: 0,
            },
            obs: vec![0.0; c * obs_dim],
            next_obs: vec![0.0; c * obs_dim],
            bev: vec![0; c * cfg.bev_len],
            action: vec![0; c],
            reward: vec![0.0; c],
            done: vec![0; c],
            truncated: vec![0; c],
        }
    }

    /// Records held.
    pub fn len(&self) -> usize {
        self.ring.len
    }

    /// True when nothing was inserted.
    pub fn is_empty(&self) -> bool {
        self.ring.len == 0
    }

    /// Maximum records.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Observation length.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// BEV bytes per record.
    pub fn bev_len(&self) -> usize {
        self.bev_len
    }

    /// Ring position.
    pub fn ring(&self) -> RingState {
        self.ring
    }

    pub(crate) fn set_ring(&mut self, ring: RingState) {
        self.ring = ring;
    }

    /// Copies one transition into the ring, overwriting the oldest when full.
    pub fn insert(&mut self, t: &Transition<'_>) -> Result<(), ReplayError> {
        let check = |field, found: usize, expected| {
            if found == expected {
                Ok(())
            } else {
                Err(ReplayError::FieldLength {
                    field,
                    expected,
                    found,
                })
            }
        };
        check("obs", t.obs.len(), self.obs_dim)?;
        check("next_obs", t.next_obs.len(), self.obs_dim)?;
        // A buffer without masks ignores the one offered (a predictor may keep it instead).
        if self.bev_len > 0 {
            check("bev", t.bev.len(), self.bev_len)?;
        }
        if t.action >= NUM_ACTIONS {
            return Err(ReplayError::BadAction(t.action));
        }
        if !t.reward.is_finite() {
            return Err(ReplayError::NonFinite("reward"));
        }
        if !t.obs.iter().all(|x| x.is_finite()) {
            return Err(ReplayError::NonFinite("obs"));
        }
        if !t.next_obs.iter().all(|x| x.is_finite()) {
            return Err(ReplayError::NonFinite("next_obs"));
        }
        let i = self.ring.head;
        let (d, l) = (self.obs_dim, self.bev_len);
        self.obs[i * d..(i + 1) * d].copy_from_slice(t.obs);
        self.next_obs[i * d..(i + 1) * d].copy_from_slice(t.next_obs);
        if l > 0 {
            self.bev[i * l..(i + 1) * l].copy_from_slice(t.bev);
        }
        // In range: checked against NUM_ACTIONS above.
        self.action[i] = t.action as u8;
        self.reward[i] = t.reward;
        self.done[i] = u8::from(t.done);
        self.truncated[i] = u8::from(t.truncated);
        self.ring.head = (i + 1) % self.capacity;
        self.ring.len = (self.ring.len + 1).min(self.capacity);
        self.ring.inserted += 1;
        Ok(())
    }

    /// Fills `batch` with `batch.size()` records drawn uniformly with replacement.
    pub fn sample(&self, rng: &mut Rng, batch: &mut Batch) -> Result<(), ReplayError> {
        if self.ring.len == 0 {
            return Err(ReplayError::Empty);
        }
        if batch.obs_dim != self.obs_dim || (batch.bev_len != 0 && batch.bev_len != self.bev_len) {
            return Err(ReplayError::BatchShape {
                batch_obs: batch.obs_dim,
                batch_bev: batch.bev_len,
                obs: self.obs_dim,
                bev: self.bev_len,
            });
        }
        let (d, l) = (self.obs_dim, batch.bev_len);
        let n = self.ring.len as u64;
        for k in 0..batch.size {
            // `below(n) < n <= capacity`, so it fits a usize.
            let i = rng.below(n) as usize;
            batch.indices[k] = i;
            batch.obs[k * d..(k + 1) * d].copy_from_slice(&self.obs[i * d..(i + 1) * d]);
            batch.next_obs[k * d..(k + 1) * d].copy_from_slice(&self.next_obs[i * d..(i + 1) * d]);
            if l > 0 {
                batch.bev[k * l..(k + 1) * l].copy_from_slice(&self.bev[i * l..(i + 1) * l]);
            }
            batch.action[k] = self.action[i];
            batch.reward[k] = self.reward[i];
            batch.done[k] = self.done[i] != 0;
            batch.truncated[k] = self.truncated[i] != 0;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tr<'a>(obs: &'a [f32], next: &'a [f32], bev: &'a [u8], a: usize) -> Transition<'a> {
        Transition {
            obs,
            bev,
            action: a,
            reward: obs[0],
            next_obs: next,
            done: a == 2,
            truncated: a == 1,
        }
    }

    #[test]
    fn ring_overwrites_oldest_and_samples_what_was_stored() -> Result<(), ReplayError> {
        let mut rb = ReplayBuffer::new(
            &ReplayConfig {
                capacity: 4,
                bev_len: 2,
            },
            3,
        );
        for k in 0..6u8 {
            let o = [f32::from(k), 0.0, 1.0];
            let n = [f32::from(k) + 0.5, 0.0, 1.0];
            rb.insert(&tr(&o, &n, &[k, k], usize::from(k % 3)))?;
        }
        assert_eq!(rb.len(), 4);
        assert_eq!(rb.ring().head, 2);
        let mut b = Batch::new(64, 3, 2);
        let mut rng = Rng::new(0);
        rb.sample(&mut rng, &mut b)?;
        for k in 0..64 {
            let v = b.obs[k * 3];
            assert!((2.0..=5.0).contains(&v), "oldest two were overwritten");
            assert_eq!(b.next_obs[k * 3], v + 0.5);
            assert_eq!(f32::from(b.bev[k * 2]), v);
            assert_eq!(b.reward[k], v);
            let a = (v as usize) % 3;
            assert_eq!(usize::from(b.action[k]), a);
            assert_eq!(b.done[k], a == 2);
            assert_eq!(b.truncated[k], a == 1);
        }
        Ok(())
    }

    #[test]
    fn sampling_is_seeded_and_inputs_are_checked() -> Result<(), ReplayError> {
        let mut rb = ReplayBuffer::new(
            &ReplayConfig {
                capacity: 100,
                bev_len: 0,
            },
            1,
        );
        let mut b1 = Batch::new(8, 1, 0);
        assert_eq!(
            rb.sample(&mut Rng::new(1), &mut b1),
            Err(ReplayError::Empty)
        );
        for k in 0..50 {
            let o = [k as f32];
            rb.insert(&tr(&o, &o, &[], 0))?;
        }
        let mut b2 = Batch::new(8, 1, 0);
        rb.sample(&mut Rng::new(9), &mut b1)?;
        rb.sample(&mut Rng::new(9), &mut b2)?;
        assert_eq!(b1.indices, b2.indices);
        let o = [1.0f32];
        assert!(matches!(
            rb.insert(&tr(&o, &o, &[], 3)),
            Err(ReplayError::BadAction(3))
        ));
        let nan = [f32::NAN];
        assert_eq!(
            rb.insert(&tr(&o, &nan, &[], 0)),
            Err(ReplayError::NonFinite("next_obs"))
        );
        let two = [1.0f32, 2.0];
        assert!(matches!(
            rb.insert(&tr(&two, &o, &[], 0)),
            Err(ReplayError::FieldLength { .. })
        ));
        Ok(())
    }
}
