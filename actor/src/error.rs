//! Errors of Algorithm 1's episode loop and of the local learner.

use std::path::PathBuf;

use thiserror::Error;

/// Errors of the episode loop and its local learner.
#[derive(Debug, Error)]
pub enum ActorError {
    /// The simulator refused an argument.
    #[error("simulator")]
    Sim(#[from] sim::SimError),
    /// The learner failed (training halted, bad transition, checkpoint).
    #[error("learner")]
    Learner(#[from] learner::Error),
    /// The novelty estimator or curriculum failed.
    #[error("novelty")]
    Novelty(#[from] novelty::Error),
    /// A policy or critic weight blob was refused.
    #[error("policy weights")]
    PolicyBlob(#[from] learner::BlobError),
    /// An RND weight blob was refused.
    #[error("RND weights")]
    RndBlob(#[from] novelty::BlobError),
    /// A training configuration file could not be read or parsed.
    #[error(transparent)]
    ConfigFile(#[from] ConfigFileError),
    /// A configuration value is out of range (the key and the allowed range named).
    #[error("configuration: {0}")]
    Invalid(String),
    /// A configuration value is out of range.
    #[error("configuration: {key} {why}")]
    Config {
        /// The key (`lnt.q-min`).
        key: &'static str,
        /// What is wrong with its value.
        why: &'static str,
    },
    /// A policy returned an action index outside the action set.
    #[error("{policy} policy returned action {action}, not one of go, crawl, stop")]
    Action {
        /// Which policy.
        policy: &'static str,
        /// The index.
        action: usize,
    },
    /// The method's way back needs a reset agent this brain does not have.
    #[error(
        "this brain has no reset agent (only methods whose way back is a reset policy have one)"
    )]
    NoResetAgent,
    /// A brain's own failure (a remote brain's transport, say), with its source.
    #[error(transparent)]
    Brain(Box<dyn std::error::Error + Send + Sync + 'static>),
    /// A termination request (or the end of the run's budget) stopped the loop; not a failure.
    #[error("stopped")]
    Stopped,
}

/// A training configuration (TOML) that could not be used.
#[derive(Debug, Error)]
pub enum ConfigFileError {
    /// The file could not be read.
    #[error("cannot read {path}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// Unknown keys, wrong types or bad TOML.
    #[error("bad config {path}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's message, with the place.
        #[source]
        source: Box<toml::de::Error>,
    },
    /// The file's `extends` key does not name a usable base profile.
    #[error("bad config {path}: extends {why}")]
    Extends {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        why: &'static str,
    },
}
