//! Reset buffers `D_r^i`: one preallocated ring per initial state holding the BEV states the
//! rule-based agent drove through between an abort and the goal in episodes from that initial
//! state, each with its cached `f(s)` and the normaliser epoch it was computed under (a stale
//! one is recomputed when next used); and `e_i`, the mean novelty over buffer `i` under the
//! current predictor (paper, eq. 2).
//!
//! Pushing takes the network by shared reference: a reset-phase state can update neither the
//! normaliser nor the predictor, and [`crate::Trainer`] does not accept this type.

use rayon::prelude::*;

use crate::calibration::{Calibration, Novelty, Source};
use crate::error::{Error, Result};
use crate::rnd::layout::FEATURES;
use crate::rnd::{Rnd, lock};

#[derive(Debug)]
struct Ring {
    len: usize,
    next: usize,
    bevs: Vec<u8>,
    targets: Vec<f32>,
    /// normaliser epoch ([`Rnd::normaliser_epoch`]) each cached target was computed under
    epochs: Vec<u64>,
}

/// One reset buffer per initial state, and the last computed `e_i`.
#[derive(Debug)]
pub struct ResetBuffers {
    channels: usize,
    bev_len: usize,
    capacity: usize,
    rings: Vec<Ring>,
    e: Vec<Option<Novelty>>,
    /// mean raw `e_i` over the non-empty buffers at the last refresh
    anchor: Option<f32>,
    /// per-shard partial sums of raw novelty per buffer, preallocated
    partial: Vec<Vec<f64>>,
    /// gathered samples for [`ResetBuffers::refresh_sampled`] (grown on first use): states,
    /// cached targets, and the slot each came from when its target is stale
    sample_bevs: Vec<u8>,
    sample_targets: Vec<f32>,
    sample_stale: Vec<Option<usize>>,
}

impl ResetBuffers {
    /// `num_initial_states` empty buffers of `capacity` states each (allocated now).
    pub fn new(rnd: &Rnd, num_initial_states: usize, capacity: usize) -> Result<Self> {
        if num_initial_states == 0 {
            return Err(Error::NoInitialStates);
        }
        if capacity == 0 {
            return Err(Error::Config(
                "reset buffer capacity must be at least 1".into(),
            ));
        }
        let bev_len = rnd.bev_len();
        let rings = (0..num_initial_states)
            .map(|_| Ring {
                len: 0,
                next: 0,
                bevs: vec![0; capacity * bev_len],
                targets: vec![0.0; capacity * FEATURES],
                epochs: vec![0; capacity],
            })
            .collect();
        Ok(Self {
            channels: rnd.channels(),
            bev_len,
            capacity,
            rings,
            e: vec![None; num_initial_states],
            anchor: None,
            partial: vec![vec![0.0; num_initial_states]; rnd.shards.len()],
            sample_bevs: Vec::new(),
            sample_targets: Vec::new(),
            sample_stale: Vec::new(),
        })
    }

    /// Number of initial states.
    pub fn num_initial_states(&self) -> usize {
        self.rings.len()
    }

    /// Capacity of each buffer.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// States held for initial state `i`.
    pub fn len(&self, i: usize) -> Result<usize> {
        Ok(self.ring(i)?.len)
    }

    /// Adds a reset-phase state to the buffer of `initial_state`, caching `f(s)`; overwrites
    /// that buffer's oldest state once full.
    pub fn push(&mut self, rnd: &Rnd, initial_state: usize, bev: &[u8]) -> Result<()> {
        self.check(rnd)?;
        rnd.check_bev(bev)?;
        let bev_len = self.bev_len;
        let capacity = self.capacity;
        let ring = self.ring_mut(initial_state)?;
        let slot = ring.next;
        rnd.target_features(
            bev,
            &mut ring.targets[slot * FEATURES..(slot + 1) * FEATURES],
        )?;
        ring.bevs[slot * bev_len..(slot + 1) * bev_len].copy_from_slice(bev);
        ring.epochs[slot] = rnd.normaliser_epoch();
        ring.next = (slot + 1) % capacity;
        ring.len = (ring.len + 1).min(capacity);
        Ok(())
    }

    /// Empties the buffer of `initial_state`.
    pub fn clear(&mut self, initial_state: usize) -> Result<()> {
        let ring = self.ring_mut(initial_state)?;
        ring.len = 0;
        ring.next = 0;
        Ok(())
    }

    /// Recomputes every `e_i` under `rnd`'s current predictor (batched predictor inference on
    /// the cached targets, all buffers split evenly across the threads) and returns them:
    /// `None` for an empty buffer. Targets cached under an older normaliser epoch are
    /// recomputed first (batched, and cached again).
    pub fn refresh(&mut self, rnd: &Rnd) -> Result<&[Option<Novelty>]> {
        self.check(rnd)?;
        let epoch = rnd.normaliser_epoch();
        for ring in &mut self.rings {
            let len = ring.len;
            if ring.epochs[..len].iter().any(|&e| e != epoch) {
                rnd.target_features_batch(
                    &ring.bevs[..len * self.bev_len],
                    &mut ring.targets[..len * FEATURES],
                )?;
                ring.epochs[..len].fill(epoch);
            }
        }
        let total: usize = self.rings.iter().map(|r| r.len).sum();
        let k = rnd.shards.len();
        let rings = &self.rings;
        let bev_len = self.bev_len;
        let job = |(s, sums): (usize, &mut Vec<f64>)| {
            sums.fill(0.0);
            // this shard's share of the concatenation of all buffers
            let (from, to) = (total * s / k, total * (s + 1) / k);
            let mut ws = lock(&rnd.shards[s]);
            let cap = ws.cap;
            let mut base = 0;
            for (i, ring) in rings.iter().enumerate() {
                let lo = from.max(base);
                let hi = to.min(base + ring.len);
                let mut at = lo;
                while at < hi {
                    let count = (hi - at).min(cap);
                    let j = at - base;
                    rnd.cached_errors(
                        &mut ws,
                        &ring.bevs[j * bev_len..(j + count) * bev_len],
                        &ring.targets[j * FEATURES..(j + count) * FEATURES],
                        count,
                    );
                    sums[i] += ws.err[..count].iter().map(|&e| f64::from(e)).sum::<f64>();
                    at += count;
                }
                base += ring.len;
            }
        };
        match &rnd.pool {
            Some(pool) if k > 1 && total > 1 => {
                pool.install(|| self.partial.par_iter_mut().enumerate().for_each(job));
            }
            _ => self.partial.iter_mut().enumerate().for_each(job),
        }
        for (i, (e, ring)) in self.e.iter_mut().zip(&self.rings).enumerate() {
            *e = (ring.len > 0).then(|| {
                let sum: f64 = self.partial.iter().map(|p| p[i]).sum();
                rnd.calibrate((sum / ring.len as f64) as f32)
            });
        }
        self.finish(rnd);
        Ok(&self.e)
    }

    /// Estimates every `e_i` from `samples` states drawn uniformly (with replacement) from
    /// each buffer — eq. 2's expectation by Monte Carlo, at a fixed cost however full the
    /// buffers are (a buffer of at most `samples` states is evaluated exactly); `samples == 0`
    /// is [`ResetBuffers::refresh`]. Returns them as `refresh`.
    pub fn refresh_sampled(
        &mut self,
        rnd: &Rnd,
        samples: usize,
        rng: &mut dyn FnMut() -> u64,
    ) -> Result<&[Option<Novelty>]> {
        if samples == 0 || self.rings.iter().all(|r| r.len <= samples) {
            // Every buffer is small enough to evaluate exactly (and more cheaply).
            return self.refresh(rnd);
        }
        self.check(rnd)?;
        let bev_len = self.bev_len;
        self.sample_bevs.resize(samples * bev_len, 0);
        self.sample_targets.resize(samples * FEATURES, 0.0);
        self.sample_stale.resize(samples, None);
        let epoch = rnd.normaliser_epoch();
        let mut ws = lock(&rnd.shards[0]);
        let cap = ws.cap;
        for (i, ring) in self.rings.iter_mut().enumerate() {
            if ring.len == 0 {
                self.e[i] = None;
                continue;
            }
            // A buffer no larger than the sample is evaluated exactly.
            let exact = ring.len <= samples;
            let n = if exact { ring.len } else { samples };
            for k in 0..n {
                let j = if exact {
                    k
                } else {
                    ((rng() as u128 * ring.len as u128) >> 64) as usize
                };
                self.sample_bevs[k * bev_len..(k + 1) * bev_len]
                    .copy_from_slice(&ring.bevs[j * bev_len..(j + 1) * bev_len]);
                self.sample_targets[k * FEATURES..(k + 1) * FEATURES]
                    .copy_from_slice(&ring.targets[j * FEATURES..(j + 1) * FEATURES]);
                self.sample_stale[k] = (ring.epochs[j] != epoch).then_some(j);
            }
            let mut sum = 0.0f64;
            let mut at = 0;
            while at < n {
                let count = (n - at).min(cap);
                let bevs = &self.sample_bevs[at * bev_len..(at + count) * bev_len];
                let stale = &self.sample_stale[at..at + count];
                if stale.iter().any(Option::is_some) {
                    rnd.fresh_errors(&mut ws, bevs, count);
                    for (r, j) in stale.iter().enumerate() {
                        if let Some(j) = *j {
                            ring.targets[j * FEATURES..(j + 1) * FEATURES]
                                .copy_from_slice(&ws.yt[r * FEATURES..(r + 1) * FEATURES]);
                            ring.epochs[j] = epoch;
                        }
                    }
                } else {
                    let targets = &self.sample_targets[at * FEATURES..(at + count) * FEATURES];
                    rnd.cached_errors(&mut ws, bevs, targets, count);
                }
                sum += ws.err[..count].iter().map(|&e| f64::from(e)).sum::<f64>();
                at += count;
            }
            self.e[i] = Some(rnd.calibrate((sum / n as f64) as f32));
        }
        self.finish(rnd);
        Ok(&self.e)
    }

    /// After a refresh: the anchor (mean raw `e_i` over the non-empty buffers) and, under
    /// `calibration-source = "reset-states"`, every `e_i` calibrated against it — so `e_i`
    /// and the abort check of an [`Rnd`] given [`ResetBuffers::anchor`] share one scale.
    fn finish(&mut self, rnd: &Rnd) {
        let raws = self.e.iter().flatten().map(|n| f64::from(n.raw));
        let (sum, n) = raws.fold((0.0, 0usize), |(s, n), r| (s + r, n + 1));
        self.anchor = (n > 0 && sum > 0.0).then(|| (sum / n as f64) as f32);
        if rnd.cfg.calibration_source == Source::ResetStates {
            let c = Calibration::with_scale(self.anchor.unwrap_or(0.0));
            for e in self.e.iter_mut().flatten() {
                *e = c.novelty(e.raw);
            }
        }
    }

    /// The mean raw `e_i` over the non-empty buffers at the last refresh (`None` before any
    /// reset state): the scale to give [`Rnd::set_reset_anchor`].
    pub fn anchor(&self) -> Option<f32> {
        self.anchor
    }

    /// The `e_i` of the last [`ResetBuffers::refresh`] (`None` for an empty buffer, and for
    /// every buffer before the first refresh).
    pub fn informativeness(&self) -> &[Option<Novelty>] {
        &self.e
    }

    /// The states of buffer `i` back to back (for tests and tooling).
    pub fn states(&self, i: usize) -> Result<&[u8]> {
        let ring = self.ring(i)?;
        Ok(&ring.bevs[..ring.len * self.bev_len])
    }

    fn check(&self, rnd: &Rnd) -> Result<()> {
        if rnd.channels() != self.channels {
            return Err(Error::ChannelMismatch {
                buffer: self.channels,
                network: rnd.channels(),
            });
        }
        if rnd.shards.len() != self.partial.len() {
            return Err(Error::Config(format!(
                "reset buffers were built for a network with {} threads, this one has {}",
                self.partial.len(),
                rnd.shards.len()
            )));
        }
        Ok(())
    }

    fn ring(&self, i: usize) -> Result<&Ring> {
        let count = self.rings.len();
        self.rings
            .get(i)
            .ok_or(Error::InitialState { index: i, count })
    }

    fn ring_mut(&mut self, i: usize) -> Result<&mut Ring> {
        let count = self.rings.len();
        self.rings
            .get_mut(i)
            .ok_or(Error::InitialState { index: i, count })
    }
}
