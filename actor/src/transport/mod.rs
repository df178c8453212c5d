//! The transport client: iceoryx2 services of one run, generic over the service type
//! (`ipc::Service` between processes, `local::Service` in in-process tests).

/// Removing dead nodes' resources.
pub mod cleanup;
/// Event-based wake-up over a WaitSet.
pub mod event_loop;
/// Latest-value broadcasts: weights, initial-state sets.
pub mod latest;
/// Opening services with the protocol handshake.
pub(crate) mod service;
/// Service sizing from the actor count.
pub mod sizing;
/// The transition stream.
pub mod transitions;

pub use cleanup::remove_dead_nodes;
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
