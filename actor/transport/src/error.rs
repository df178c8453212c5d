//! The transport's one error enum: every iceoryx2 failure keeps iceoryx2's error as its
//! source, with the service (and port or operation) it happened on.

use thiserror::Error;

/// iceoryx2's own error behind a [`TransportError`].
pub type Cause = Box<dyn std::error::Error + Send + Sync + 'static>;

/// A transport operation failed.
#[derive(Debug, Error)]
pub enum TransportError {
    /// The peer that created the service runs another protocol version or payload layout.
    #[error("service {service}")]
    Handshake {
        /// The service name.
        service: String,
        /// Which fact differs.
        #[source]
        source: proto::HandshakeError,
    },
    /// A sample's header carries another build's handshake (a peer that bypassed the
    /// service-level check).
    #[error("sample on {service}")]
    SampleHandshake {
        /// The service name.
        service: String,
        /// Which fact differs.
        #[source]
        source: proto::HandshakeError,
    },
    /// A name (service, node, attribute key or value) iceoryx2 does not accept.
    #[error("invalid {what} {name:?}")]
    Name {
        /// What the name was for.
        what: &'static str,
        /// The name.
        name: String,
        /// iceoryx2's reason.
        #[source]
        source: Cause,
    },
    /// Creating the node failed.
    #[error("creating the iceoryx2 node failed")]
    Node(#[source] Cause),
    /// Opening or creating a service failed for a reason other than a handshake mismatch.
    #[error("opening service {service} failed")]
    Open {
        /// The service name.
        service: String,
        /// iceoryx2's reason.
        #[source]
        source: Cause,
    },
    /// Creating a port (publisher, subscriber, notifier, listener, waitset) failed.
    #[error("creating {port} on {service} failed")]
    Port {
        /// Which port.
        port: &'static str,
        /// The service name (empty for a waitset).
        service: String,
        /// iceoryx2's reason.
        #[source]
        source: Cause,
    },
    /// A send-side operation (loan, send, notify, connection update) failed.
    #[error("{op} on {service} failed")]
    Send {
        /// The operation.
        op: &'static str,
        /// The service name.
        service: String,
        /// iceoryx2's reason.
        #[source]
        source: Cause,
    },
    /// A receive-side operation (receive, wait) failed.
    #[error("{op} on {service} failed")]
    Receive {
        /// The operation.
        op: &'static str,
        /// The service name (empty for a waitset).
        service: String,
        /// iceoryx2's reason.
        #[source]
        source: Cause,
    },
    /// A batch larger than the publisher was sized for.
    #[error("batch of {len} records exceeds the configured maximum of {max}")]
    BatchTooLarge {
        /// Records asked for.
        len: usize,
        /// The publisher's limit.
        max: usize,
    },
}

/// Boxes iceoryx2's error as a [`Cause`].
pub(crate) fn cause(e: impl std::error::Error + Send + Sync + 'static) -> Cause {
    Box::new(e)
}
