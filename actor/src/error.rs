//! Errors of the `actor` crate: the episode loop's and the transport's.

use thiserror::Error;

/// Errors of the actor's episode loop and its local learner.
#[derive(Debug, Error)]
pub enum ActorError {
    /// The simulator refused an argument.
    #[error("simulator: {0}")]
    Sim(#[from] sim::SimError),
    /// The learner failed (training halted, bad transition, checkpoint).
    #[error("learner: {0}")]
    Learner(#[from] learner::Error),
    /// The novelty estimator or curriculum failed.
    #[error("novelty: {0}")]
    Novelty(#[from] novelty::Error),
    /// The transport failed.
    #[error("transport: {0}")]
    Transport(#[from] TransportError),
    /// A weight blob could not be imported.
    #[error("weights: {0}")]
    Blob(String),
    /// A configuration value is out of range.
    #[error("configuration: {0}")]
    Config(String),
    /// Reading or writing a run file failed.
    #[error("{0}")]
    Io(String),
    /// A termination request (or the end of the run's budget) stopped the loop; not a failure.
    #[error("stopped")]
    Stopped,
    /// A peer did not come up or went away for longer than allowed.
    #[error("timed out: {0}")]
    Timeout(String),
}

/// A transport operation failed.
#[derive(Debug, Error)]
pub enum TransportError {
    /// The peer that created the service runs another protocol version or payload layout.
    #[error("service {service}: {source}")]
    Handshake {
        /// The service name.
        service: String,
        /// Which fact differs.
        #[source]
        source: proto::HandshakeError,
    },
    /// A sample's header carries another build's handshake (a peer that bypassed the
    /// service-level check).
    #[error("sample on {service}: {source}")]
    SampleHandshake {
        /// The service name.
        service: String,
        /// Which fact differs.
        #[source]
        source: proto::HandshakeError,
    },
    /// A service name iceoryx2 does not accept.
    #[error("invalid service name {name:?}: {cause}")]
    ServiceName {
        /// The name.
        name: String,
        /// iceoryx2's reason.
        cause: String,
    },
    /// Creating the node failed.
    #[error("creating the iceoryx2 node failed: {0}")]
    Node(String),
    /// Opening or creating a service failed for a reason other than a handshake mismatch.
    #[error("opening service {service} failed: {cause}")]
    Open {
        /// The service name.
        service: String,
        /// iceoryx2's reason.
        cause: String,
    },
    /// Creating a port (publisher, subscriber, notifier, listener, waitset) failed.
    #[error("creating {port} on {service} failed: {cause}")]
    Port {
        /// Which port.
        port: &'static str,
        /// The service name.
        service: String,
        /// iceoryx2's reason.
        cause: String,
    },
    /// A send-side operation (loan, send, notify) failed.
    #[error("{op} on {service} failed: {cause}")]
    Send {
        /// The operation.
        op: &'static str,
        /// The service name.
        service: String,
        /// iceoryx2's reason.
        cause: String,
    },
    /// A receive-side operation (receive, wait) failed.
    #[error("{op} on {service} failed: {cause}")]
    Receive {
        /// The operation.
        op: &'static str,
        /// The service name.
        service: String,
        /// iceoryx2's reason.
        cause: String,
    },
    /// A batch larger than the publisher was sized for.
    #[error("batch of {len} records exceeds the configured maximum of {max}")]
    BatchTooLarge {
        /// Records asked for.
        len: usize,
        /// The publisher's limit.
        max: usize,
    },
    /// A weight blob larger than the service was sized for.
    #[error("weight blob of {len} bytes exceeds the configured maximum of {max}")]
    BlobTooLarge {
        /// Bytes given.
        len: usize,
        /// The limit.
        max: usize,
    },
}
