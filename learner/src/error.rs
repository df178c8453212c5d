//! The crate's error type, with one small enum per operation whose callers branch on the cause.

use std::path::PathBuf;

/// Identity of a network layout: a hash and the human-readable description it was made from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LayoutId {
    /// FNV-1a 64 of `desc`.
    pub hash: u64,
    /// Canonical description of the shapes (e.g. `obs=128 hidden=512 actions=3`).
    pub desc: String,
}

impl std::fmt::Display for LayoutId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:#018x} ({})", self.hash, self.desc)
    }
}

/// Errors of the whole crate.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A configuration value is out of range.
    #[error("invalid config: {0}")]
    Config(String),
    /// Inserting into or sampling from the replay buffer failed.
    #[error(transparent)]
    Replay(#[from] ReplayError),
    /// A gradient step failed; training must stop.
    #[error(transparent)]
    Train(#[from] TrainError),
    /// A policy weight blob was refused.
    #[error(transparent)]
    Blob(#[from] BlobError),
    /// Saving or loading a checkpoint failed.
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    /// The worker thread pool could not be built.
    #[error("thread pool: {0}")]
    ThreadPool(#[from] rayon::ThreadPoolBuildError),
}

/// Why a transition was not inserted or a batch not sampled.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ReplayError {
    /// A slice of the transition has the wrong length.
    #[error("transition field `{field}` has length {found}, the buffer stores {expected}")]
    FieldLength {
        /// Field name.
        field: &'static str,
        /// Length the buffer was built for.
        expected: usize,
        /// Length given.
        found: usize,
    },
    /// The action index is not one of the discrete actions.
    #[error("action {0} is out of range")]
    BadAction(usize),
    /// A reward or observation value is NaN or infinite.
    #[error("transition field `{0}` contains NaN or infinity")]
    NonFinite(&'static str),
    /// Sampling from an empty buffer.
    #[error("the replay buffer is empty")]
    Empty,
    /// The batch was built for another buffer shape.
    #[error(
        "batch shape (obs {batch_obs}, bev {batch_bev}) does not fit buffer (obs {obs}, bev {bev})"
    )]
    BatchShape {
        /// Batch obs length.
        batch_obs: usize,
        /// Batch bev length.
        batch_bev: usize,
        /// Buffer obs length.
        obs: usize,
        /// Buffer bev length.
        bev: usize,
    },
}

/// Why a gradient step failed.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// A loss became NaN or infinite; parameters were left as they were before the step.
    #[error("{loss} loss is not finite ({value}) at update {update}; parameters left unchanged")]
    NonFiniteLoss {
        /// Which loss ("critic", "actor" or "alpha").
        loss: &'static str,
        /// Its value.
        value: f32,
        /// The update counter at which it happened.
        update: u64,
    },
    /// An earlier step failed; the trainer refuses to go on (and to checkpoint).
    #[error("training halted after an earlier failure: {0}")]
    Halted(String),
    /// The batch does not match the agent.
    #[error(
        "batch of size {batch} / obs {obs} does not fit the agent (batch {max_batch}, obs {agent_obs})"
    )]
    BatchShape {
        /// Batch size given.
        batch: usize,
        /// Batch obs length.
        obs: usize,
        /// Preallocated batch size.
        max_batch: usize,
        /// Agent obs length.
        agent_obs: usize,
    },
    /// The attached forward-state predictor failed.
    #[error("forward-state predictor: {0}")]
    Predictor(#[source] Box<dyn std::error::Error + Send + Sync>),
}

/// Why a policy weight blob was refused.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum BlobError {
    /// The header is unreadable (too short, or not a policy blob).
    #[error("policy blob header")]
    Header(#[from] proto::BlobHeaderError),
    /// Written for another network shape.
    #[error("policy layout mismatch: blob has {found:#018x}, this policy is {expected}")]
    LayoutMismatch {
        /// The receiving policy's layout.
        expected: LayoutId,
        /// The hash in the blob.
        found: u64,
    },
    /// Parameter count does not match.
    #[error("policy blob holds {found} parameters, the layout needs {expected}")]
    Length {
        /// Parameters the layout needs.
        expected: usize,
        /// Parameters in the blob.
        found: usize,
    },
}

/// Why a checkpoint could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// File system error.
    #[error("{path}: {source}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// No complete checkpoint in the folder.
    #[error("no complete checkpoint in {0}")]
    NotFound(PathBuf),
    /// Complete checkpoints, but none passed its checks.
    #[error("no intact checkpoint in {root}: {why}")]
    NoneIntact {
        /// The checkpoints folder.
        root: PathBuf,
        /// Each checkpoint tried, newest first, with its failure.
        why: String,
    },
    /// The manifest is missing or unreadable.
    #[error("manifest {path}: {msg}")]
    Manifest {
        /// Manifest path.
        path: PathBuf,
        /// What is wrong.
        msg: String,
    },
    /// Checkpoint format version not understood.
    #[error("checkpoint format version {found}, this build reads {expected}")]
    Version {
        /// Supported version.
        expected: u32,
        /// Version in the manifest.
        found: u32,
    },
    /// Checkpoint written for another network shape.
    #[error("checkpoint layout mismatch: checkpoint is {found}, this trainer is {expected}")]
    LayoutMismatch {
        /// This trainer's layout.
        expected: LayoutId,
        /// The checkpoint's layout.
        found: LayoutId,
    },
    /// A file is shorter or longer than the manifest says (e.g. a write cut off by a crash).
    #[error("{path}: {found} bytes, the manifest says {expected} (truncated or replaced)")]
    Length {
        /// The file.
        path: PathBuf,
        /// Length recorded in the manifest.
        expected: u64,
        /// Length on disk.
        found: u64,
    },
    /// A file's checksum does not match the manifest.
    #[error("{path}: checksum {found:#018x}, the manifest says {expected:#018x}")]
    Checksum {
        /// The file.
        path: PathBuf,
        /// Recorded checksum.
        expected: u64,
        /// Computed checksum.
        found: u64,
    },
    /// A tensor is missing or has the wrong shape or type.
    #[error("tensor `{name}`: expected {expected}, found {found}")]
    Tensor {
        /// Tensor name.
        name: String,
        /// What the trainer needs.
        expected: String,
        /// What the file holds.
        found: String,
    },
    /// The safetensors container could not be written or parsed.
    #[error("safetensors {path}: {msg}")]
    Safetensors {
        /// The file.
        path: PathBuf,
        /// Candle's message.
        msg: String,
    },
    /// The trainer is halted after a failed step; its state is not worth saving.
    #[error("refusing to checkpoint a halted trainer: {0}")]
    Halted(String),
    /// The attached forward-state predictor could not save or load its state.
    #[error("forward-state predictor checkpoint: {0}")]
    Predictor(String),
}

impl CheckpointError {
    pub(crate) fn io(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> Self {
        let path = path.into();
        move |source| Self::Io { path, source }
    }
}

/// Result alias of the crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;
