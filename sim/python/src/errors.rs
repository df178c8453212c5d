use pyo3::PyErr;
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};

create_exception!(
    _avsim,
    EpisodeOver,
    PyRuntimeError,
    "`step` after the episode (or return drive) ended: call `reset`, or in a reset-free loop \
     `continue_to_goal`, `begin_return` or `begin_episode` first."
);

/// A bad argument (task name, initial state, configuration, action, buffer): `ValueError`
/// with the Rust message.
pub(crate) fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// The error of stepping an environment whose episode has ended.
pub(crate) fn episode_over() -> PyErr {
    EpisodeOver::new_err(
        "step after the episode ended (terminated or truncated); call reset(), or \
         continue_to_goal() / begin_return(i) / begin_episode(i) to drive on without a reset",
    )
}
