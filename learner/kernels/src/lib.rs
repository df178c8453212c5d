//! The numeric kernels both networks of the system run on: the RND predictor (`novelty`) and
//! the SAC actor and critics (`learner`). A leaf crate: it knows nothing of either.
//!
//! - [`linalg`]: strided matrix views over flat `f32` slices and the one `gemm` entry point.
//! - [`adam`]: Adam as one fused pass over flat parameters (optionally with a Polyak blend).
//! - [`rng`]: SplitMix64 and the [`Rng64`] trait every seeded draw goes through;
//!   [`xoshiro`]: xoshiro256++ (the learner's generator, checkpointable).
//! - [`alloc`]: a counting global allocator for "no allocation per step" checks.

/// Fused Adam (with optional Polyak blending).
pub mod adam;
/// A global allocator that counts allocations, process-wide and per thread.
pub mod alloc;
/// Strided matrix views and the one `gemm` call.
pub mod linalg;
/// Deterministic random numbers.
pub mod rng;
/// xoshiro256++, the learner's generator.
pub mod xoshiro;

pub use adam::AdamConfig;
pub use alloc::CountingAlloc;
pub use rng::{Rng64, SplitMix64};
pub use xoshiro::Xoshiro256;
