//! Opening services with the protocol handshake: every service is created with the attributes
//! `proto-version` and `layout-hash` of its creator's build, and every opener requires its own
//! values. A mismatch is reported as [`TransportError::Handshake`] with both values, never as
//! an opaque open failure and never as misread memory.

use iceoryx2::prelude::*;
use iceoryx2::service::attribute::{AttributeKey, AttributeSet, AttributeValue};
use proto::{Handshake, HandshakeError};

use crate::error::{TransportError, cause};

const KEY_VERSION: &str = "proto-version";
const KEY_HASH: &str = "layout-hash";

/// An iceoryx2 service name from one of [`proto::ServiceNames`]' strings.
pub(crate) fn service_name(name: &str) -> Result<ServiceName, TransportError> {
    ServiceName::new(name).map_err(|e| TransportError::Name {
        what: "service name",
        name: name.to_owned(),
        source: cause(e),
    })
}

fn key(s: &str) -> Result<AttributeKey, TransportError> {
    AttributeKey::try_from(s).map_err(|e| TransportError::Name {
        what: "attribute key",
        name: s.to_owned(),
        source: cause(e),
    })
}

fn value(s: &str) -> Result<AttributeValue, TransportError> {
    AttributeValue::try_from(s).map_err(|e| TransportError::Name {
        what: "attribute value",
        name: s.to_owned(),
        source: cause(e),
    })
}

/// The attributes this build requires (and defines when it creates the service).
pub(crate) fn verifier() -> Result<AttributeVerifier, TransportError> {
    let h = Handshake::CURRENT;
    let defn = |e| TransportError::Name {
        what: "attribute set",
        name: format!("{KEY_VERSION}, {KEY_HASH}"),
        source: cause(e),
    };
    AttributeVerifier::new()
        .require(&key(KEY_VERSION)?, &value(&h.protocol_version.to_string())?)
        .map_err(defn)?
        .require(&key(KEY_HASH)?, &value(&format!("{:016x}", h.layout_hash))?)
        .map_err(defn)
}

/// The handshake a service's creator recorded; `None` where the attributes are missing or
/// unreadable (a service not created through this module).
fn recorded(attrs: &AttributeSet) -> Option<Handshake> {
    let read = |k: &str| -> Option<String> {
        let k = AttributeKey::try_from(k).ok()?;
        attrs.key_value(&k, 0).map(|v| v.to_string())
    };
    Some(Handshake {
        protocol_version: read(KEY_VERSION)?.parse().ok()?,
        _reserved: 0,
        layout_hash: u64::from_str_radix(&read(KEY_HASH)?, 16).ok()?,
    })
}

/// Compares an existing service's recorded handshake with ours.
pub(crate) fn check_existing<S: iceoryx2::service::Service>(
    name: &ServiceName,
    config: &Config,
    pattern: MessagingPattern,
) -> Result<(), TransportError> {
    let Ok(Some(details)) = S::details(name, config, pattern) else {
        return Ok(());
    };
    let mismatch = match recorded(details.static_details.attributes()) {
        Some(theirs) => theirs.check(),
        // A service without our attributes: report it as a version mismatch with version 0.
        None => Err(HandshakeError::ProtocolVersion {
            ours: proto::PROTOCOL_VERSION,
            theirs: 0,
        }),
    };
    mismatch.map_err(|source| TransportError::Handshake {
        service: name.to_string(),
        source,
    })
}

/// Maps an open failure: a handshake mismatch if the existing service shows one, else `Open`.
pub(crate) fn open_failure<S: iceoryx2::service::Service, E>(
    name: &ServiceName,
    config: &Config,
    pattern: MessagingPattern,
    err: E,
) -> TransportError
where
    E: std::error::Error + Send + Sync + 'static,
{
    match check_existing::<S>(name, config, pattern) {
        Err(handshake) => handshake,
        Ok(()) => TransportError::Open {
            service: name.to_string(),
            source: cause(err),
        },
    }
}

/// Opens (or creates) the event service `name` with the handshake attributes.
pub(crate) fn open_event<S: iceoryx2::service::Service>(
    node: &Node<S>,
    name: &str,
    max_notifiers: usize,
    max_listeners: usize,
    max_nodes: usize,
) -> Result<iceoryx2::service::port_factory::event::PortFactory<S>, TransportError> {
    let sname = service_name(name)?;
    check_existing::<S>(&sname, node.config(), MessagingPattern::Event)?;
    node.service_builder(&sname)
        .event()
        .max_notifiers(max_notifiers)
        .max_listeners(max_listeners)
        .max_nodes(max_nodes)
        .open_or_create_with_attributes(&verifier()?)
        .map_err(|e| open_failure::<S, _>(&sname, node.config(), MessagingPattern::Event, e))
}

/// Sleeps on `listener` until notified or `timeout` passes; returns whether it was woken. A
/// signal interrupting the wait is a plain return (the caller checks its stop flag).
pub(crate) fn wait_on<S: iceoryx2::service::Service>(
    listener: &iceoryx2::port::listener::Listener<S>,
    timeout: std::time::Duration,
    service: &str,
) -> Result<bool, TransportError> {
    match listener.timed_wait(|_| {}, timeout) {
        Ok(n) => Ok(n > 0),
        Err(iceoryx2::port::listener::ListenerWaitError::InterruptSignal) => Ok(false),
        Err(e) => Err(TransportError::Receive {
            op: "wait",
            service: service.to_owned(),
            source: cause(e),
        }),
    }
}

/// Checks the handshake a sample's writer put in its header.
pub(crate) fn check_sample(h: &Handshake, service: &str) -> Result<(), TransportError> {
    h.check().map_err(|source| TransportError::SampleHandshake {
        service: service.to_owned(),
        source,
    })
}
