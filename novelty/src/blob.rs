//! Weights + normaliser + calibration as one flat little-endian blob, for publishing the
//! predictor to actors and the curriculum daemon.
//!
//! ```text
//! offset  size  field
//!      0     4  magic "RNDW"
//!      4     4  format version (u32, currently 1)
//!      8     8  weights version counter (u64: predictor updates applied)
//!     16     8  layout hash (u64, FNV-1a of Layout::description)
//!     24     8  normaliser state count (f64 bits)
//!     32   4·n  f32 payload: target params, predictor params,
//!               normaliser mean (84·84·C), normaliser variance (84·84·C), calibration scale
//! ```
//! Import checks magic, format version, layout hash and exact length before touching
//! anything, and refuses non-finite values; export → import reproduces novelty bit for bit.

use crate::calibration::Calibration;
use crate::error::BlobError;
use crate::normaliser::Normaliser;
use crate::rnd::Rnd;

/// First four bytes of every blob.
pub const BLOB_MAGIC: [u8; 4] = *b"RNDW";
/// Blob format version this build writes and reads.
pub const BLOB_FORMAT_VERSION: u32 = 1;
/// Header length in bytes.
pub const BLOB_HEADER_LEN: usize = 32;

impl Rnd {
    /// Length in bytes of [`Rnd::export`]'s blob.
    pub fn blob_len(&self) -> usize {
        BLOB_HEADER_LEN + 4 * self.payload_len()
    }

    fn payload_len(&self) -> usize {
        2 * self.layout.param_count() + 2 * self.bev_len() + 1
    }

    /// Writes the blob into `out` (cleared first; no allocation once `out` has the capacity).
    pub fn export(&self, out: &mut Vec<u8>) {
        out.clear();
        out.reserve(self.blob_len());
        out.extend_from_slice(&BLOB_MAGIC);
        out.extend_from_slice(&BLOB_FORMAT_VERSION.to_le_bytes());
        out.extend_from_slice(&self.version.to_le_bytes());
        out.extend_from_slice(&self.layout.hash().to_le_bytes());
        out.extend_from_slice(&self.normaliser.count().to_bits().to_le_bytes());
        let (mean, var) = self.normaliser.snapshot();
        for part in [
            &self.target[..],
            &self.predictor[..],
            mean,
            var,
            &[self.calibration.scale],
        ] {
            for v in part {
                out.extend_from_slice(&v.to_le_bytes());
            }
        }
    }

    /// Replaces target, predictor, normaliser, calibration and version with the blob's, after
    /// checking it; on error nothing changes. Under [`crate::Source::ResetStates`] the
    /// calibration scale is not the predictor owner's to give (it comes from whoever holds the
    /// reset buffers, [`Rnd::set_reset_anchor`]), so the local scale is kept.
    pub fn import(&mut self, blob: &[u8]) -> Result<(), BlobError> {
        let header = parse_header(blob)?;
        let expected_hash = self.layout.hash();
        if header.layout_hash != expected_hash {
            return Err(BlobError::LayoutHash {
                expected: expected_hash,
                found: header.layout_hash,
            });
        }
        if blob.len() != self.blob_len() {
            return Err(BlobError::Length {
                expected: self.blob_len(),
                found: blob.len(),
            });
        }
        let payload = &blob[BLOB_HEADER_LEN..];
        if let Some(index) = payload
            .chunks_exact(4)
            .position(|b| !f32::from_le_bytes([b[0], b[1], b[2], b[3]]).is_finite())
        {
            return Err(BlobError::NonFinite { index });
        }
        let count = f64::from_bits(header.norm_count);
        if !(count.is_finite() && count >= 0.0) {
            return Err(BlobError::NonFinite { index: usize::MAX });
        }
        let mut floats = payload
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]));
        let p = self.layout.param_count();
        let l = self.bev_len();
        for (dst, v) in self.target.iter_mut().zip(floats.by_ref().take(p)) {
            *dst = v;
        }
        for (dst, v) in self.predictor.iter_mut().zip(floats.by_ref().take(p)) {
            *dst = v;
        }
        let mean: Vec<f32> = floats.by_ref().take(l).collect();
        let var: Vec<f32> = floats.by_ref().take(l).collect();
        self.normaliser = Normaliser::from_snapshot(count, &mean, &var);
        let scale = floats.next().unwrap_or(0.0);
        if self.calibration.takes_imported(self.cfg.calibration_source) {
            let mut calibration = Calibration::new(self.cfg.calibration_rate);
            calibration.scale = scale;
            self.calibration = calibration;
        }
        self.version = header.version;
        Ok(())
    }

    /// [`Rnd::import`], but only a blob with a strictly newer weights version than the one
    /// loaded ([`BlobError::Stale`] otherwise).
    pub fn import_newer(&mut self, blob: &[u8]) -> Result<(), BlobError> {
        let header = parse_header(blob)?;
        if header.version <= self.version {
            return Err(BlobError::Stale {
                current: self.version,
                found: header.version,
            });
        }
        self.import(blob)
    }
}

/// The fixed header fields of a blob.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BlobHeader {
    /// weights version counter
    pub version: u64,
    /// layout hash
    pub layout_hash: u64,
    /// normaliser count as f64 bits
    pub norm_count: u64,
}

/// Reads and checks magic and format version.
pub fn parse_header(blob: &[u8]) -> Result<BlobHeader, BlobError> {
    let head: &[u8; BLOB_HEADER_LEN] = blob
        .get(..BLOB_HEADER_LEN)
        .and_then(|h| h.try_into().ok())
        .ok_or(BlobError::TooShort {
            got: blob.len(),
            header: BLOB_HEADER_LEN,
        })?;
    let word = |at: usize| {
        let mut b = [0u8; 8];
        b.copy_from_slice(&head[at..at + 8]);
        u64::from_le_bytes(b)
    };
    let magic = [head[0], head[1], head[2], head[3]];
    if magic != BLOB_MAGIC {
        return Err(BlobError::Magic {
            expected: BLOB_MAGIC,
            found: magic,
        });
    }
    let format = u32::from_le_bytes([head[4], head[5], head[6], head[7]]);
    if format != BLOB_FORMAT_VERSION {
        return Err(BlobError::FormatVersion {
            expected: BLOB_FORMAT_VERSION,
            found: format,
        });
    }
    Ok(BlobHeader {
        version: word(8),
        layout_hash: word(16),
        norm_count: word(24),
    })
}
