//! The informative initial-state set `I_k` (curriculum daemon → actors), with the novelty
//! scale the daemon measured on the reset buffers (the actors' abort check uses it).

use iceoryx2::prelude::ZeroCopySend;

use crate::error::InitialStateSetError;
use crate::layout::MAX_INITIAL_STATES;

/// Up to [`MAX_INITIAL_STATES`] initial-state ids, a count and a version.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, ZeroCopySend)]
#[type_name("proto::InitialStateSet")]
pub struct InitialStateSet {
    /// Version (the daemon's update counter).
    pub version: u64,
    /// Valid ids at the front of `ids`.
    pub count: u32,
    /// `f32::to_bits` of the novelty calibration scale: the mean raw novelty of the
    /// reset-buffer states when the set was computed; 0 = not known yet.
    pub scale_bits: u32,
    /// The ids; entries past `count` are zero.
    pub ids: [u16; MAX_INITIAL_STATES],
}

impl InitialStateSet {
    /// A set of `ids` at `version`.
    pub fn new(version: u64, ids: &[u16]) -> Result<Self, InitialStateSetError> {
        if ids.len() > MAX_INITIAL_STATES {
            return Err(InitialStateSetError::TooMany {
                len: ids.len(),
                max: MAX_INITIAL_STATES,
            });
        }
        let mut set = InitialStateSet {
            version,
            count: ids.len() as u32,
            ..InitialStateSet::default()
        };
        set.ids[..ids.len()].copy_from_slice(ids);
        Ok(set)
    }

    /// The same set carrying novelty scale `scale` (0 or not finite: unknown).
    pub fn with_scale(mut self, scale: f32) -> Self {
        self.scale_bits = if scale.is_finite() && scale > 0.0 {
            scale.to_bits()
        } else {
            0
        };
        self
    }

    /// The novelty scale, if the daemon knew one.
    pub fn scale(&self) -> Option<f32> {
        let s = f32::from_bits(self.scale_bits);
        (s.is_finite() && s > 0.0).then_some(s)
    }

    /// The valid ids (a corrupt count is clamped, never read past the array).
    pub fn ids(&self) -> &[u16] {
        &self.ids[..(self.count as usize).min(MAX_INITIAL_STATES)]
    }
}

impl Default for InitialStateSet {
    fn default() -> Self {
        InitialStateSet {
            version: 0,
            count: 0,
            scale_bits: 0,
            ids: [0; MAX_INITIAL_STATES],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn holds_at_most_the_maximum() {
        let s = InitialStateSet::new(3, &[1, 5, 7]).unwrap();
        assert_eq!((s.version, s.ids()), (3, &[1u16, 5, 7][..]));
        assert!(InitialStateSet::new(0, &[0; MAX_INITIAL_STATES]).is_ok());
        assert!(InitialStateSet::new(0, &[0; MAX_INITIAL_STATES + 1]).is_err());
        let corrupt = InitialStateSet { count: 1000, ..s };
        assert_eq!(corrupt.ids().len(), MAX_INITIAL_STATES);
        assert_eq!(s.scale(), None);
        assert_eq!(s.with_scale(0.25).scale(), Some(0.25));
        assert_eq!(s.with_scale(f32::NAN).scale(), None);
        assert_eq!(s.with_scale(-1.0).scale(), None);
    }
}
