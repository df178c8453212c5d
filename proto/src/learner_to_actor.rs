//! Policy weights (learner → actors): a byte-slice payload behind a fixed header.

use iceoryx2::prelude::ZeroCopySend;

use crate::handshake::Handshake;

/// User header of a weight blob sample; the payload is `byte_len` bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ZeroCopySend)]
#[type_name("proto::WeightBlobHeader")]
pub struct WeightBlobHeader {
    /// The writer's protocol version and layout hash.
    pub handshake: Handshake,
    /// Monotonic weight version (learner's update counter); actors stamp transitions with it.
    pub version: u64,
    /// Hash of the blob's own tensor layout (names, shapes, dtypes), set by the learner, so
    /// a policy built for another network refuses the blob instead of misreading it.
    pub blob_layout_hash: u64,
    /// Bytes of the payload.
    pub byte_len: u64,
    /// `CLOCK_MONOTONIC` nanoseconds at publish.
    pub stamp_ns: u64,
}
