//! Preallocated activation and gradient buffers for a batch of up to `cap` states, so the
//! forward and backward passes allocate nothing per call.

use super::layout::{C1, C2, FEATURES, FLAT, HIDDEN, Layout, P1, P2, P3, PATCH3};
use super::sparse::SparseInput;

/// Forward activations (and, for training, backward buffers) of one shard of a batch.
#[derive(Debug)]
pub(crate) struct Workspace {
    pub(crate) cap: usize,
    /// the loaded states (where they differ from the base image) and conv1's cached base
    /// products
    pub(crate) sparse: SparseInput,
    /// conv1 output after ReLU, rows ordered so it is conv2's patch matrix,
    /// `cap·400 × 32` = `cap·25 × 512`
    pub(crate) a1: Vec<f32>,
    /// conv2 output after ReLU, NHWC `cap × 5 × 5 × 64`
    pub(crate) a2: Vec<f32>,
    /// conv3 patches, `cap·9 × 576`
    pub(crate) p3: Vec<f32>,
    /// conv3 output after ReLU, `cap·9 × 32` = `cap × 288`
    pub(crate) a3: Vec<f32>,
    /// fc1 output after ReLU, `cap × 512`
    pub(crate) a4: Vec<f32>,
    /// predictor features, `cap × 256`
    pub(crate) y: Vec<f32>,
    /// target features (computed or copied from a cache), `cap × 256`
    pub(crate) yt: Vec<f32>,
    /// raw novelty per state, `cap`
    pub(crate) err: Vec<f32>,
    pub(crate) back: Option<Backward>,
}

/// Gradient buffers for the predictor's backward pass.
#[derive(Debug)]
pub(crate) struct Backward {
    pub(crate) g5: Vec<f32>,
    pub(crate) ga4: Vec<f32>,
    pub(crate) ga3: Vec<f32>,
    pub(crate) gp3: Vec<f32>,
    pub(crate) ga2: Vec<f32>,
    pub(crate) ga1: Vec<f32>,
    /// `Σ_states ga1`, `400 × 32`
    pub(crate) ga1_sum: Vec<f32>,
    /// parameter gradient of this shard, laid out like the parameter vector
    pub(crate) grads: Vec<f32>,
}

impl Workspace {
    /// Buffers for up to `cap` states; `training` adds the backward buffers.
    pub(crate) fn new(layout: &Layout, cap: usize, training: bool) -> Self {
        let back = training.then(|| Backward {
            g5: vec![0.0; cap * FEATURES],
            ga4: vec![0.0; cap * HIDDEN],
            ga3: vec![0.0; cap * FLAT],
            gp3: vec![0.0; cap * P3 * PATCH3],
            ga2: vec![0.0; cap * P2 * C2],
            ga1: vec![0.0; cap * P1 * C1],
            ga1_sum: vec![0.0; P1 * C1],
            grads: vec![0.0; layout.param_count()],
        });
        Self {
            cap,
            sparse: SparseInput::new(layout, cap),
            a1: vec![0.0; cap * P1 * C1],
            a2: vec![0.0; cap * P2 * C2],
            p3: vec![0.0; cap * P3 * PATCH3],
            a3: vec![0.0; cap * FLAT],
            a4: vec![0.0; cap * HIDDEN],
            y: vec![0.0; cap * FEATURES],
            yt: vec![0.0; cap * FEATURES],
            err: vec![0.0; cap],
            back,
        }
    }
}
