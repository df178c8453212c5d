//! Latest-value broadcasts: policy weights (learner → actors) and the informative
//! initial-state set (curriculum daemon → actors).
//!
//! Pub/sub with history 1, subscriber buffer 1 and safe overflow on: a reader that falls
//! behind sees only the newest value (older ones are worthless), the writer never blocks, and
//! a late joiner gets the newest value once the writer next sends or calls `refresh`.

use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::*;
use proto::{Handshake, InitialStateSet, LearnerStatus, ServiceNames, WeightBlobHeader};

use crate::clock::monotonic_ns;
use crate::error::TransportError;
use crate::service::{
    check_existing, check_sample, open_event, open_failure, service_name, verifier, wait_on,
};
use crate::sizing::TransportSizing;

type StdError = dyn std::error::Error + Send + Sync + 'static;

fn err<E: Into<Box<StdError>>>(op: &'static str, service: &str, e: E) -> TransportError {
    TransportError::Send {
        op,
        service: service.to_owned(),
        source: e.into(),
    }
}

fn port_err<E: Into<Box<StdError>>>(port: &'static str, service: &str, e: E) -> TransportError {
    TransportError::Port {
        port,
        service: service.to_owned(),
        source: e.into(),
    }
}

fn recv_err<E: Into<Box<StdError>>>(op: &'static str, service: &str, e: E) -> TransportError {
    TransportError::Receive {
        op,
        service: service.to_owned(),
        source: e.into(),
    }
}

fn open_events<S: iceoryx2::service::Service>(
    node: &Node<S>,
    names: &ServiceNames,
    topic: &str,
    sizing: &TransportSizing,
) -> Result<iceoryx2::service::port_factory::event::PortFactory<S>, TransportError> {
    open_event(
        node,
        &names.events(topic),
        sizing.broadcast_publishers(),
        sizing.broadcast_subscribers(),
        sizing.max_nodes(),
    )
}

/// The writer's wake-up notifier of the broadcast `service` (event topic `topic`).
fn notifier<S: iceoryx2::service::Service>(
    node: &Node<S>,
    names: &ServiceNames,
    topic: &str,
    sizing: &TransportSizing,
    service: &str,
) -> Result<Notifier<S>, TransportError> {
    open_events(node, names, topic, sizing)?
        .notifier_builder()
        .create()
        .map_err(|e| port_err("notifier", service, e))
}

/// A reader's wake-up listener of the broadcast `service` (event topic `topic`).
fn listener<S: iceoryx2::service::Service>(
    node: &Node<S>,
    names: &ServiceNames,
    topic: &str,
    sizing: &TransportSizing,
    service: &str,
) -> Result<Listener<S>, TransportError> {
    open_events(node, names, topic, sizing)?
        .listener_builder()
        .create()
        .map_err(|e| port_err("listener", service, e))
}

macro_rules! latest_service {
    ($node:expr, $name:expr, $sizing:expr, $payload:ty, $header:ty) => {{
        let name = service_name($name)?;
        let pattern = MessagingPattern::PublishSubscribe;
        check_existing::<S>(&name, $node.config(), pattern)?;
        $node
            .service_builder(&name)
            .publish_subscribe::<$payload>()
            .user_header::<$header>()
            .enable_safe_overflow(true)
            .history_size(1)
            .subscriber_max_buffer_size(1)
            .subscriber_max_borrowed_samples(1)
            .max_publishers($sizing.broadcast_publishers())
            .max_subscribers($sizing.broadcast_subscribers())
            .max_nodes($sizing.max_nodes())
            .open_or_create_with_attributes(&verifier()?)
            .map_err(|e| open_failure::<S, _>(&name, $node.config(), pattern, e))?
    }};
}

/// Which weights.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Weights {
    /// The SAC policy (learner → actors).
    Policy,
    /// The RND predictor (learner → actors, curriculum daemon).
    Predictor,
}

impl Weights {
    fn service(self, names: &ServiceNames) -> String {
        match self {
            Weights::Policy => names.weights(),
            Weights::Predictor => names.predictor_weights(),
        }
    }

    fn topic(self) -> &'static str {
        match self {
            Weights::Policy => "weights",
            Weights::Predictor => "predictor-weights",
        }
    }
}

/// The learner's weight broadcaster.
#[derive(Debug)]
pub struct WeightsPublisher<S: iceoryx2::service::Service> {
    publisher: Publisher<S, [u8], WeightBlobHeader>,
    notifier: Notifier<S>,
    service: String,
}

impl<S: iceoryx2::service::Service> WeightsPublisher<S> {
    /// Opens the run's `which` weights service as its writer.
    pub fn open(
        node: &Node<S>,
        names: &ServiceNames,
        sizing: &TransportSizing,
        which: Weights,
    ) -> Result<Self, TransportError> {
        let service = which.service(names);
        let factory = latest_service!(node, &service, sizing, [u8], WeightBlobHeader);
        let publisher = factory
            .publisher_builder()
            .initial_max_slice_len(sizing.max_weight_bytes.max(1))
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .max_loaned_samples(1)
            .create()
            .map_err(|e| port_err("publisher", &service, e))?;
        let notifier = notifier(node, names, which.topic(), sizing, &service)?;
        Ok(WeightsPublisher {
            publisher,
            notifier,
            service,
        })
    }

    /// Publishes weight blob `bytes` as `version` (one copy, into shared memory).
    pub fn publish(
        &self,
        version: u64,
        blob_layout_hash: u64,
        bytes: &[u8],
    ) -> Result<(), TransportError> {
        let mut sample = self
            .publisher
            .loan_slice_uninit(bytes.len())
            .map_err(|e| err("loan", &self.service, e))?;
        *sample.user_header_mut() = WeightBlobHeader {
            handshake: Handshake::CURRENT,
            version,
            blob_layout_hash,
            byte_len: bytes.len() as u64,
            stamp_ns: monotonic_ns(),
        };
        sample
            .write_from_slice(bytes)
            .send()
            .map_err(|e| err("send", &self.service, e))?;
        self.notifier
            .notify()
            .map_err(|e| err("notify", &self.service, e))?;
        Ok(())
    }

    /// Delivers the newest blob to subscribers that joined since the last send.
    pub fn refresh(&self) -> Result<(), TransportError> {
        self.publisher
            .update_connections()
            .map_err(|e| err("update connections", &self.service, e))
    }
}

/// An actor's view of the newest weights.
#[derive(Debug)]
pub struct WeightsSubscriber<S: iceoryx2::service::Service> {
    subscriber: Subscriber<S, [u8], WeightBlobHeader>,
    listener: Listener<S>,
    service: String,
}

impl<S: iceoryx2::service::Service> WeightsSubscriber<S> {
    /// Opens the run's `which` weights service as a reader.
    pub fn open(
        node: &Node<S>,
        names: &ServiceNames,
        sizing: &TransportSizing,
        which: Weights,
    ) -> Result<Self, TransportError> {
        let service = which.service(names);
        let factory = latest_service!(node, &service, sizing, [u8], WeightBlobHeader);
        let subscriber = factory
            .subscriber_builder()
            .buffer_size(1)
            .create()
            .map_err(|e| port_err("subscriber", &service, e))?;
        let listener = listener(node, names, which.topic(), sizing, &service)?;
        Ok(WeightsSubscriber {
            subscriber,
            listener,
            service,
        })
    }

    /// If a blob newer than what was read before arrived, hands the newest one to
    /// `on_blob(header, bytes)` (borrowed from shared memory) and returns its version.
    pub fn take_latest<F>(&self, on_blob: F) -> Result<Option<u64>, TransportError>
    where
        F: FnOnce(&WeightBlobHeader, &[u8]),
    {
        // Hold at most one borrowed blob: the service lends one sample per subscriber, and
        // receiving while holding one fails with `ExceedsMaxBorrows` whenever a second is
        // queued (seen once in the runtime's restart test: a restarted actor found the
        // history value and a fresh one queued at once). A blob with a newer one behind it
        // is released unread.
        let sample = loop {
            let Some(s) = self
                .subscriber
                .receive()
                .map_err(|e| recv_err("receive", &self.service, e))?
            else {
                return Ok(None);
            };
            let more = self
                .subscriber
                .has_samples()
                .map_err(|e| recv_err("has_samples", &self.service, e))?;
            if !more {
                break s;
            }
        };
        let header = *sample.user_header();
        check_sample(&header.handshake, &self.service)?;
        on_blob(&header, sample.payload());
        Ok(Some(header.version))
    }

    /// The wake-up listener (attach it to a [`crate::EventLoop`]).
    pub fn listener(&self) -> &Listener<S> {
        &self.listener
    }
}

/// A latest-value broadcaster of a small fixed-size value (initial-state sets, learner
/// status), with the handshake in the user header.
#[derive(Debug)]
pub struct LatestPublisher<S: iceoryx2::service::Service, T: LatestValue> {
    publisher: Publisher<S, T, Handshake>,
    notifier: Notifier<S>,
    service: String,
}

/// A value carried by a latest-value service: its service and event topic names.
pub trait LatestValue: Copy + core::fmt::Debug + ZeroCopySend + 'static {
    /// The pub/sub service name of this value in run `names`.
    fn service(names: &ServiceNames) -> String;
    /// The topic of its wake-up event.
    const TOPIC: &'static str;
    /// Samples a subscriber keeps (1: only the newest matters).
    const DEPTH: usize = 1;
}

impl LatestValue for InitialStateSet {
    fn service(names: &ServiceNames) -> String {
        names.initial_states()
    }
    const TOPIC: &'static str = "initial-states";
}

impl LatestValue for LearnerStatus {
    fn service(names: &ServiceNames) -> String {
        names.learner_status()
    }
    const TOPIC: &'static str = "learner-status";
}

/// The run's service for `T`, opened or created with the latest-value settings.
fn value_service<S: iceoryx2::service::Service, T: LatestValue>(
    node: &Node<S>,
    names: &ServiceNames,
    sizing: &TransportSizing,
) -> Result<
    (
        String,
        iceoryx2::service::port_factory::publish_subscribe::PortFactory<S, T, Handshake>,
    ),
    TransportError,
> {
    let service = T::service(names);
    let factory = latest_service!(node, &service, sizing, T, Handshake);
    Ok((service, factory))
}

impl<S: iceoryx2::service::Service, T: LatestValue> LatestPublisher<S, T> {
    /// Opens the run's service for `T` as its writer.
    pub fn open(
        node: &Node<S>,
        names: &ServiceNames,
        sizing: &TransportSizing,
    ) -> Result<Self, TransportError> {
        let (service, factory) = value_service::<S, T>(node, names, sizing)?;
        let publisher = factory
            .publisher_builder()
            .max_loaned_samples(1)
            .create()
            .map_err(|e| port_err("publisher", &service, e))?;
        let notifier = notifier(node, names, T::TOPIC, sizing, &service)?;
        Ok(LatestPublisher {
            publisher,
            notifier,
            service,
        })
    }

    /// Publishes `value` and wakes the readers.
    pub fn publish(&self, value: &T) -> Result<(), TransportError> {
        self.publisher
            .send_copy(*value)
            .map_err(|e| err("send", &self.service, e))?;
        self.notifier
            .notify()
            .map_err(|e| err("notify", &self.service, e))?;
        Ok(())
    }

    /// Delivers the newest value to subscribers that joined since the last send.
    pub fn refresh(&self) -> Result<(), TransportError> {
        self.publisher
            .update_connections()
            .map_err(|e| err("update connections", &self.service, e))
    }
}

/// A reader of the newest value of `T`.
#[derive(Debug)]
pub struct LatestSubscriber<S: iceoryx2::service::Service, T: LatestValue> {
    subscriber: Subscriber<S, T, Handshake>,
    listener: Listener<S>,
    service: String,
}

impl<S: iceoryx2::service::Service, T: LatestValue> LatestSubscriber<S, T> {
    /// Opens the run's service for `T` as a reader.
    pub fn open(
        node: &Node<S>,
        names: &ServiceNames,
        sizing: &TransportSizing,
    ) -> Result<Self, TransportError> {
        let (service, factory) = value_service::<S, T>(node, names, sizing)?;
        let subscriber = factory
            .subscriber_builder()
            .buffer_size(1)
            .create()
            .map_err(|e| port_err("subscriber", &service, e))?;
        let listener = listener(node, names, T::TOPIC, sizing, &service)?;
        Ok(LatestSubscriber {
            subscriber,
            listener,
            service,
        })
    }

    /// The newest value that arrived since the last call, if any.
    pub fn take_latest(&self) -> Result<Option<T>, TransportError> {
        let mut newest = None;
        while let Some(s) = self
            .subscriber
            .receive()
            .map_err(|e| recv_err("receive", &self.service, e))?
        {
            check_sample(s.user_header(), &self.service)?;
            newest = Some(*s.payload());
        }
        Ok(newest)
    }

    /// Blocks until the writer notifies or `timeout` passes (no spinning).
    pub fn wait(&self, timeout: std::time::Duration) -> Result<(), TransportError> {
        wait_on(&self.listener, timeout, &self.service).map(|_| ())
    }

    /// The wake-up listener (attach it to a [`crate::EventLoop`]).
    pub fn listener(&self) -> &Listener<S> {
        &self.listener
    }
}

/// The curriculum daemon's initial-state-set broadcaster.
pub type InitialStatesPublisher<S> = LatestPublisher<S, InitialStateSet>;
/// An actor's view of the newest initial-state set.
pub type InitialStatesSubscriber<S> = LatestSubscriber<S, InitialStateSet>;
/// The learner's status broadcaster.
pub type LearnerStatusPublisher<S> = LatestPublisher<S, LearnerStatus>;
/// A view of the learner's newest status.
pub type LearnerStatusSubscriber<S> = LatestSubscriber<S, LearnerStatus>;
