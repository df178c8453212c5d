//! The RND pair: a frozen, seeded target `f` and a trained predictor `f̂θ` over normalised BEV
//! masks, with novelty `‖f̂θ(s) − f(s)‖₂` for one state (on the calling thread) or a batch
//! (split across the crate's thread pool).

pub(crate) mod backward;
pub(crate) mod forward;
pub(crate) mod im2col;
pub(crate) mod init;
pub(crate) mod layout;
mod priming;
pub(crate) mod sparse;
pub(crate) mod workspace;

#[cfg(test)]
mod gradcheck;

use std::sync::{Arc, Mutex, MutexGuard};

use rayon::prelude::*;

use crate::calibration::{Calibration, Novelty};
use crate::config::RndConfig;
use crate::error::{Error, Result};
use crate::normaliser::Normaliser;
use forward::{Net, forward};
use kernels::rng::{Rng64, SplitMix64};
use layout::{FEATURES, Layout};
use sparse::next_generation;
use workspace::Workspace;

/// Random network distillation over BEV masks: target, predictor, input normaliser and
/// novelty calibration, plus preallocated inference workspaces.
///
/// Inference takes `&self` (workspaces sit behind mutexes), so a shared `&Rnd` can never
/// change the normaliser or the predictor: only forward-phase insertion
/// ([`crate::ForwardBuffer::push`]), training ([`crate::Trainer::step`]) and
/// import/load need `&mut Rnd`.
#[derive(Debug)]
pub struct Rnd {
    pub(crate) cfg: RndConfig,
    pub(crate) layout: Layout,
    pub(crate) target: Vec<f32>,
    pub(crate) predictor: Vec<f32>,
    /// generations of the target's and the predictor's weights (caches of products with them
    /// are keyed by these): [`Rnd::weights_changed`] after every change
    target_gen: u64,
    predictor_gen: u64,
    pub(crate) normaliser: Normaliser,
    /// The normaliser was primed and is frozen.
    pub(crate) normaliser_primed: bool,
    pub(crate) calibration: Calibration,
    pub(crate) version: u64,
    single: Mutex<Workspace>,
    pub(crate) shards: Vec<Mutex<Workspace>>,
    pub(crate) pool: Option<Arc<rayon::ThreadPool>>,
}

impl Rnd {
    /// A fresh pair for `channels`-channel BEVs: the target (frozen from here on) and the
    /// predictor initialised from `cfg.seed`.
    pub fn new(cfg: RndConfig, channels: usize) -> Result<Self> {
        cfg.validate()?;
        let layout = Layout::new(channels)?;
        let mut rng = SplitMix64::new(cfg.seed);
        let target = layout.init_with(cfg.init, &mut rng);
        let mut rng = SplitMix64::new(rng.next_u64() ^ 0xA5A5_A5A5_5A5A_5A5A);
        let predictor = layout.init_with(cfg.init, &mut rng);
        let shard_cap = cfg.infer_chunk;
        let shards = (0..cfg.threads)
            .map(|_| Mutex::new(Workspace::new(&layout, shard_cap, false)))
            .collect();
        let pool = if cfg.threads > 1 {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(cfg.threads)
                .thread_name(|i| format!("novelty-{i}"))
                .build()
                .map_err(|e| Error::ThreadPool(e.to_string()))?;
            Some(Arc::new(pool))
        } else {
            None
        };
        Ok(Self {
            normaliser: Normaliser::new(layout.bev_len()),
            normaliser_primed: false,
            calibration: Calibration::new(cfg.calibration_rate),
            single: Mutex::new(Workspace::new(&layout, 1, false)),
            cfg,
            layout,
            target,
            predictor,
            target_gen: next_generation(),
            predictor_gen: next_generation(),
            version: 0,
            shards,
            pool,
        })
    }

    /// The network shape.
    pub fn layout(&self) -> Layout {
        self.layout
    }

    /// BEV channel count.
    pub fn channels(&self) -> usize {
        self.layout.channels()
    }

    /// Bytes of one BEV mask.
    pub fn bev_len(&self) -> usize {
        self.layout.bev_len()
    }

    /// The configuration it was built with.
    pub fn config(&self) -> &RndConfig {
        &self.cfg
    }

    /// Weights version: the number of predictor updates applied (or the version of the last
    /// imported blob).
    pub fn version(&self) -> u64 {
        self.version
    }

    /// Forward-phase states the input normaliser has seen.
    pub fn normaliser_count(&self) -> f64 {
        self.normaliser.count()
    }

    /// Which input statistics normalisation currently uses: the number of forward-phase
    /// states folded into them (it stops moving at `normaliser-freeze-after`, and an imported
    /// blob carries its exporter's). A target `f(s)` cached under another epoch was computed
    /// from a differently normalised input and is stale.
    pub fn normaliser_epoch(&self) -> u64 {
        self.normaliser.count() as u64
    }

    /// The current calibration scale (by `calibration-source`: the mean raw novelty of the
    /// reset-buffer states at the last anchoring — before any, the running quantile of
    /// training-state novelty — or always that quantile; 0 while unknown, when every
    /// calibrated novelty is 0).
    pub fn calibration_scale(&self) -> f32 {
        self.calibration.scale
    }

    /// Anchors the calibration to reset-buffer states: `scale` is their mean raw novelty
    /// ([`crate::ResetBuffers::anchor`]), measured by whoever holds the buffers; from then on
    /// training batches and imported blobs leave the scale alone. Ignored under
    /// `calibration-source = "training-states"`, for a scale that is not a positive finite
    /// number (the old one is kept), and once anchored after `calibration-freeze-after`
    /// predictor updates (0: never frozen).
    pub fn set_reset_anchor(&mut self, scale: f32) {
        let freeze = self.cfg.calibration_freeze_after;
        if self.calibration.anchored && freeze > 0 && self.version >= freeze {
            return; // frozen: the abort check keeps the anchor it had at `freeze` updates
        }
        if self.cfg.calibration_source == crate::calibration::Source::ResetStates
            && scale.is_finite()
            && scale > 0.0
        {
            self.calibration.scale = scale;
            self.calibration.anchored = true;
        }
    }

    /// Whether the calibration scale has been anchored to reset states (always false under
    /// `calibration-source = "training-states"`).
    pub fn calibration_anchored(&self) -> bool {
        self.calibration.anchored
    }

    /// Expresses a raw novelty in both units.
    pub fn calibrate(&self, raw: f32) -> Novelty {
        self.calibration.novelty(raw)
    }

    /// To be called after a predictor update (imports and loads call [`Rnd::weights_changed`]).
    pub(crate) fn predictor_changed(&mut self) {
        self.predictor_gen = next_generation();
    }

    /// To be called after either network's weights changed (import, load).
    pub(crate) fn weights_changed(&mut self) {
        self.target_gen = next_generation();
        self.predictor_gen = next_generation();
    }

    /// Novelty of one state, computed on the calling thread (target and predictor).
    pub fn novelty(&self, bev: &[u8]) -> Result<Novelty> {
        self.check_bev(bev)?;
        let mut ws = lock(&self.single);
        self.load_states(bev, &mut ws);
        self.both(&mut ws, 1);
        Ok(self.calibration.novelty(ws.err[0]))
    }

    /// Whether a state's novelty reaches the abort threshold λ₀ (in the configured units).
    pub fn should_abort(&self, bev: &[u8]) -> Result<bool> {
        Ok(self.novelty(bev)?.get(self.cfg.units) >= self.cfg.lambda0)
    }

    /// Novelty of `out.len()` states stored back to back in `bevs`, split evenly across the
    /// threads, each thread working through its share in cache-sized chunks.
    pub fn novelty_batch(&self, bevs: &[u8], out: &mut [Novelty]) -> Result<()> {
        let n = self.check_batch(bevs, out.len())?;
        let len = self.bev_len();
        self.run_sharded(n, out, 1, |ws, start, count, out| {
            self.load_states(&bevs[start * len..(start + count) * len], ws);
            self.both(ws, count);
            for (o, &e) in out.iter_mut().zip(&ws.err[..count]) {
                *o = self.calibration.novelty(e);
            }
        });
        Ok(())
    }

    /// Target and predictor over `n` loaded states, then the error.
    fn both(&self, ws: &mut Workspace, n: usize) {
        self.forward_target(ws, n);
        self.forward_predictor(ws, n);
        forward::novelty(ws, n);
    }

    /// The target over the first `n` loaded states into `ws.yt`.
    pub(crate) fn forward_target(&self, ws: &mut Workspace, n: usize) {
        let p = self.layout.split(&self.target);
        forward(&self.layout, p, self.target_gen, ws, n, Net::Target);
    }

    /// The predictor over the first `n` loaded states into `ws.y` (activations kept).
    pub(crate) fn forward_predictor(&self, ws: &mut Workspace, n: usize) {
        let p = self.layout.split(&self.predictor);
        forward(&self.layout, p, self.predictor_gen, ws, n, Net::Predictor);
    }

    /// Loads the states stored back to back in `bevs` (at most the workspace's capacity).
    pub(crate) fn load_states(&self, bevs: &[u8], ws: &mut Workspace) {
        ws.sparse.begin(&self.layout, &self.normaliser);
        for x in bevs.chunks_exact(self.bev_len()) {
            ws.sparse.push(&self.normaliser, x);
        }
    }

    /// Target features `f(s)` of one state into `out` (256 values), on the calling thread.
    pub fn target_features(&self, bev: &[u8], out: &mut [f32]) -> Result<()> {
        self.check_bev(bev)?;
        if out.len() != FEATURES {
            return Err(Error::OutputSize {
                expected: FEATURES,
                got: out.len(),
            });
        }
        let mut ws = lock(&self.single);
        self.load_states(bev, &mut ws);
        self.forward_target(&mut ws, 1);
        out.copy_from_slice(&ws.yt[..FEATURES]);
        Ok(())
    }

    /// Target features of states stored back to back in `bevs` into `out`
    /// (`256 × states`), split across the threads.
    pub fn target_features_batch(&self, bevs: &[u8], out: &mut [f32]) -> Result<()> {
        if !out.len().is_multiple_of(FEATURES) {
            return Err(Error::OutputSize {
                expected: out.len() / FEATURES * FEATURES,
                got: out.len(),
            });
        }
        let n = self.check_batch(bevs, out.len() / FEATURES)?;
        let len = self.bev_len();
        self.run_sharded(n, out, FEATURES, |ws, start, count, out| {
            self.load_states(&bevs[start * len..(start + count) * len], ws);
            self.forward_target(ws, count);
            out.copy_from_slice(&ws.yt[..count * FEATURES]);
        });
        Ok(())
    }

    /// Raw novelty of `count` states stored back to back in `bevs` whose target features are
    /// already known (`targets`, `count × 256`): predictor forward only, into `ws.err`.
    pub(crate) fn cached_errors(
        &self,
        ws: &mut Workspace,
        bevs: &[u8],
        targets: &[f32],
        count: usize,
    ) {
        self.load_states(bevs, ws);
        ws.yt[..count * FEATURES].copy_from_slice(&targets[..count * FEATURES]);
        self.forward_predictor(ws, count);
        forward::novelty(ws, count);
    }

    /// Raw novelty of `count` states stored back to back in `bevs`, target included (for
    /// cached targets that are stale): into `ws.err`, with their targets left in `ws.yt`.
    pub(crate) fn fresh_errors(&self, ws: &mut Workspace, bevs: &[u8], count: usize) {
        self.load_states(bevs, ws);
        self.both(ws, count);
    }

    /// Folds a forward-phase state into the input statistics (until the freeze point).
    pub(crate) fn observe_forward_state(&mut self, bev: &[u8]) {
        let limit = self.cfg.normaliser_freeze_after;
        if !self.normaliser_primed && (limit == 0 || self.normaliser.count() < limit as f64) {
            self.normaliser.update(bev);
        }
    }

    pub(crate) fn check_bev(&self, bev: &[u8]) -> Result<()> {
        if bev.len() != self.bev_len() {
            return Err(Error::BevSize {
                expected: self.bev_len(),
                got: bev.len(),
                channels: self.channels(),
            });
        }
        Ok(())
    }

    fn check_batch(&self, bevs: &[u8], states: usize) -> Result<usize> {
        let expected = states * self.bev_len();
        if bevs.len() != expected {
            return Err(Error::BevSize {
                expected,
                got: bevs.len(),
                channels: self.channels(),
            });
        }
        Ok(states)
    }

    /// Splits `n` states evenly over the shards (one per thread); each shard works through its
    /// share in chunks of its workspace capacity, calling `work(ws, start, count, out)` with
    /// the `count × per_state` slice of `out` that belongs to states `start..start + count`.
    fn run_sharded<T, W>(&self, n: usize, out: &mut [T], per_state: usize, work: W)
    where
        T: Send,
        W: Fn(&mut Workspace, usize, usize, &mut [T]) + Sync,
    {
        if n == 0 {
            return;
        }
        let k = self.shards.len().min(n);
        let per = n.div_ceil(k);
        let job = |(s, out): (usize, &mut [T])| {
            let mut ws = lock(&self.shards[s]);
            let cap = ws.cap;
            let count = out.len() / per_state;
            let mut at = 0;
            while at < count {
                let c = (count - at).min(cap);
                work(
                    &mut ws,
                    s * per + at,
                    c,
                    &mut out[at * per_state..(at + c) * per_state],
                );
                at += c;
            }
        };
        let out = &mut out[..n * per_state];
        match &self.pool {
            Some(pool) if k > 1 => pool.install(|| {
                out.par_chunks_mut(per * per_state)
                    .enumerate()
                    .for_each(job)
            }),
            _ => out.chunks_mut(per * per_state).enumerate().for_each(job),
        }
    }
}

/// Locks a workspace; a poisoned lock is taken over (workspaces are pure scratch space).
pub(crate) fn lock(m: &Mutex<Workspace>) -> MutexGuard<'_, Workspace> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}
