//! The actor side of a training run. For now: the transport client over iceoryx2 and the
//! transport benchmark; the episode state machine (Algorithm 1) follows.
//!
//! ```
//! use actor::transport::{TransitionPublisher, TransitionSubscriber, TransportSizing};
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

/// The transport benchmark behind `transport-bench`.
pub mod bench;
/// A host-wide monotonic clock.
pub mod clock;
/// Error types.
pub mod error;
/// iceoryx2 services of a run: transitions, weights, initial states, wake-up events.
pub mod transport;

pub use error::TransportError;
