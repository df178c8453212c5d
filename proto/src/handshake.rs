//! Protocol version and the handshake carried in every sample's user header.

use iceoryx2::prelude::ZeroCopySend;

use crate::error::HandshakeError;
use crate::layout_hash::LAYOUT_HASH;

/// Version of the wire protocol. Bump it with any change to a payload, a header or a
/// service's semantics; the layout hash catches the layout changes one forgets to bump for.
pub const PROTOCOL_VERSION: u32 = 4;

/// Who wrote a sample: protocol version and payload layout hash of the writer's build.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, ZeroCopySend)]
#[type_name("proto::Handshake")]
pub struct Handshake {
    /// [`PROTOCOL_VERSION`] of the writer.
    pub protocol_version: u32,
    /// Explicit padding, zero.
    pub _reserved: u32,
    /// [`crate::layout_hash()`] of the writer.
    pub layout_hash: u64,
}

impl Handshake {
    /// This build's handshake.
    pub const CURRENT: Handshake = Handshake {
        protocol_version: PROTOCOL_VERSION,
        _reserved: 0,
        layout_hash: LAYOUT_HASH,
    };

    /// Checks a peer's handshake against this build's.
    pub const fn check(&self) -> Result<(), HandshakeError> {
        self.check_against(&Handshake::CURRENT)
    }

    /// Checks this (peer's) handshake against `ours`.
    pub const fn check_against(&self, ours: &Handshake) -> Result<(), HandshakeError> {
        if self.protocol_version != ours.protocol_version {
            return Err(HandshakeError::ProtocolVersion {
                ours: ours.protocol_version,
                theirs: self.protocol_version,
            });
        }
        if self.layout_hash != ours.layout_hash {
            return Err(HandshakeError::LayoutHash {
                ours: ours.layout_hash,
                theirs: self.layout_hash,
            });
        }
        Ok(())
    }
}

impl Default for Handshake {
    /// This build's handshake, so a loaned sample's header is valid before it is touched.
    fn default() -> Self {
        Handshake::CURRENT
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mismatches_are_typed() {
        assert_eq!(Handshake::default().check(), Ok(()));
        let old = Handshake {
            protocol_version: PROTOCOL_VERSION + 1,
            ..Handshake::CURRENT
        };
        assert!(matches!(
            old.check(),
            Err(HandshakeError::ProtocolVersion { .. })
        ));
        let other = Handshake {
            layout_hash: LAYOUT_HASH ^ 1,
            ..Handshake::CURRENT
        };
        assert!(matches!(
            other.check(),
            Err(HandshakeError::LayoutHash { .. })
        ));
    }
}
