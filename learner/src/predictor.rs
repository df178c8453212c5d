//! The hook through which a model trained on forward states (the RND predictor) is driven by
//! the trainer: it sees the BEV mask of every inserted forward transition and takes the
//! gradient steps the trainer's schedule owes it. The model keeps its own store of states
//! (for RND: `novelty::ForwardBuffer`, which caches `f(s)` once per state), so the replay
//! buffer need not hold 28 KB masks as well. [`crate::RndPredictor`] is the RND implementation.

/// Boxed error of a predictor.
pub type PredictorError = Box<dyn std::error::Error + Send + Sync>;

/// A model trained on forward-phase states.
pub trait ForwardStateTrainer: Send + std::fmt::Debug {
    /// Length of one state's BEV mask, in bytes.
    fn bev_len(&self) -> usize;
    /// A forward transition with this mask of `s` was inserted.
    fn observe(&mut self, bev: &[u8]) -> Result<(), PredictorError>;
    /// One gradient step; returns the training loss.
    fn step(&mut self) -> Result<f32, PredictorError>;
    /// Appends the model's weight blob (what the runtime broadcasts to actors) to `out`.
    fn export(&self, out: &mut Vec<u8>);
    /// Writes the model's weights and optimiser state into the checkpoint folder `dir`.
    fn save(&self, dir: &std::path::Path) -> Result<(), PredictorError>;
    /// Restores what [`ForwardStateTrainer::save`] wrote into `dir`.
    fn load(&mut self, dir: &std::path::Path) -> Result<(), PredictorError>;
}
