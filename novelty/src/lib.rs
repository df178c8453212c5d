//! Novelty for reset-free training: random network distillation (RND) over bird's-eye-view
//! masks, per-initial-state reset buffers, and the informative-initial-state curriculum of
//! Lee, Kwon & Seo (sections III-B and III-D).
//!
//! - [`Rnd`] holds the frozen target `f` and the predictor `f̂θ` (the paper's conv stack),
//!   the input normaliser and the novelty calibration; novelty is `‖f̂θ(s) − f(s)‖₂`.
//! - [`ForwardBuffer`] keeps forward-phase states with their cached `f(s)`; [`Trainer`]
//!   trains the predictor on it with hand-written forward/backward passes and Adam.
//! - [`ResetBuffers`] keeps the reset-phase states per initial state and computes `e_i`;
//!   an [`InitialStateSampler`] ([`Informative`] or [`Uniform`]) picks the next initial state.
//!
//! ```
//! use novelty::{ForwardBuffer, Informative, InitialStateSampler, InitialStateSet, ResetBuffers,
//!               Rnd, RndConfig, SplitMix64, Trainer, TrainConfig};
//! # fn main() -> Result<(), novelty::Error> {
//! let mut rnd = Rnd::new(RndConfig { threads: 1, ..RndConfig::default() }, 1)?;
//! let cfg = TrainConfig { batch_size: 8, ..TrainConfig::default() };
//! let mut trainer = Trainer::new(&rnd, cfg)?;
//! let mut forward = ForwardBuffer::new(&rnd, 64)?;
//! let mut resets = ResetBuffers::new(&rnd, 3, 16)?;
//! let mut rng = SplitMix64::new(1);
//! let bev = vec![0u8; rnd.bev_len()];
//! forward.push(&mut rnd, &bev)?;                  // forward phase: train on it
//! trainer.step(&mut rnd, &mut forward, &mut rng)?;
//! resets.push(&rnd, 2, &bev)?;                    // reset phase from initial state 2
//! let novelty = rnd.novelty(&bev)?;               // raw and calibrated
//! assert!(novelty.raw >= 0.0);
//! let e = resets.refresh(&rnd)?;                  // e_i, None where a buffer is empty
//! let mut set = InitialStateSet::new();
//! let next = Informative::default().next_initial_state(e, &mut set, &mut || rng.next_u64())?;
//! assert!(next < 3);
//! # Ok(()) }
//! # use novelty::Rng64;
//! ```

/// Benchmark of training and inference throughput (used by `novelty-bench`).
pub mod bench;
/// Flat little-endian weight blob export/import.
mod blob;
/// Calibrated novelty: raw error divided by the run's unit.
mod calibration;
/// Safetensors checkpoints via candle.
mod checkpoint;
/// Serde configuration structs.
mod config;
/// Informative-initial-state selection and the uniform baseline sampler.
mod curriculum;
/// The crate's error types.
mod error;
/// Training buffer of forward-phase states with cached target features.
mod forward_buffer;
/// Per-pixel running mean/std input normalisation.
mod normaliser;
/// Per-initial-state reset buffers and `e_i`.
mod reset_buffer;
/// The RND networks: layout, forward and backward passes, workspaces.
mod rnd;
/// Predictor training loop.
mod trainer;

/// Version of what the crate computes for given states and seeds (novelty, `e_i`, training):
/// raised whenever a change makes the same inputs give other numbers, so that stored
/// training results made under an older version are recognised as stale. 2: cached targets
/// `f(s)` are recomputed when the input normaliser has moved since they were cached.
/// 3: fixed novelty units (`primed`: normaliser primed on rule-based drives and frozen, one
/// unit measured before training), orthogonal initialisation, the abort state trains the
/// predictor, and the predictor's schedule does not wait for SAC's warm-up.
pub const NOVELTY_VERSION: u32 = 3;

pub use blob::{BLOB_HEADER_LEN, RndBlobHeader};
pub use calibration::{Novelty, Source, Units};
pub use config::{
    CurriculumConfig, EmptyBand, Init, NoveltyConfig, RndConfig, SamplerKind, TrainConfig,
    UnitPooling,
};
pub use curriculum::{
    Informative, InitialStateSampler, InitialStateSet, Uniform, draw_initial_state, sampler,
};
pub use error::{BlobError, CheckpointError, Error, Result};
pub use forward_buffer::ForwardBuffer;
pub use kernels::{AdamConfig, Rng64, SplitMix64};
pub use reset_buffer::ResetBuffers;
pub use rnd::Rnd;
pub use rnd::layout::{BEV_SIZE, FEATURES, Layout, MAX_CHANNELS};
pub use trainer::{StepReport, Trainer};
