//! The two weight blobs' headers, in one place: the policy blob (SAC actor, or a critic pair)
//! that the learner publishes to actors, and the RND blob (target, predictor, normaliser,
//! calibration) it publishes to actors and the curriculum daemon. Each is a 32-byte
//! little-endian header in front of an `f32` payload whose layout the writing crate owns.
//!
//! ```text
//! policy: magic "SACPOL\0\x01" (8) · version u64 · layout hash u64 · parameter count u64
//! RND:    magic "RNDW" (4) · format u32 · version u64 · layout hash u64 · normaliser count (f64 bits)
//! ```

/// Header length of both blobs, in bytes.
pub const BLOB_HEADER_LEN: usize = 32;
/// First 8 bytes of every policy (and critic-pair) blob.
pub const POLICY_BLOB_MAGIC: [u8; 8] = *b"SACPOL\x00\x01";
/// First 4 bytes of every RND blob.
pub const RND_BLOB_MAGIC: [u8; 4] = *b"RNDW";
/// RND blob format version this build writes and reads.
pub const RND_BLOB_FORMAT: u32 = 1;

/// A blob header that cannot be read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum BlobHeaderError {
    /// Shorter than the header.
    #[error("blob has {got} bytes, shorter than the {BLOB_HEADER_LEN}-byte header")]
    TooShort {
        /// Bytes given.
        got: usize,
    },
    /// The magic bytes are not this blob kind's.
    #[error("not a {kind} blob (magic bytes {found:?})")]
    Magic {
        /// `policy` or `RND`.
        kind: &'static str,
        /// The first bytes found.
        found: [u8; 8],
    },
    /// Written by another blob format version.
    #[error("blob format version {found}, this build reads version {expected}")]
    FormatVersion {
        /// The version this build reads.
        expected: u32,
        /// The version in the blob.
        found: u32,
    },
}

fn header(bytes: &[u8]) -> Result<&[u8; BLOB_HEADER_LEN], BlobHeaderError> {
    bytes
        .get(..BLOB_HEADER_LEN)
        .and_then(|h| h.try_into().ok())
        .ok_or(BlobHeaderError::TooShort { got: bytes.len() })
}

fn word(h: &[u8; BLOB_HEADER_LEN], at: usize) -> u64 {
    let mut b = [0u8; 8];
    b.copy_from_slice(&h[at..at + 8]);
    u64::from_le_bytes(b)
}

fn first8(h: &[u8; BLOB_HEADER_LEN]) -> [u8; 8] {
    let mut b = [0u8; 8];
    b.copy_from_slice(&h[..8]);
    b
}

/// The header of a policy (or critic-pair) blob.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PolicyBlobHeader {
    /// Publishing counter (monotonic per learner).
    pub version: u64,
    /// FNV-1a 64 of the network layout description.
    pub layout_hash: u64,
    /// Number of `f32` parameters that follow.
    pub param_count: u64,
}

impl PolicyBlobHeader {
    /// Appends the header to `out`.
    pub fn write(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&POLICY_BLOB_MAGIC);
        out.extend_from_slice(&self.version.to_le_bytes());
        out.extend_from_slice(&self.layout_hash.to_le_bytes());
        out.extend_from_slice(&self.param_count.to_le_bytes());
    }

    /// Reads the header (checks the magic and the minimum length only).
    pub fn read(bytes: &[u8]) -> Result<Self, BlobHeaderError> {
        let h = header(bytes)?;
        if h[..8] != POLICY_BLOB_MAGIC {
            return Err(BlobHeaderError::Magic {
                kind: "policy",
                found: first8(h),
            });
        }
        Ok(PolicyBlobHeader {
            version: word(h, 8),
            layout_hash: word(h, 16),
            param_count: word(h, 24),
        })
    }
}

/// The header of an RND blob.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RndBlobHeader {
    /// Weights version counter (predictor updates applied).
    pub version: u64,
    /// FNV-1a 64 of the network layout description.
    pub layout_hash: u64,
    /// The input normaliser's state count, as `f64` bits.
    pub norm_count: u64,
}

impl RndBlobHeader {
    /// Appends the header to `out`.
    pub fn write(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&RND_BLOB_MAGIC);
        out.extend_from_slice(&RND_BLOB_FORMAT.to_le_bytes());
        out.extend_from_slice(&self.version.to_le_bytes());
        out.extend_from_slice(&self.layout_hash.to_le_bytes());
        out.extend_from_slice(&self.norm_count.to_le_bytes());
    }

    /// Reads the header and checks magic and format version.
    pub fn read(bytes: &[u8]) -> Result<Self, BlobHeaderError> {
        let h = header(bytes)?;
        if h[..4] != RND_BLOB_MAGIC {
            return Err(BlobHeaderError::Magic {
                kind: "RND",
                found: first8(h),
            });
        }
        let format = u32::from_le_bytes([h[4], h[5], h[6], h[7]]);
        if format != RND_BLOB_FORMAT {
            return Err(BlobHeaderError::FormatVersion {
                expected: RND_BLOB_FORMAT,
                found: format,
            });
        }
        Ok(RndBlobHeader {
            version: word(h, 8),
            layout_hash: word(h, 16),
            norm_count: word(h, 24),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn headers_round_trip_and_refuse_each_other() {
        let p = PolicyBlobHeader {
            version: 7,
            layout_hash: 0xabc,
            param_count: 3,
        };
        let mut b = Vec::new();
        p.write(&mut b);
        assert_eq!(b.len(), BLOB_HEADER_LEN);
        assert_eq!(PolicyBlobHeader::read(&b), Ok(p));
        assert!(matches!(
            RndBlobHeader::read(&b),
            Err(BlobHeaderError::Magic { kind: "RND", .. })
        ));
        let r = RndBlobHeader {
            version: 9,
            layout_hash: 1,
            norm_count: 2.5f64.to_bits(),
        };
        let mut c = Vec::new();
        r.write(&mut c);
        assert_eq!(c.len(), BLOB_HEADER_LEN);
        assert_eq!(RndBlobHeader::read(&c), Ok(r));
        assert!(PolicyBlobHeader::read(&c).is_err());
        c[4] = 2;
        assert_eq!(
            RndBlobHeader::read(&c),
            Err(BlobHeaderError::FormatVersion {
                expected: 1,
                found: 2
            })
        );
        assert_eq!(
            PolicyBlobHeader::read(&b[..10]),
            Err(BlobHeaderError::TooShort { got: 10 })
        );
    }
}
