//! Weights + normaliser + calibration as one flat little-endian blob, for publishing the
//! predictor to actors and the curriculum daemon.
//!
//! ```text
//! offset  size  field
//!      0    32  proto::RndBlobHeader: magic "RNDW", format version (u32, currently 1),
//!               weights version counter (u64: predictor updates applied), layout hash
//!               (u64, FNV-1a of Layout::description), normaliser state count (f64 bits)
//!     32   4·n  f32 payload: target params, predictor params,
//!               normaliser mean (84·84·C), normaliser variance (84·84·C), calibration scale
//! ```
//! Import checks magic, format version, layout hash and exact length before touching
//! anything, and refuses non-finite values; export → import reproduces novelty bit for bit.

use crate::calibration::Calibration;
use crate::error::BlobError;
use crate::normaliser::Normaliser;
use crate::rnd::Rnd;

pub use proto::weight_blob::{BLOB_HEADER_LEN, RndBlobHeader};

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
        RndBlobHeader {
            version: self.version,
            layout_hash: self.layout.hash(),
            norm_count: self.normaliser.count().to_bits(),
        }
        .write(out);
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
        let header = RndBlobHeader::read(blob)?;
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
        self.weights_changed();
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
        let header = RndBlobHeader::read(blob)?;
        if header.version <= self.version {
            return Err(BlobError::Stale {
                current: self.version,
                found: header.version,
            });
        }
        self.import(blob)
    }
}
