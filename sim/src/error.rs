//! The crate's error type.

/// Errors of the simulator's API (bad arguments; the simulation itself cannot fail).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// An initial-state index past the task's list.
    #[error("initial state {index} does not exist (the task has {count}: 0..{count})")]
    InitialStateOutOfRange {
        /// Requested index.
        index: usize,
        /// Number of initial states.
        count: usize,
    },
    /// A traffic route index past the task's list.
    #[error("traffic route {index} does not exist (the task has {count})")]
    RouteOutOfRange {
        /// Requested index.
        index: usize,
        /// Number of routes.
        count: usize,
    },
    /// `begin_episode` without a teleport while the ego is not at the initial state.
    #[error(
        "the ego is {distance:.1} m from initial state {index}; drive there first or reset (teleport)"
    )]
    NotAtInitialState {
        /// Requested index.
        index: usize,
        /// Distance to its pose.
        distance: f32,
    },
    /// An output buffer of the wrong length.
    #[error("{what} buffer has length {got}, expected {expected}")]
    BufferLength {
        /// Which buffer.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Given length.
        got: usize,
    },
    /// A BEV asked for ahead of the ego by a negative or non-finite distance or time.
    #[error("a BEV ahead of the ego needs a distance and a time >= 0, got {0}")]
    BadAhead(f32),
}
