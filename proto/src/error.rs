//! Errors of the `proto` crate: one enum per operation where callers branch on the cause.

use thiserror::Error;

/// A run id that cannot name services.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum RunIdError {
    /// The id is empty.
    #[error("run id is empty")]
    Empty,
    /// The id is longer than [`crate::MAX_RUN_ID_LEN`].
    #[error("run id is {len} bytes long, at most {max} allowed")]
    TooLong {
        /// Its length.
        len: usize,
        /// The limit.
        max: usize,
    },
    /// The id holds a character outside `[a-z0-9_-]`.
    #[error("run id contains {found:?} at byte {at}; allowed are a-z, 0-9, '-' and '_'")]
    BadChar {
        /// The offending character.
        found: char,
        /// Its byte offset.
        at: usize,
    },
    /// The id does not start with a letter or digit.
    #[error("run id must start with a letter or digit")]
    BadStart,
}

/// A peer speaks another protocol version or another payload layout.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
pub enum HandshakeError {
    /// The protocol versions differ.
    #[error("protocol version mismatch: ours {ours}, peer's {theirs}")]
    ProtocolVersion {
        /// This build's version.
        ours: u32,
        /// The peer's version.
        theirs: u32,
    },
    /// The versions agree but the payload layouts differ (a build from other sources).
    #[error("payload layout hash mismatch: ours {ours:#018x}, peer's {theirs:#018x}")]
    LayoutHash {
        /// This build's layout hash.
        ours: u64,
        /// The peer's layout hash.
        theirs: u64,
    },
}

/// Encoding or decoding a control-plane message failed.
#[derive(Debug, Error)]
pub enum CodecError {
    /// The value could not be encoded.
    #[error("encode failed: {0}")]
    Encode(#[from] bincode::error::EncodeError),
    /// The bytes are not a valid message of the expected type.
    #[error("decode failed: {0}")]
    Decode(#[from] bincode::error::DecodeError),
    /// The message decoded but bytes were left over.
    #[error("decode left {trailing} trailing bytes of {total}")]
    Trailing {
        /// Bytes not consumed.
        trailing: usize,
        /// Bytes given.
        total: usize,
    },
}

/// An initial-state set that does not fit the wire type.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
pub enum InitialStateSetError {
    /// More ids than the fixed array holds.
    #[error("{len} initial states, at most {max} fit a set")]
    TooMany {
        /// Ids given.
        len: usize,
        /// The limit.
        max: usize,
    },
}

/// A run configuration that does not say what to do.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
pub enum RunConfigError {
    /// A training run without a method.
    #[error("a training run needs a method")]
    NoMethod,
}
