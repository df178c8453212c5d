//! The transition stream: actors publish batches of [`proto::Transition`] records written in place
//! into loaned shared memory; consumers receive them without a copy.
//!
//! Drop policy: safe overflow is off and the publisher discards a batch for a subscriber
//! whose queue is full, so a slow consumer never stalls an actor and never silently loses the
//! *oldest* data either. Every batch not delivered is counted on both sides: the publisher
//! counts `subscribers - delivered` per send, the subscriber counts gaps in each publisher's
//! batch sequence.

use std::collections::HashMap;
use std::mem::MaybeUninit;

use iceoryx2::port::ReceiveError;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::sample::Sample;
use iceoryx2::sample_mut::SampleMut;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory as PubSubFactory;
pub use proto::SourceStats;
use proto::{BatchHeader, Handshake, ServiceNames, Transition};

use crate::clock::monotonic_ns;
use crate::error::{TransportError, cause};
use crate::service::{
    check_existing, check_sample, open_event, open_failure, service_name, verifier, wait_on,
};
use crate::sizing::TransportSizing;

type Factory<S> = PubSubFactory<S, [Transition], BatchHeader>;

/// Samples a subscriber may hold per publisher connection.
const BORROWS: usize = 2;

/// Which transition stream.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stream {
    /// Forward-phase transitions, actors → learner.
    Forward,
    /// States the rule-based agent passed after an abort, actors → curriculum daemon.
    ResetStates,
}

impl Stream {
    fn service(self, names: &ServiceNames) -> String {
        match self {
            Stream::Forward => names.transitions(),
            Stream::ResetStates => names.reset_states(),
        }
    }

    fn topic(self) -> &'static str {
        match self {
            Stream::Forward => "transitions",
            Stream::ResetStates => "reset-states",
        }
    }
}

/// Opens (or creates) the transition pub/sub service sized by `sizing`.
fn open_service<S: iceoryx2::service::Service>(
    node: &Node<S>,
    names: &ServiceNames,
    sizing: &TransportSizing,
    stream: Stream,
) -> Result<Factory<S>, TransportError> {
    let name = service_name(&stream.service(names))?;
    let pattern = MessagingPattern::PublishSubscribe;
    check_existing::<S>(&name, node.config(), pattern)?;
    node.service_builder(&name)
        .publish_subscribe::<[Transition]>()
        .user_header::<BatchHeader>()
        .enable_safe_overflow(false)
        .history_size(0)
        .subscriber_max_buffer_size(sizing.subscriber_buffer_batches)
        .subscriber_max_borrowed_samples(BORROWS)
        .max_publishers(sizing.actor_publishers())
        .max_subscribers(sizing.actor_subscribers())
        .max_nodes(sizing.max_nodes())
        .open_or_create_with_attributes(&verifier()?)
        .map_err(|e| open_failure::<S, _>(&name, node.config(), pattern, e))
}

fn open_wakeup<S: iceoryx2::service::Service>(
    node: &Node<S>,
    names: &ServiceNames,
    sizing: &TransportSizing,
    stream: Stream,
) -> Result<iceoryx2::service::port_factory::event::PortFactory<S>, TransportError> {
    open_event(
        node,
        &names.events(stream.topic()),
        sizing.actor_publishers(),
        sizing.actor_subscribers(),
        sizing.max_nodes(),
    )
}

/// What one send achieved.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Delivery {
    /// Subscribers that received the batch.
    pub delivered_to: usize,
    /// Subscribers connected when it was sent.
    pub subscribers: usize,
    /// Records not delivered: `(subscribers - delivered_to) * records`.
    pub dropped_records: u64,
}

/// Running totals of a publisher.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PublishStats {
    /// Batches sent.
    pub batches: u64,
    /// Records sent.
    pub records: u64,
    /// Batch deliveries refused by full subscriber queues (one per subscriber and batch).
    pub dropped_batches: u64,
    /// Record deliveries refused by full subscriber queues.
    pub dropped_records: u64,
}

/// An actor's end of the transition stream.
#[derive(Debug)]
pub struct TransitionPublisher<S: iceoryx2::service::Service> {
    factory: Factory<S>,
    publisher: Publisher<S, [Transition], BatchHeader>,
    notifier: Notifier<S>,
    actor_id: u16,
    incarnation: u16,
    seq: u64,
    max_batch: usize,
    stats: PublishStats,
    service: String,
}

impl<S: iceoryx2::service::Service> TransitionPublisher<S> {
    /// Opens the run's forward transition stream for actor `actor_id` (first process).
    pub fn open(
        node: &Node<S>,
        names: &ServiceNames,
        sizing: &TransportSizing,
        actor_id: u16,
    ) -> Result<Self, TransportError> {
        Self::open_stream(node, names, sizing, Stream::Forward, actor_id, 1)
    }

    /// Opens `stream` for process `incarnation` (1, 2, … over restarts) of actor `actor_id`.
    pub fn open_stream(
        node: &Node<S>,
        names: &ServiceNames,
        sizing: &TransportSizing,
        stream: Stream,
        actor_id: u16,
        incarnation: u16,
    ) -> Result<Self, TransportError> {
        let service = stream.service(names);
        let factory = open_service(node, names, sizing, stream)?;
        let port_err = |port, e: Box<dyn std::error::Error + Send + Sync>| TransportError::Port {
            port,
            service: service.clone(),
            source: e,
        };
        let publisher = factory
            .publisher_builder()
            .initial_max_slice_len(sizing.max_batch_records)
            .allocation_strategy(AllocationStrategy::Static)
            .backpressure_strategy(BackpressureStrategy::DiscardData)
            .max_loaned_samples(2)
            .create()
            .map_err(|e| port_err("publisher", cause(e)))?;
        let notifier = open_wakeup(node, names, sizing, stream)?
            .notifier_builder()
            .create()
            .map_err(|e| port_err("notifier", cause(e)))?;
        Ok(TransitionPublisher {
            factory,
            publisher,
            notifier,
            actor_id,
            incarnation,
            seq: 0,
            max_batch: sizing.max_batch_records,
            stats: PublishStats::default(),
            service,
        })
    }

    /// Loans a batch of `len` records in shared memory, zeroes each record in place, lets
    /// `fill(i, record)` write record `i` there, stamps the header and sends. No
    /// serialisation, no copy.
    pub fn publish_with<F>(&mut self, len: usize, mut fill: F) -> Result<Delivery, TransportError>
    where
        F: FnMut(usize, &mut Transition),
    {
        let mut batch = self.loan(len)?;
        for i in 0..len {
            fill(i, batch.next_record());
        }
        self.send(batch)
    }

    /// Loans a zeroed batch of the largest size, to be filled record by record across
    /// simulator steps ([`OpenBatch::next_record`]: the simulator renders straight into it)
    /// and sent with [`Self::send`] when full.
    pub fn loan_batch(&mut self) -> Result<OpenBatch<S>, TransportError> {
        self.loan(self.max_batch)
    }

    fn loan(&mut self, len: usize) -> Result<OpenBatch<S>, TransportError> {
        if len > self.max_batch {
            return Err(TransportError::BatchTooLarge {
                len,
                max: self.max_batch,
            });
        }
        let mut sample = self
            .publisher
            .loan_slice_uninit(len)
            .map_err(|e| self.send_err("loan", e))?;
        for slot in sample.payload_mut().iter_mut() {
            zeroed_in_place(slot);
        }
        // SAFETY: every element was initialised by `zeroed_in_place` above.
        let sample = unsafe { sample.assume_init() };
        Ok(OpenBatch { sample, filled: 0 })
    }

    /// Sends the filled records of `batch` (the header's `count`; unfilled records stay
    /// zero and are ignored by subscribers). An empty batch is released unsent.
    pub fn send(&mut self, batch: OpenBatch<S>) -> Result<Delivery, TransportError> {
        if batch.filled == 0 {
            return Ok(Delivery::default());
        }
        let (seq, actor_id, incarnation) = (self.seq, self.actor_id, self.incarnation);
        let d = self.send_as(batch, seq, actor_id, incarnation)?;
        self.seq += 1;
        Ok(d)
    }

    /// Sends `records` of another host's actor process under that process's own header
    /// (`seq`, `actor_id`, `incarnation`), stamped with this host's clock: a bridge passing
    /// a remote actor's batch on, so the consumer's per-process books and credit work as
    /// for a local actor. This publisher's own sequence does not move.
    pub fn relay(
        &mut self,
        seq: u64,
        actor_id: u16,
        incarnation: u16,
        records: &[Transition],
    ) -> Result<Delivery, TransportError> {
        let mut batch = self.loan(records.len())?;
        for r in records {
            batch.next_record().clone_from(r);
        }
        self.send_as(batch, seq, actor_id, incarnation)
    }

    fn send_as(
        &mut self,
        batch: OpenBatch<S>,
        seq: u64,
        actor_id: u16,
        incarnation: u16,
    ) -> Result<Delivery, TransportError> {
        let OpenBatch {
            mut sample,
            filled: len,
        } = batch;
        if len == 0 {
            return Ok(Delivery::default());
        }
        *sample.user_header_mut() = BatchHeader {
            handshake: Handshake::CURRENT,
            seq,
            stamp_ns: monotonic_ns(),
            count: len as u32,
            actor_id,
            incarnation,
        };
        let subscribers = self.factory.dynamic_config().number_of_subscribers();
        let delivered_to = sample.send().map_err(|e| self.send_err("send", e))?;
        let missed = subscribers.saturating_sub(delivered_to) as u64;
        self.stats.batches += 1;
        self.stats.records += len as u64;
        self.stats.dropped_batches += missed;
        self.stats.dropped_records += missed * len as u64;
        if delivered_to > 0 {
            self.notifier
                .notify()
                .map_err(|e| self.send_err("notify", e))?;
        }
        Ok(Delivery {
            delivered_to,
            subscribers,
            dropped_records: missed * len as u64,
        })
    }

    /// Sequence number the next batch will carry (= batches sent by this process).
    pub fn next_seq(&self) -> u64 {
        self.seq
    }

    /// Subscribers connected now.
    pub fn subscribers(&self) -> usize {
        self.factory.dynamic_config().number_of_subscribers()
    }

    /// Sends copies of `records` (tests and tools; actors use [`Self::publish_with`]).
    pub fn publish(&mut self, records: &[Transition]) -> Result<Delivery, TransportError> {
        self.publish_with(records.len(), |i, r| r.clone_from(&records[i]))
    }

    /// Totals so far.
    pub fn stats(&self) -> PublishStats {
        self.stats
    }

    fn send_err<E>(&self, op: &'static str, e: E) -> TransportError
    where
        E: std::error::Error + Send + Sync + 'static,
    {
        TransportError::Send {
            op,
            service: self.service.clone(),
            source: cause(e),
        }
    }
}

/// A loaned batch being filled: records are zero until written.
#[derive(Debug)]
pub struct OpenBatch<S: iceoryx2::service::Service> {
    sample: SampleMut<S, [Transition], BatchHeader>,
    filled: usize,
}

impl<S: iceoryx2::service::Service> OpenBatch<S> {
    /// Records filled so far.
    pub fn len(&self) -> usize {
        self.filled
    }

    /// Whether no record has been filled.
    pub fn is_empty(&self) -> bool {
        self.filled == 0
    }

    /// Whether every record has been filled.
    pub fn is_full(&self) -> bool {
        self.filled == self.sample.payload().len()
    }

    /// The record being filled (the first unfilled one), without committing it. Callers send
    /// a full batch before asking again; a full batch hands out its last record.
    pub fn current(&mut self) -> &mut Transition {
        let last = self.sample.payload().len().saturating_sub(1);
        let i = self.filled.min(last);
        &mut self.sample.payload_mut()[i]
    }

    /// Commits the current record (the next call to [`Self::current`] gives the next one).
    pub fn commit(&mut self) {
        self.filled = (self.filled + 1).min(self.sample.payload().len());
    }

    /// The next record, committed (for callers that fill a record in one go).
    pub fn next_record(&mut self) -> &mut Transition {
        let i = self
            .filled
            .min(self.sample.payload().len().saturating_sub(1));
        self.commit();
        &mut self.sample.payload_mut()[i]
    }
}

/// Zeroes one loaned record in place and hands it out initialised.
fn zeroed_in_place(slot: &mut MaybeUninit<Transition>) -> &mut Transition {
    // SAFETY: `slot` is valid for writes of one `Transition`; the all-zero bit pattern is a
    // valid `Transition` (it holds only integers, floats and arrays of them), so after the
    // write the slot is initialised and may be borrowed as `&mut Transition`.
    unsafe {
        slot.as_mut_ptr().write_bytes(0, 1);
        slot.assume_init_mut()
    }
}

/// Running totals of a subscriber.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ReceiveStats {
    /// Batches received.
    pub batches: u64,
    /// Records received.
    pub records: u64,
    /// Batches missing from the publishers' sequences (dropped for this subscriber).
    pub lost_batches: u64,
}

/// A consumer's end of the transition stream (learner, curriculum daemon).
#[derive(Debug)]
pub struct TransitionSubscriber<S: iceoryx2::service::Service> {
    subscriber: Subscriber<S, [Transition], BatchHeader>,
    /// Samples taken from the queues but not yet handed out (at most `BORROWS` per
    /// publisher), so the oldest batch of *any* actor goes first: iceoryx2's `receive`
    /// scans publisher connections in a fixed order and would serve the first busy actor
    /// forever.
    pending: Vec<Sample<S, [Transition], BatchHeader>>,
    listener: Listener<S>,
    sources: HashMap<(u16, u16), SourceStats>,
    stats: ReceiveStats,
    service: String,
}

impl<S: iceoryx2::service::Service> TransitionSubscriber<S> {
    /// Opens the run's forward transition stream as a consumer.
    pub fn open(
        node: &Node<S>,
        names: &ServiceNames,
        sizing: &TransportSizing,
    ) -> Result<Self, TransportError> {
        Self::open_stream(node, names, sizing, Stream::Forward)
    }

    /// Opens `stream` as a consumer.
    pub fn open_stream(
        node: &Node<S>,
        names: &ServiceNames,
        sizing: &TransportSizing,
        stream: Stream,
    ) -> Result<Self, TransportError> {
        let service = stream.service(names);
        let port_err = |port, e: Box<dyn std::error::Error + Send + Sync>| TransportError::Port {
            port,
            service: service.clone(),
            source: e,
        };
        let subscriber = open_service(node, names, sizing, stream)?
            .subscriber_builder()
            .buffer_size(sizing.subscriber_buffer_batches)
            .create()
            .map_err(|e| port_err("subscriber", cause(e)))?;
        let listener = open_wakeup(node, names, sizing, stream)?
            .listener_builder()
            .create()
            .map_err(|e| port_err("listener", cause(e)))?;
        Ok(TransitionSubscriber {
            subscriber,
            listener,
            pending: Vec::with_capacity(BORROWS * sizing.actor_publishers()),
            sources: HashMap::new(),
            stats: ReceiveStats::default(),
            service,
        })
    }

    /// Hands every queued batch to `on_batch(header, records)` (records borrowed from shared
    /// memory, released after the call). Returns the number of batches handled. A batch
    /// from another build is refused with [`TransportError::SampleHandshake`].
    pub fn drain<F>(&mut self, mut on_batch: F) -> Result<usize, TransportError>
    where
        F: FnMut(&BatchHeader, &[Transition]),
    {
        let mut n = 0;
        while self.receive_one(&mut on_batch)? {
            n += 1;
        }
        Ok(n)
    }

    /// Hands the oldest queued batch of any publisher (by send stamp), if there is one, to
    /// `on_batch`; returns whether there was one.
    pub fn receive_one<F>(&mut self, on_batch: F) -> Result<bool, TransportError>
    where
        F: FnOnce(&BatchHeader, &[Transition]),
    {
        // Take what is queued, up to the borrow limit of every connection.
        while self.pending.len() < self.pending.capacity() {
            match self.subscriber.receive() {
                Ok(Some(s)) => self.pending.push(s),
                Ok(None) | Err(ReceiveError::ExceedsMaxBorrows) => break,
                Err(e) => {
                    return Err(TransportError::Receive {
                        op: "receive",
                        service: self.service.clone(),
                        source: cause(e),
                    });
                }
            }
        }
        let Some(oldest) = self
            .pending
            .iter()
            .enumerate()
            .min_by_key(|(_, s)| s.user_header().stamp_ns)
            .map(|(i, _)| i)
        else {
            return Ok(false);
        };
        let sample = self.pending.swap_remove(oldest);
        let header = *sample.user_header();
        check_sample(&header.handshake, &self.service)?;
        let src = self
            .sources
            .entry((header.actor_id, header.incarnation))
            .or_insert(SourceStats {
                actor_id: header.actor_id,
                incarnation: header.incarnation,
                next_seq: header.seq,
                ..SourceStats::default()
            });
        let lost = header.seq.saturating_sub(src.next_seq);
        src.lost_batches += lost;
        src.next_seq = header.seq + 1;
        let payload = sample.payload();
        let records = &payload[..(header.count as usize).min(payload.len())];
        src.batches += 1;
        src.records += records.len() as u64;
        self.stats.lost_batches += lost;
        self.stats.batches += 1;
        self.stats.records += records.len() as u64;
        on_batch(&header, records);
        Ok(true)
    }

    /// Blocks until a publisher signals new data or `timeout` passes (no spinning); returns
    /// whether it was woken. Call [`Self::drain`] afterwards either way.
    pub fn wait(&self, timeout: std::time::Duration) -> Result<bool, TransportError> {
        wait_on(&self.listener, timeout, &self.service)
    }

    /// The wake-up listener, to attach to a [`crate::EventLoop`] with other sources.
    pub fn listener(&self) -> &Listener<S> {
        &self.listener
    }

    /// Totals so far.
    pub fn stats(&self) -> ReceiveStats {
        self.stats
    }

    /// Per actor process, what was received (unordered).
    pub fn sources(&self) -> impl Iterator<Item = &SourceStats> {
        self.sources.values()
    }
}
