//! Predictor training: MSE between `f̂θ(s)` and the cached `f(s)` on batches drawn uniformly
//! from a [`ForwardBuffer`] — the only type training accepts, so reset-buffer states can never
//! reach a training batch — with one fused Adam pass per update.
//!
//! A batch is split into one shard per thread; each shard runs forward and backward on its
//! own preallocated workspace (so conv1's long, thin weight-gradient product is split across
//! the threads with the rest of the pass), and Adam sums the shard gradients as it steps.

use rayon::prelude::*;

use crate::adam::{Adam, MAX_SHARDS};
use crate::config::TrainConfig;
use crate::error::{Error, Result};
use crate::forward_buffer::ForwardBuffer;
use crate::rnd::backward::backward;
use crate::rnd::forward::{Net, forward, novelty};
use crate::rnd::layout::FEATURES;
use crate::rnd::workspace::Workspace;
use crate::rnd::Rnd;
use crate::rng::Rng64;

/// What one update measured (on the batch, before the update).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepReport {
    /// mean squared error `mean((f̂θ(s) − f(s))²)` over batch and features
    pub loss: f32,
    /// mean raw novelty `‖f̂θ(s) − f(s)‖₂` of the batch
    pub mean_novelty: f32,
}

/// Adam state and preallocated training workspaces for one [`Rnd`].
#[derive(Debug)]
pub struct Trainer {
    cfg: TrainConfig,
    adam: Adam,
    shards: Vec<Workspace>,
    indices: Vec<usize>,
    updates: u64,
    channels: usize,
}

impl Trainer {
    /// A trainer for `rnd`'s predictor.
    pub fn new(rnd: &Rnd, cfg: TrainConfig) -> Result<Self> {
        cfg.validate()?;
        let threads = rnd.cfg.threads.clamp(1, MAX_SHARDS).min(cfg.batch_size);
        let cap = cfg.batch_size.div_ceil(threads);
        let shards = (0..threads)
            .map(|_| Workspace::new(&rnd.layout, cap, true))
            .collect();
        Ok(Self {
            adam: Adam::new(cfg.adam, rnd.layout.param_count()),
            indices: vec![0; cfg.batch_size],
            shards,
            updates: 0,
            channels: rnd.channels(),
            cfg,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &TrainConfig {
        &self.cfg
    }

    /// Updates applied so far.
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// Updates owed to `buf` under `updates-per-inserted-state` and not yet applied.
    pub fn updates_due(&self, buf: &ForwardBuffer) -> u64 {
        let owed = (buf.total_inserted() as f64 * self.cfg.updates_per_inserted_state).floor() as u64;
        owed.saturating_sub(self.updates)
    }

    /// Applies every update owed to `buf`; returns how many ran.
    pub fn train_due(&mut self, rnd: &mut Rnd, buf: &ForwardBuffer, rng: &mut impl Rng64) -> Result<u64> {
        let due = self.updates_due(buf);
        for _ in 0..due {
            self.step(rnd, buf, rng)?;
        }
        Ok(due)
    }

    /// One Adam update of the predictor on `batch-size` states drawn uniformly (with
    /// replacement) from `buf`.
    pub fn step(&mut self, rnd: &mut Rnd, buf: &ForwardBuffer, rng: &mut impl Rng64) -> Result<StepReport> {
        self.sample(buf, rng)?;
        let report = self.gradients(rnd, buf);
        let mut grads: [&[f32]; MAX_SHARDS] = [&[]; MAX_SHARDS];
        let used = self.used_shards();
        for (g, ws) in grads.iter_mut().zip(&self.shards[..used]) {
            if let Some(b) = &ws.back {
                *g = &b.grads;
            }
        }
        self.adam.step(&mut rnd.predictor, &grads[..used]);
        rnd.calibration.observe(report.mean_novelty);
        rnd.version += 1;
        self.updates += 1;
        Ok(report)
    }

    /// Draws the batch indices.
    pub(crate) fn sample(&mut self, buf: &ForwardBuffer, rng: &mut impl Rng64) -> Result<()> {
        if buf.channels() != self.channels {
            return Err(Error::ChannelMismatch { buffer: buf.channels(), network: self.channels });
        }
        if buf.is_empty() {
            return Err(Error::EmptyForwardBuffer);
        }
        for i in &mut self.indices {
            *i = rng.below(buf.len());
        }
        Ok(())
    }

    /// The indices of the current batch (for tests).
    #[cfg(test)]
    pub(crate) fn batch_indices(&self) -> &[usize] {
        &self.indices
    }

    fn used_shards(&self) -> usize {
        let per = self.shards[0].cap;
        self.cfg.batch_size.div_ceil(per)
    }

    /// Forward + backward of every shard into its gradient buffer (in parallel when the
    /// network has a thread pool).
    pub(crate) fn gradients(&mut self, rnd: &Rnd, buf: &ForwardBuffer) -> StepReport {
        let total = self.cfg.batch_size;
        let per = self.shards[0].cap;
        let used = self.used_shards();
        let indices = &self.indices;
        let job = |(s, ws): (usize, &mut Workspace)| -> (f64, f64) {
            let idx = &indices[s * per..((s + 1) * per).min(total)];
            let n = idx.len();
            let len = rnd.bev_len();
            for (k, &i) in idx.iter().enumerate() {
                let (bev, target) = buf.entry(i);
                rnd.normaliser.normalise(bev, &mut ws.xn[k * len..(k + 1) * len]);
                ws.yt[k * FEATURES..(k + 1) * FEATURES].copy_from_slice(target);
            }
            let layout = rnd.layout;
            forward(&layout, layout.split(&rnd.predictor), ws, n, Net::Predictor);
            novelty(ws, n);
            let err_sum: f64 = ws.err[..n].iter().map(|&e| f64::from(e)).sum();
            let sse = backward(&layout, layout.split(&rnd.predictor), ws, n, total);
            (sse, err_sum)
        };
        let shards = &mut self.shards[..used];
        let (sse, err) = match &rnd.pool {
            Some(pool) if used > 1 => pool.install(|| {
                shards
                    .par_iter_mut()
                    .enumerate()
                    .map(job)
                    .reduce(|| (0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1))
            }),
            _ => shards
                .iter_mut()
                .enumerate()
                .map(job)
                .fold((0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1)),
        };
        StepReport {
            loss: (sse / (total * FEATURES) as f64) as f32,
            mean_novelty: (err / total as f64) as f32,
        }
    }

    /// The summed gradient of the last [`Trainer::gradients`] call (for tests).
    #[cfg(test)]
    pub(crate) fn summed_gradient(&self) -> Vec<f32> {
        let mut g = vec![0.0; self.adam.m.len()];
        for ws in &self.shards[..self.used_shards()] {
            if let Some(b) = &ws.back {
                for (a, x) in g.iter_mut().zip(&b.grads) {
                    *a += x;
                }
            }
        }
        g
    }

    pub(crate) fn adam(&self) -> &Adam {
        &self.adam
    }

    pub(crate) fn adam_mut(&mut self) -> &mut Adam {
        &mut self.adam
    }

    pub(crate) fn set_updates(&mut self, updates: u64) {
        self.updates = updates;
    }
}
