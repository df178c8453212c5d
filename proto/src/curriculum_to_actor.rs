//! The informative initial-state set `I_k` (curriculum daemon → actors).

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
    /// Explicit padding, zero.
    pub _reserved: u32,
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
            _reserved: 0,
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
    }
}
