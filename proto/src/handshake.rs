//! Protocol version and the handshake carried in every sample's user header. This build's
//! own handshake (`Handshake::CURRENT`, the default, and `check`) is defined with the layout
//! hash it carries, in `layout_hash.rs`, which knows every payload.

use iceoryx2::prelude::ZeroCopySend;

use crate::error::HandshakeError;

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layout_hash::LAYOUT_HASH;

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
