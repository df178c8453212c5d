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
use proto::{Handshake, InitialStateSet, ServiceNames, WeightBlobHeader};

use crate::clock::monotonic_ns;
use crate::error::TransportError;
use crate::transport::service::{check_existing, open_event, open_failure, service_name, verifier};
use crate::transport::sizing::TransportSizing;

fn err(op: &'static str, service: &str, e: &dyn core::fmt::Debug) -> TransportError {
    TransportError::Send {
        op,
        service: service.to_owned(),
        cause: format!("{e:?}"),
    }
}

fn port_err(port: &'static str, service: &str, e: &dyn core::fmt::Debug) -> TransportError {
    TransportError::Port {
        port,
        service: service.to_owned(),
        cause: format!("{e:?}"),
    }
}

fn recv_err(op: &'static str, service: &str, e: &dyn core::fmt::Debug) -> TransportError {
    TransportError::Receive {
        op,
        service: service.to_owned(),
        cause: format!("{e:?}"),
    }
}

fn open_events<S: iceoryx2::service::Service>(
    node: &Node<S>,
    name: &str,
    sizing: &TransportSizing,
) -> Result<iceoryx2::service::port_factory::event::PortFactory<S>, TransportError> {
    open_event(
        node,
        name,
        sizing.broadcast_publishers(),
        sizing.broadcast_subscribers(),
        sizing.max_nodes(),
    )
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

/// The learner's weight broadcaster.
#[derive(Debug)]
pub struct WeightsPublisher<S: iceoryx2::service::Service> {
    publisher: Publisher<S, [u8], WeightBlobHeader>,
    notifier: Notifier<S>,
    service: String,
}

impl<S: iceoryx2::service::Service> WeightsPublisher<S> {
    /// Opens the run's weights service as its writer.
    pub fn open(
        node: &Node<S>,
        names: &ServiceNames,
        sizing: &TransportSizing,
    ) -> Result<Self, TransportError> {
        let service = names.weights();
        let factory = latest_service!(node, &service, sizing, [u8], WeightBlobHeader);
        let publisher = factory
            .publisher_builder()
            .initial_max_slice_len(sizing.max_weight_bytes.max(1))
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .max_loaned_samples(1)
            .create()
            .map_err(|e| port_err("publisher", &service, &e))?;
        let notifier = open_events(node, &names.events("weights"), sizing)?
            .notifier_builder()
            .create()
            .map_err(|e| port_err("notifier", &service, &e))?;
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
            .map_err(|e| err("loan", &self.service, &e))?;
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
            .map_err(|e| err("send", &self.service, &e))?;
        self.notifier
            .notify()
            .map_err(|e| err("notify", &self.service, &e))?;
        Ok(())
    }

    /// Delivers the newest blob to subscribers that joined since the last send.
    pub fn refresh(&self) -> Result<(), TransportError> {
        self.publisher
            .update_connections()
            .map_err(|e| err("update connections", &self.service, &e))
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
    /// Opens the run's weights service as a reader.
    pub fn open(
        node: &Node<S>,
        names: &ServiceNames,
        sizing: &TransportSizing,
    ) -> Result<Self, TransportError> {
        let service = names.weights();
        let factory = latest_service!(node, &service, sizing, [u8], WeightBlobHeader);
        let subscriber = factory
            .subscriber_builder()
            .buffer_size(1)
            .create()
            .map_err(|e| port_err("subscriber", &service, &e))?;
        let listener = open_events(node, &names.events("weights"), sizing)?
            .listener_builder()
            .create()
            .map_err(|e| port_err("listener", &service, &e))?;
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
        let mut newest = None;
        while let Some(s) = self
            .subscriber
            .receive()
            .map_err(|e| recv_err("receive", &self.service, &e))?
        {
            newest = Some(s);
        }
        let Some(sample) = newest else {
            return Ok(None);
        };
        let header = *sample.user_header();
        header
            .handshake
            .check()
            .map_err(|source| TransportError::SampleHandshake {
                service: self.service.clone(),
                source,
            })?;
        on_blob(&header, sample.payload());
        Ok(Some(header.version))
    }

    /// The wake-up listener (attach it to a [`crate::transport::EventLoop`]).
    pub fn listener(&self) -> &Listener<S> {
        &self.listener
    }
}

/// The curriculum daemon's initial-state-set broadcaster.
#[derive(Debug)]
pub struct InitialStatesPublisher<S: iceoryx2::service::Service> {
    publisher: Publisher<S, InitialStateSet, Handshake>,
    notifier: Notifier<S>,
    service: String,
}

impl<S: iceoryx2::service::Service> InitialStatesPublisher<S> {
    /// Opens the run's initial-state service as its writer.
    pub fn open(
        node: &Node<S>,
        names: &ServiceNames,
        sizing: &TransportSizing,
    ) -> Result<Self, TransportError> {
        let service = names.initial_states();
        let factory = latest_service!(node, &service, sizing, InitialStateSet, Handshake);
        let publisher = factory
            .publisher_builder()
            .max_loaned_samples(1)
            .create()
            .map_err(|e| port_err("publisher", &service, &e))?;
        let notifier = open_events(node, &names.events("initial-states"), sizing)?
            .notifier_builder()
            .create()
            .map_err(|e| port_err("notifier", &service, &e))?;
        Ok(InitialStatesPublisher {
            publisher,
            notifier,
            service,
        })
    }

    /// Publishes `set`.
    pub fn publish(&self, set: &InitialStateSet) -> Result<(), TransportError> {
        self.publisher
            .send_copy(*set)
            .map_err(|e| err("send", &self.service, &e))?;
        self.notifier
            .notify()
            .map_err(|e| err("notify", &self.service, &e))?;
        Ok(())
    }

    /// Delivers the newest set to subscribers that joined since the last send.
    pub fn refresh(&self) -> Result<(), TransportError> {
        self.publisher
            .update_connections()
            .map_err(|e| err("update connections", &self.service, &e))
    }
}

/// An actor's view of the newest initial-state set.
#[derive(Debug)]
pub struct InitialStatesSubscriber<S: iceoryx2::service::Service> {
    subscriber: Subscriber<S, InitialStateSet, Handshake>,
    listener: Listener<S>,
    service: String,
}

impl<S: iceoryx2::service::Service> InitialStatesSubscriber<S> {
    /// Opens the run's initial-state service as a reader.
    pub fn open(
        node: &Node<S>,
        names: &ServiceNames,
        sizing: &TransportSizing,
    ) -> Result<Self, TransportError> {
        let service = names.initial_states();
        let factory = latest_service!(node, &service, sizing, InitialStateSet, Handshake);
        let subscriber = factory
            .subscriber_builder()
            .buffer_size(1)
            .create()
            .map_err(|e| port_err("subscriber", &service, &e))?;
        let listener = open_events(node, &names.events("initial-states"), sizing)?
            .listener_builder()
            .create()
            .map_err(|e| port_err("listener", &service, &e))?;
        Ok(InitialStatesSubscriber {
            subscriber,
            listener,
            service,
        })
    }

    /// The newest set that arrived since the last call, if any.
    pub fn take_latest(&self) -> Result<Option<InitialStateSet>, TransportError> {
        let mut newest = None;
        while let Some(s) = self
            .subscriber
            .receive()
            .map_err(|e| recv_err("receive", &self.service, &e))?
        {
            s.user_header()
                .check()
                .map_err(|source| TransportError::SampleHandshake {
                    service: self.service.clone(),
                    source,
                })?;
            newest = Some(*s.payload());
        }
        Ok(newest)
    }

    /// The wake-up listener (attach it to a [`crate::transport::EventLoop`]).
    pub fn listener(&self) -> &Listener<S> {
        &self.listener
    }
}
