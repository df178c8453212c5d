//! The predictor's training buffer: a ring of forward-phase BEV states, each stored with its
//! target features `f(s)` and the normaliser epoch they were computed under. The target
//! network never changes but its input, the normalised state, does until the normaliser
//! freezes: a cached `f(s)` is used only while its epoch is current, otherwise recomputed
//! (and cached again) by [`crate::Trainer::step`]. After the freeze training runs only the
//! predictor.
//!
//! Inserting here is the only way a state reaches the input normaliser or a training batch;
//! reset-phase states go to [`crate::ResetBuffers`], which takes the network by shared
//! reference and is not accepted by [`crate::Trainer`].

use crate::error::{Error, Result};
use crate::rnd::Rnd;
use crate::rnd::layout::FEATURES;

/// Ring buffer of forward-phase states and their cached target features.
#[derive(Debug)]
pub struct ForwardBuffer {
    channels: usize,
    bev_len: usize,
    capacity: usize,
    len: usize,
    next: usize,
    inserted: u64,
    bevs: Vec<u8>,
    targets: Vec<f32>,
    /// normaliser epoch ([`Rnd::normaliser_epoch`]) each cached target was computed under
    epochs: Vec<u64>,
}

impl ForwardBuffer {
    /// An empty buffer for `rnd`'s BEV size holding up to `capacity` states (allocated now).
    pub fn new(rnd: &Rnd, capacity: usize) -> Result<Self> {
        if capacity == 0 {
            return Err(Error::Config(
                "forward buffer capacity must be at least 1".into(),
            ));
        }
        Ok(Self {
            channels: rnd.channels(),
            bev_len: rnd.bev_len(),
            capacity,
            len: 0,
            next: 0,
            inserted: 0,
            bevs: vec![0; capacity * rnd.bev_len()],
            targets: vec![0.0; capacity * FEATURES],
            epochs: vec![0; capacity],
        })
    }

    /// Inserts one forward-phase state: updates the input normaliser with it, computes and
    /// caches `f(s)`, and overwrites the oldest state once full.
    pub fn push(&mut self, rnd: &mut Rnd, bev: &[u8]) -> Result<()> {
        self.check(rnd)?;
        rnd.check_bev(bev)?;
        rnd.observe_forward_state(bev);
        let slot = self.next;
        rnd.target_features(
            bev,
            &mut self.targets[slot * FEATURES..(slot + 1) * FEATURES],
        )?;
        self.bevs[slot * self.bev_len..(slot + 1) * self.bev_len].copy_from_slice(bev);
        self.epochs[slot] = rnd.normaliser_epoch();
        self.advance(1);
        Ok(())
    }

    /// Inserts states stored back to back in `bevs` (normaliser updated with each, then the
    /// targets computed as one batch across the threads).
    pub fn push_batch(&mut self, rnd: &mut Rnd, bevs: &[u8]) -> Result<()> {
        self.check(rnd)?;
        if !bevs.len().is_multiple_of(self.bev_len) {
            return Err(Error::BevSize {
                expected: bevs.len() / self.bev_len * self.bev_len,
                got: bevs.len(),
                channels: self.channels,
            });
        }
        let n = bevs.len() / self.bev_len;
        for bev in bevs.chunks_exact(self.bev_len) {
            rnd.observe_forward_state(bev);
        }
        // Newest `capacity` states only; written in at most two contiguous runs of slots.
        let skip = n.saturating_sub(self.capacity);
        self.advance(skip);
        let mut rest = &bevs[skip * self.bev_len..];
        while !rest.is_empty() {
            let slot = self.next;
            let run = (rest.len() / self.bev_len).min(self.capacity - slot);
            let (now, later) = rest.split_at(run * self.bev_len);
            rnd.target_features_batch(
                now,
                &mut self.targets[slot * FEATURES..(slot + run) * FEATURES],
            )?;
            self.bevs[slot * self.bev_len..(slot + run) * self.bev_len].copy_from_slice(now);
            self.epochs[slot..slot + run].fill(rnd.normaliser_epoch());
            self.advance(run);
            rest = later;
        }
        Ok(())
    }

    fn advance(&mut self, n: usize) {
        self.inserted += n as u64;
        self.next = (self.next + n) % self.capacity;
        self.len = (self.len + n).min(self.capacity);
    }

    fn check(&self, rnd: &Rnd) -> Result<()> {
        if rnd.channels() != self.channels {
            return Err(Error::ChannelMismatch {
                buffer: self.channels,
                network: rnd.channels(),
            });
        }
        Ok(())
    }

    /// States held.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether no state is held.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Most states held.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// States inserted since creation (including overwritten ones).
    pub fn total_inserted(&self) -> u64 {
        self.inserted
    }

    /// BEV channel count.
    pub fn channels(&self) -> usize {
        self.channels
    }

    /// State `i` (`i < len`), its cached target features and the normaliser epoch they were
    /// computed under.
    pub(crate) fn entry(&self, i: usize) -> (&[u8], &[f32], u64) {
        (
            &self.bevs[i * self.bev_len..(i + 1) * self.bev_len],
            &self.targets[i * FEATURES..(i + 1) * FEATURES],
            self.epochs[i],
        )
    }

    /// Replaces state `i`'s cached target features with ones computed under `epoch`.
    pub(crate) fn recache(&mut self, i: usize, target: &[f32], epoch: u64) {
        self.targets[i * FEATURES..(i + 1) * FEATURES].copy_from_slice(target);
        self.epochs[i] = epoch;
    }
}
