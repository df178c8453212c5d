//! The iceoryx2 services of one training run, generic over the service type
//! (`ipc::Service` between processes, `local::Service` in in-process tests): the transition
//! streams (records written in place into loaned shared memory, drops counted on both
//! ends), latest-value broadcasts (weights, initial-state sets, learner status), wake-up
//! events and a WaitSet loop, the protocol handshake on every service, sizing from the actor
//! count, and dead-node cleanup. `transport-bench` (in `src/bin/`) measures the record path
//! against memcpy, a serialised Unix socket and a crossbeam channel.
//!
//! ```
//! use transport::{TransitionPublisher, TransitionSubscriber, TransportSizing};
//! use iceoryx2::prelude::*;
//! let node = NodeBuilder::new().create::<local::Service>().unwrap();
//! let names = proto::ServiceNames::new("doc-example").unwrap();
//! let sizing = TransportSizing::for_actors(1);
//! let mut sub = TransitionSubscriber::open(&node, &names, &sizing).unwrap();
//! let mut publ = TransitionPublisher::open(&node, &names, &sizing, 0).unwrap();
//! publ.publish_with(2, |i, r| r.step = i as u32).unwrap();
//! let mut steps = vec![];
//! sub.drain(|_, recs| steps.extend(recs.iter().map(|r| r.step))).unwrap();
//! assert_eq!(steps, [0, 1]);
//! ```

/// Removing dead nodes' resources.
pub mod cleanup;
/// A host-wide monotonic clock.
pub mod clock;
/// The transport's errors.
pub mod error;
/// Event-based wake-up over a WaitSet.
pub mod event_loop;
/// Latest-value broadcasts: weights, initial-state sets, learner status.
pub mod latest;
/// Opening services with the protocol handshake.
pub(crate) mod service;
/// Service sizing from the actor count.
pub mod sizing;
/// The transition streams.
pub mod transitions;

pub use cleanup::remove_dead_nodes;
pub use clock::monotonic_ns;
pub use error::TransportError;
pub use event_loop::{EventLoop, Wake};
pub use latest::{
    InitialStatesPublisher, InitialStatesSubscriber, LatestPublisher, LatestSubscriber,
    LatestValue, LearnerStatusPublisher, LearnerStatusSubscriber, Weights, WeightsPublisher,
    WeightsSubscriber,
};
pub use sizing::TransportSizing;
pub use transitions::{
    Delivery, OpenBatch, PublishStats, ReceiveStats, SourceStats, Stream, TransitionPublisher,
    TransitionSubscriber,
};
