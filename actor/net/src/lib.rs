//! Beyond one host: the zenoh session that joins actor hosts to a learner host. Inside each
//! host everything stays on iceoryx2 shared memory (the `transport` crate); between hosts a
//! bridge in each `spawn-actors` supervisor passes the same `proto` messages over zenoh —
//! the learner host as a zenoh router that listens, each actor host as a client that
//! connects — with user-password authentication on every link.
//!
//! This crate is the network half only: the configuration ([`RemoteConfig`]), the session
//! ([`NetSession`]) with typed publishers, subscriptions, queries and liveliness, every
//! payload encoded by `proto::codec`. What is sent when (the join, the books, losing a host)
//! is the runtime's bridge.

/// The remote-host configuration file.
pub mod config;
/// The network's errors.
pub mod error;
/// The session: typed put/subscribe/query, liveliness.
pub mod session;

pub use config::{RemoteConfig, Side};
pub use error::NetError;
pub use session::{
    Liveness, NetPublisher, NetQueryable, NetSession, NetSubscriber, Pending, Seen, Watch,
};
