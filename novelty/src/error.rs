//! The crate's errors: one enum for everything a caller does not branch on, and one per
//! operation ([`BlobError`], [`CheckpointError`]) where the caller may want to react to the cause.

/// Everything that can go wrong in this crate. Nothing here panics on bad input: a wrong BEV,
/// a bad blob or a bad config comes back as one of these.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A BEV mask of the wrong length (the network expects `84 × 84 × channels` bytes).
    #[error("BEV has {got} bytes, expected {expected} (84x84x{channels} u8, HWC)")]
    BevSize {
        /// bytes expected
        expected: usize,
        /// bytes received
        got: usize,
        /// the network's channel count
        channels: usize,
    },
    /// An output slice whose length does not match the number of states.
    #[error("output has room for {got} results, expected {expected}")]
    OutputSize {
        /// results expected
        expected: usize,
        /// room provided
        got: usize,
    },
    /// A channel count outside what the crate supports.
    #[error("unsupported BEV channel count {0} (supported: 1..=64)")]
    Channels(usize),
    /// A configuration value out of range.
    #[error("invalid configuration: {0}")]
    Config(String),
    /// An initial-state index past the number of initial states.
    #[error("initial state {index} out of range: there are {count} initial states")]
    InitialState {
        /// the index given
        index: usize,
        /// how many initial states exist
        count: usize,
    },
    /// A curriculum asked to choose among zero initial states.
    #[error("there are no initial states to choose from")]
    NoInitialStates,
    /// A training step on a forward buffer that holds no state yet.
    #[error("the forward buffer is empty: nothing to train on")]
    EmptyForwardBuffer,
    /// A buffer built for a network with a different channel count.
    #[error("buffer holds {buffer}-channel BEVs but the network takes {network} channels")]
    ChannelMismatch {
        /// channel count of the buffer
        buffer: usize,
        /// channel count of the network
        network: usize,
    },
    /// A weight blob that was refused.
    #[error("weight blob refused: {0}")]
    Blob(#[from] BlobError),
    /// A checkpoint that could not be written or read.
    #[error("checkpoint: {0}")]
    Checkpoint(#[from] CheckpointError),
    /// The thread pool could not be started.
    #[error("could not start the thread pool: {0}")]
    ThreadPool(String),
}

/// Why a flat weight blob was refused by [`crate::Rnd::import`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum BlobError {
    /// The header is unreadable: too short, not an RND blob, or another format version.
    #[error("RND blob header")]
    Header(#[from] proto::BlobHeaderError),
    /// Written for a network of a different shape (layer sizes or channel count).
    #[error("layout hash mismatch: network {expected:#018x}, blob {found:#018x}")]
    LayoutHash {
        /// hash of this network's layout
        expected: u64,
        /// hash recorded in the blob
        found: u64,
    },
    /// The length does not match the layout.
    #[error("blob has {found} bytes, the layout needs {expected}")]
    Length {
        /// bytes the layout needs
        expected: usize,
        /// bytes received
        found: usize,
    },
    /// Older than (or as old as) the weights already loaded, refused by
    /// [`crate::Rnd::import_newer`].
    #[error("blob carries weights version {found}, not newer than the loaded version {current}")]
    Stale {
        /// the version already loaded
        current: u64,
        /// the version in the blob
        found: u64,
    },
    /// Contains NaN or infinite values.
    #[error("blob contains a non-finite value at f32 index {index}")]
    NonFinite {
        /// index into the f32 payload
        index: usize,
    },
}

/// Why a safetensors checkpoint could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// Reading, writing or decoding the file failed.
    #[error(transparent)]
    Candle(#[from] candle_core::Error),
    /// A tensor the checkpoint must hold is missing.
    #[error("tensor {0:?} missing from checkpoint")]
    Missing(String),
    /// A tensor has the wrong number of elements or dtype.
    #[error("tensor {name:?} has {found} elements, expected {expected}")]
    Shape {
        /// tensor name
        name: String,
        /// elements expected
        expected: usize,
        /// elements found
        found: usize,
    },
    /// Written for a network of a different shape.
    #[error("layout hash mismatch: network {expected:#018x}, checkpoint {found:#018x}")]
    LayoutHash {
        /// hash of this network's layout
        expected: u64,
        /// hash recorded in the checkpoint
        found: u64,
    },
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
