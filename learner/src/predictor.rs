//! The hook through which a model trained on forward states (the RND predictor of the
//! `novelty` crate) is driven by the trainer at its own rate, on BEV masks sampled from the
//! forward replay buffer. This crate does not implement RND.

/// A model trained on batches of forward-state BEV masks.
pub trait ForwardStateTrainer: Send + std::fmt::Debug {
    /// One gradient step on `n` masks laid out back to back (`bev.len() == n · bev_len`).
    /// Returns the training loss.
    fn train_on_states(
        &mut self,
        bev: &[u8],
        n: usize,
    ) -> Result<f32, Box<dyn std::error::Error + Send + Sync>>;
}
