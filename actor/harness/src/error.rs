//! The harness's errors: a training run's, and run files and figures that cannot be read or
//! written (each naming its file).

use std::path::{Path, PathBuf};

use thiserror::Error;

/// A failure of the experiment harness.
#[derive(Debug, Error)]
pub enum HarnessError {
    /// A training run failed.
    #[error("training run")]
    Actor(#[from] actor::ActorError),
    /// A run file, figure or folder that cannot be read or written.
    #[error(transparent)]
    File(#[from] proto::FileError),
    /// A figure could not be encoded.
    #[error("cannot write {path}")]
    Png {
        /// The file.
        path: PathBuf,
        /// The encoder's reason.
        #[source]
        source: png::EncodingError,
    },
    /// A training thread panicked.
    #[error("a training run panicked")]
    Panicked,
}

impl HarnessError {
    /// An I/O failure of `op` on `path`, for `map_err`.
    pub(crate) fn io<'a>(
        op: &'static str,
        path: &'a Path,
    ) -> impl FnOnce(std::io::Error) -> Self + 'a {
        move |e| HarnessError::File(proto::json_file::io_error(op, path)(e))
    }
}
