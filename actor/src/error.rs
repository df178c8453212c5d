//! The actor crate's error type.

/// Errors of the actor's episode loop and its local learner.
#[derive(Debug, thiserror::Error)]
pub enum ActorError {
    /// The simulator refused an argument.
    #[error("simulator: {0}")]
    Sim(#[from] sim::SimError),
    /// The learner failed (training halted, bad transition, checkpoint).
    #[error("learner: {0}")]
    Learner(#[from] learner::Error),
    /// The novelty estimator or curriculum failed.
    #[error("novelty: {0}")]
    Novelty(#[from] novelty::Error),
    /// A weight blob could not be imported.
    #[error("weights: {0}")]
    Blob(String),
    /// A configuration value is out of range.
    #[error("configuration: {0}")]
    Config(String),
}
