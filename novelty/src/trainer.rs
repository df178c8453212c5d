//! Predictor training: MSE between `f̂θ(s)` and the cached `f(s)` on batches drawn uniformly
//! from a [`ForwardBuffer`] — the only type training accepts, so reset-buffer states can never
//! reach a training batch — with one fused Adam pass per update.
//!
//! A batch is split into one shard per thread; each shard runs forward and backward on its
//! own preallocated workspace (so conv1's long, thin weight-gradient product is split across
//! the threads with the rest of the pass), and Adam sums the shard gradients as it steps.

use rayon::prelude::*;

use crate::config::TrainConfig;
use crate::error::{Error, Result};
use crate::forward_buffer::ForwardBuffer;
use crate::rnd::Rnd;
use crate::rnd::backward::backward;
use crate::rnd::forward::novelty;
use crate::rnd::layout::FEATURES;
use crate::rnd::workspace::Workspace;
use kernels::adam::{Adam, MAX_SHARDS};
use kernels::rng::Rng64;

/// What one update measured (on the batch, before the update).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepReport {
    /// mean squared error `mean((f̂θ(s) − f(s))²)` over batch and features
    pub loss: f32,
    /// mean raw novelty `‖f̂θ(s) − f(s)‖₂` of the batch
    pub mean_novelty: f32,
    /// the batch's raw-novelty quantile that feeds the calibration scale
    /// (`calibration-quantile`, default the 90th percentile)
    pub novelty_quantile: f32,
}

/// Adam state and preallocated training workspaces for one [`Rnd`].
#[derive(Debug)]
pub struct Trainer {
    cfg: TrainConfig,
    adam: Adam,
    shards: Vec<Workspace>,
    indices: Vec<usize>,
    errs: Vec<f32>,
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
            errs: vec![0.0; cfg.batch_size],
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
        let owed =
            (buf.total_inserted() as f64 * self.cfg.updates_per_inserted_state).floor() as u64;
        owed.saturating_sub(self.updates)
    }

    /// Applies every update owed to `buf`; returns how many ran.
    pub fn train_due(
        &mut self,
        rnd: &mut Rnd,
        buf: &mut ForwardBuffer,
        rng: &mut impl Rng64,
    ) -> Result<u64> {
        let due = self.updates_due(buf);
        for _ in 0..due {
            self.step(rnd, buf, rng)?;
        }
        Ok(due)
    }

    /// One Adam update of the predictor on `batch-size` states drawn uniformly (with
    /// replacement) from `buf`.
    ///
    /// Only a [`ForwardBuffer`] is accepted; reset buffers cannot be trained on:
    /// ```compile_fail,E0308
    /// # use novelty::*;
    /// # let mut rnd = Rnd::new(RndConfig::default(), 1).unwrap();
    /// # let mut trainer = Trainer::new(&rnd, TrainConfig::default()).unwrap();
    /// let mut resets = ResetBuffers::new(&rnd, 2, 10).unwrap();
    /// trainer.step(&mut rnd, &mut resets, &mut SplitMix64::new(0)); // expected `&mut ForwardBuffer`
    /// ```
    /// Targets cached under an older normaliser epoch are recomputed in the batch and cached
    /// again.
    pub fn step(
        &mut self,
        rnd: &mut Rnd,
        buf: &mut ForwardBuffer,
        rng: &mut impl Rng64,
    ) -> Result<StepReport> {
        self.sample(buf, rng)?;
        let report = self.gradients(rnd, buf);
        self.recache_stale(rnd, buf);
        let mut grads: [&[f32]; MAX_SHARDS] = [&[]; MAX_SHARDS];
        let used = self.used_shards();
        for (g, ws) in grads.iter_mut().zip(&self.shards[..used]) {
            if let Some(b) = &ws.back {
                *g = &b.grads;
            }
        }
        self.adam.step(&mut rnd.predictor, &grads[..used]);
        rnd.predictor_changed();
        let freeze = rnd.cfg.calibration_freeze_after;
        if rnd.calibration.follows_training(rnd.cfg.calibration_source)
            && (freeze == 0 || rnd.version < freeze)
        {
            rnd.calibration.observe(report.novelty_quantile);
        }
        rnd.version += 1;
        self.updates += 1;
        Ok(report)
    }

    /// Draws the batch indices.
    pub(crate) fn sample(&mut self, buf: &ForwardBuffer, rng: &mut impl Rng64) -> Result<()> {
        if buf.channels() != self.channels {
            return Err(Error::ChannelMismatch {
                buffer: buf.channels(),
                network: self.channels,
            });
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
            let epoch = rnd.normaliser_epoch();
            let mut stale = false;
            ws.sparse.begin(&rnd.layout, &rnd.normaliser);
            for (k, &i) in idx.iter().enumerate() {
                let (bev, target, at) = buf.entry(i);
                ws.sparse.push(&rnd.normaliser, bev);
                if at == epoch {
                    ws.yt[k * FEATURES..(k + 1) * FEATURES].copy_from_slice(target);
                } else {
                    stale = true;
                }
            }
            let layout = rnd.layout;
            if stale {
                // f(s) of the inputs as normalised now (the whole shard: one batched pass);
                // a current cached target stays what it is (batched and single-state passes
                // may differ in the last bit)
                rnd.forward_target(ws, n);
                for (k, &i) in idx.iter().enumerate() {
                    let (_, target, at) = buf.entry(i);
                    if at == epoch {
                        ws.yt[k * FEATURES..(k + 1) * FEATURES].copy_from_slice(target);
                    }
                }
            }
            rnd.forward_predictor(ws, n);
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
        for (s, ws) in self.shards[..used].iter().enumerate() {
            let n = per.min(total - s * per);
            self.errs[s * per..s * per + n].copy_from_slice(&ws.err[..n]);
        }
        let q = rnd.cfg.calibration_quantile;
        let at = ((total - 1) as f64 * f64::from(q)).round() as usize;
        let (_, &mut novelty_quantile, _) = self.errs.select_nth_unstable_by(at, f32::total_cmp);
        StepReport {
            loss: (sse / (total * FEATURES) as f64) as f32,
            mean_novelty: (err / total as f64) as f32,
            novelty_quantile,
        }
    }

    /// After [`Trainer::gradients`]: caches the targets it recomputed for stale entries (the
    /// shards' `yt` rows; `backward` only reads them) under the current epoch.
    fn recache_stale(&self, rnd: &Rnd, buf: &mut ForwardBuffer) {
        let epoch = rnd.normaliser_epoch();
        let per = self.shards[0].cap;
        for (k, &i) in self.indices.iter().enumerate() {
            if buf.entry(i).2 != epoch {
                let ws = &self.shards[k / per];
                let r = k % per;
                buf.recache(i, &ws.yt[r * FEATURES..(r + 1) * FEATURES], epoch);
            }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::synthetic_states;
    use crate::config::RndConfig;
    use crate::reset_buffer::ResetBuffers;
    use kernels::rng::SplitMix64;

    fn setup(threads: usize, batch: usize) -> (Rnd, Trainer, ForwardBuffer) {
        let cfg = RndConfig {
            threads,
            ..RndConfig::default()
        };
        let mut rnd = Rnd::new(cfg, 2).unwrap();
        let train = TrainConfig {
            batch_size: batch,
            ..TrainConfig::default()
        };
        let trainer = Trainer::new(&rnd, train).unwrap();
        let mut buf = ForwardBuffer::new(&rnd, 40).unwrap();
        let states = synthetic_states(rnd.bev_len(), 2, 40, &mut SplitMix64::new(3));
        buf.push_batch(&mut rnd, &states).unwrap();
        (rnd, trainer, buf)
    }

    #[test]
    fn sharded_gradient_equals_single_thread_gradient() {
        let (r1, mut t1, b1) = setup(1, 10);
        let (r2, mut t2, b2) = setup(2, 10);
        assert_eq!(t2.used_shards(), 2);
        t1.sample(&b1, &mut SplitMix64::new(9)).unwrap();
        t2.sample(&b2, &mut SplitMix64::new(9)).unwrap();
        assert_eq!(t1.batch_indices(), t2.batch_indices());
        let a = t1.gradients(&r1, &b1);
        let b = t2.gradients(&r2, &b2);
        assert!((a.loss - b.loss).abs() <= 1e-6 * a.loss.abs());
        let (g1, g2) = (t1.summed_gradient(), t2.summed_gradient());
        let num: f64 = g1
            .iter()
            .zip(&g2)
            .map(|(x, y)| f64::from(x - y).powi(2))
            .sum();
        let den: f64 = g1.iter().map(|x| f64::from(*x).powi(2)).sum();
        assert!(den > 0.0);
        assert!(
            (num / den).sqrt() < 1e-5,
            "relative difference {}",
            (num / den).sqrt()
        );
    }

    #[test]
    fn training_lowers_the_loss() {
        let (mut rnd, mut t, mut buf) = setup(2, 16);
        let mut rng = SplitMix64::new(1);
        let first = t.step(&mut rnd, &mut buf, &mut rng).unwrap();
        let mut last = first;
        for _ in 0..60 {
            last = t.step(&mut rnd, &mut buf, &mut rng).unwrap();
        }
        assert!(last.loss < 0.5 * first.loss, "{first:?} -> {last:?}");
        assert_eq!(rnd.version(), 61);
        assert_eq!(t.updates(), 61);
    }

    #[test]
    fn training_sets_the_scale_only_until_reset_states_anchor_it() {
        let (mut rnd, mut t, mut buf) = setup(1, 16);
        rnd.cfg.calibration_source = crate::calibration::Source::ResetStates;
        let mut rng = SplitMix64::new(3);
        assert_eq!(rnd.calibration_scale(), 0.0);
        t.step(&mut rnd, &mut buf, &mut rng).unwrap();
        let cold = rnd.calibration_scale();
        assert!(
            cold > 0.0,
            "before any reset state, training batches set the scale"
        );
        assert!(!rnd.calibration_anchored());
        rnd.set_reset_anchor(0.25);
        assert!(rnd.calibration_anchored());
        for _ in 0..20 {
            t.step(&mut rnd, &mut buf, &mut rng).unwrap();
        }
        assert_eq!(
            rnd.calibration_scale(),
            0.25,
            "training never moves a reset-state anchor"
        );
        // and a blob from a learner that was never anchored does not either
        let (mut other, _, _) = setup(1, 16);
        other.cfg.calibration_source = crate::calibration::Source::ResetStates;
        let mut blob = Vec::new();
        other.export(&mut blob);
        rnd.import(&blob).unwrap();
        assert_eq!(rnd.calibration_scale(), 0.25);
        // anchors follow the reset states until the freeze, then stay
        rnd.set_reset_anchor(0.5);
        assert_eq!(rnd.calibration_scale(), 0.5);
        t.step(&mut rnd, &mut buf, &mut rng).unwrap();
        rnd.cfg.calibration_freeze_after = rnd.version();
        rnd.set_reset_anchor(0.75);
        assert_eq!(rnd.calibration_scale(), 0.5, "frozen");
    }

    #[test]
    fn calibration_freezes_after_the_configured_updates() {
        let (mut rnd, mut t, mut buf) = setup(1, 16);
        rnd.cfg.calibration_source = crate::calibration::Source::TrainingStates;
        rnd.cfg.calibration_freeze_after = 5;
        let mut rng = SplitMix64::new(2);
        for _ in 0..5 {
            t.step(&mut rnd, &mut buf, &mut rng).unwrap();
        }
        let frozen = rnd.calibration_scale();
        assert!(frozen > 0.0);
        for _ in 0..20 {
            t.step(&mut rnd, &mut buf, &mut rng).unwrap();
        }
        assert_eq!(
            rnd.calibration_scale(),
            frozen,
            "no update after the freeze"
        );
        // without a freeze the scale follows the falling training novelty
        let (mut moving, mut t2, mut buf2) = setup(1, 16);
        moving.cfg.calibration_source = crate::calibration::Source::TrainingStates;
        for _ in 0..25 {
            t2.step(&mut moving, &mut buf2, &mut rng).unwrap();
        }
        assert_ne!(moving.calibration_scale(), frozen);
    }

    #[test]
    fn reset_buffer_states_never_reach_a_training_batch() {
        let cfg = RndConfig {
            threads: 2,
            ..RndConfig::default()
        };
        let mut rnd = Rnd::new(cfg, 1).unwrap();
        let len = rnd.bev_len();
        let mut fwd = ForwardBuffer::new(&rnd, 50).unwrap();
        let mut resets = ResetBuffers::new(&rnd, 3, 50).unwrap();
        // forward states: first byte 1..=20; reset states: first byte 200..
        for k in 0..20u8 {
            let mut s = vec![0u8; len];
            s[0] = k + 1;
            fwd.push(&mut rnd, &s).unwrap();
        }
        let norm_before = rnd.normaliser_count();
        let predictor_before = rnd.predictor.clone();
        for k in 0..30u8 {
            let mut s = vec![0u8; len];
            s[0] = 200 + k;
            resets.push(&rnd, usize::from(k % 3), &s).unwrap();
        }
        resets.refresh(&rnd).unwrap();
        assert_eq!(
            rnd.normaliser_count(),
            norm_before,
            "reset states must not move the normaliser"
        );
        assert_eq!(
            rnd.predictor, predictor_before,
            "e_i must not train the predictor"
        );
        let mut t = Trainer::new(
            &rnd,
            TrainConfig {
                batch_size: 32,
                ..TrainConfig::default()
            },
        )
        .unwrap();
        let mut rng = SplitMix64::new(4);
        for _ in 0..20 {
            t.sample(&fwd, &mut rng).unwrap();
            for &i in t.batch_indices() {
                let (bev, _, _) = fwd.entry(i);
                assert!(
                    (1..=20).contains(&bev[0]),
                    "state {} in a training batch",
                    bev[0]
                );
            }
            t.step(&mut rnd, &mut fwd, &mut rng).unwrap();
        }
    }

    #[test]
    fn updates_due_follow_the_configured_ratio() {
        let (mut rnd, mut t, mut buf) = setup(1, 4);
        // 40 states inserted at 0.125 -> 5 updates owed
        assert_eq!(t.updates_due(&buf), 5);
        let ran = t
            .train_due(&mut rnd, &mut buf, &mut SplitMix64::new(2))
            .unwrap();
        assert_eq!(ran, 5);
        assert_eq!(t.updates_due(&buf), 0);
        let s = vec![0u8; rnd.bev_len()];
        for _ in 0..8 {
            buf.push(&mut rnd, &s).unwrap();
        }
        assert_eq!(t.updates_due(&buf), 1);
    }

    #[test]
    fn empty_buffer_and_wrong_channels_are_errors() {
        let (mut rnd, mut t, _) = setup(1, 4);
        let other = Rnd::new(
            RndConfig {
                threads: 1,
                ..RndConfig::default()
            },
            1,
        )
        .unwrap();
        let mut empty = ForwardBuffer::new(&rnd, 4).unwrap();
        let mut wrong = ForwardBuffer::new(&other, 4).unwrap();
        let mut rng = SplitMix64::new(0);
        assert!(matches!(
            t.step(&mut rnd, &mut empty, &mut rng),
            Err(Error::EmptyForwardBuffer)
        ));
        assert!(matches!(
            t.step(&mut rnd, &mut wrong, &mut rng),
            Err(Error::ChannelMismatch {
                buffer: 1,
                network: 2
            })
        ));
    }
}
