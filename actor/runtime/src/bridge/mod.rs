//! Actor hosts joined over the network: the learner host's bridge (a thread of its
//! supervisor) and the actor host's side (its supervisor, which runs only actors). Between
//! them the `net` crate's zenoh session; on each host, iceoryx2 as in a one-host run.

/// The actor host: join, run the granted slots, forward, file the last books.
pub mod actor_host;
/// The learner host's bridge thread.
pub(crate) mod learner_host;
/// The learner host's table of remote slots.
pub(crate) mod slots;

use std::io::Write;
use std::path::Path;
use std::sync::{Arc, Mutex};

use crate::episode_log::open_append;
use crate::error::RuntimeError;

/// `DIR/logs/bridge.log`: one line per event between hosts (joins, refusals, losses), each
/// also on the supervisor's stderr.
#[derive(Clone, Debug)]
pub(crate) struct BridgeLog {
    file: Arc<Mutex<std::fs::File>>,
    quiet: bool,
}

impl BridgeLog {
    pub(crate) fn open(dir: &Path) -> Result<Self, RuntimeError> {
        let logs = dir.join("logs");
        std::fs::create_dir_all(&logs).map_err(RuntimeError::io("create", &logs))?;
        Ok(BridgeLog {
            file: Arc::new(Mutex::new(open_append(&logs.join("bridge.log"))?)),
            quiet: false,
        })
    }

    pub(crate) fn quiet(mut self, quiet: bool) -> Self {
        self.quiet = quiet;
        self
    }

    /// Writes `msg` (a failing log write is not worth stopping a run for: it goes to stderr).
    pub(crate) fn line(&self, msg: &str) {
        let t = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0.0, |d| d.as_secs_f64());
        let mut f = self
            .file
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        if writeln!(f, "{t:.3} {msg}").is_err() || !self.quiet {
            eprintln!("\nbridge: {msg}");
        }
    }
}

/// Sends zenoh's own account of refused links (failed authentication) and its warnings to
/// `DIR/logs/zenoh.log`. Once per process; a second call does nothing.
pub(crate) fn log_zenoh(dir: &Path) -> Result<(), RuntimeError> {
    let logs = dir.join("logs");
    std::fs::create_dir_all(&logs).map_err(RuntimeError::io("create", &logs))?;
    let file = open_append(&logs.join("zenoh.log"))?;
    let filter =
        tracing_subscriber::EnvFilter::new("warn,zenoh_transport::unicast::establishment=debug");
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_ansi(false)
        .with_writer(Mutex::new(file))
        .try_init();
    Ok(())
}
