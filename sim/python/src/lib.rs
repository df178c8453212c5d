//! Python bindings of the `sim` crate, the native half of the `avsim` Python package
//! (`avsim._avsim`). The Gymnasium classes live in Python (`python/avsim/`); this crate gives
//! them a single environment (`single::Sim`), a batch of environments stepped without the
//! GIL into caller arrays (`vector::VecSim`), and a few functions. Rust errors arrive as
//! Python exceptions carrying the Rust message.

/// Converting Rust errors into Python exceptions.
mod errors;
/// Module-level functions: tasks, seeds, `sim drive`'s loop.
mod functions;
/// One environment.
mod single;
/// The per-environment stream of episode seeds and default initial states.
mod stream;
/// A batch of environments with autoreset, stepped without the GIL.
mod vector;

use pyo3::prelude::*;

/// The native module `avsim._avsim`.
#[pymodule]
fn _avsim(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<single::Sim>()?;
    m.add_class::<vector::VecSim>()?;
    m.add("EpisodeOver", m.py().get_type::<errors::EpisodeOver>())?;
    functions::register(m)
}
