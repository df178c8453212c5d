//! The network's one error enum; zenoh's own error is kept as the source.

use std::path::PathBuf;

/// zenoh's error behind a [`NetError`].
pub type Cause = Box<dyn std::error::Error + Send + Sync + 'static>;

/// A network operation failed.
#[derive(Debug, thiserror::Error)]
pub enum NetError {
    /// The remote-host configuration is unusable.
    #[error("remote config: {0}")]
    Config(String),
    /// A file the configuration names could not be read.
    #[error("cannot read {}", .path.display())]
    File {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The configuration file is not valid TOML for [`crate::RemoteConfig`].
    #[error("{}: not a valid remote config", .path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// toml's reason.
        #[source]
        source: Box<toml::de::Error>,
    },
    /// zenoh refused the configuration.
    #[error("zenoh config {key}")]
    ZenohConfig {
        /// The key set.
        key: &'static str,
        /// zenoh's reason.
        #[source]
        source: Cause,
    },
    /// Opening the session failed (no learner host there, or the credentials were refused).
    #[error("cannot open a zenoh session ({endpoints})")]
    Open {
        /// The endpoints listened on or connected to.
        endpoints: String,
        /// zenoh's reason.
        #[source]
        source: Cause,
    },
    /// A zenoh operation failed.
    #[error("zenoh {op} on {key}")]
    Zenoh {
        /// What was done.
        op: &'static str,
        /// The key expression.
        key: String,
        /// zenoh's reason.
        #[source]
        source: Cause,
    },
    /// A message could not be encoded, or one received is not what its key carries.
    #[error("message on {key}")]
    Codec {
        /// The key expression.
        key: String,
        /// The codec's reason.
        #[source]
        source: proto::CodecError,
    },
    /// A query got no answer in time.
    #[error("no answer on {key} within {waited_s:.0} s")]
    NoAnswer {
        /// The key expression.
        key: String,
        /// How long it waited.
        waited_s: f64,
    },
}

/// Wraps zenoh's error (a boxed `dyn Error`) as a [`Cause`].
pub(crate) fn cause(e: zenoh::Error) -> Cause {
    e
}
