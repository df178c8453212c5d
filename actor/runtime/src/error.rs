//! The runtime's one error enum: every failure keeps its source, I/O failures name their
//! file, and bad input has variants of its own (see `RuntimeError::is_bad_input`).

use std::path::{Path, PathBuf};
use std::process::ExitStatus;

use actor::{ActorError, Method};
use thiserror::Error;
use transport::TransportError;

/// A failure of the runtime (the supervisor or one of its processes).
#[derive(Debug, Error)]
pub enum RuntimeError {
    /// The episode loop, or the learner / RND / curriculum code it drives, failed.
    #[error(transparent)]
    Actor(ActorError),
    /// A transport operation failed.
    #[error("transport")]
    Transport(#[from] TransportError),
    /// An informative set that does not fit the wire type.
    #[error("initial-state set")]
    InitialStateSet(#[from] proto::InitialStateSetError),
    /// The manifest was written by another build.
    #[error("manifest from another build")]
    ForeignManifest(#[source] proto::HandshakeError),
    /// The manifest names a run id that cannot name services.
    #[error("run id {id:?}")]
    RunId {
        /// The id.
        id: String,
        /// Why it is refused.
        #[source]
        source: proto::RunIdError,
    },
    /// The manifest's run configuration does not say what to do.
    #[error("manifest")]
    RunConfig(#[source] proto::RunConfigError),
    /// A run file or folder that cannot be read or written.
    #[error(transparent)]
    File(#[from] proto::FileError),
    /// The manifest's training configuration does not parse.
    #[error("the manifest's training configuration")]
    TrainingParse(#[source] Box<toml::de::Error>),
    /// The training configuration cannot be written into the manifest.
    #[error("the training configuration")]
    TrainingWrite(#[source] Box<toml::ser::Error>),
    /// An actor count outside `1..=MAX_ACTORS`.
    #[error("{what} must be between 1 and {max}, got {got}")]
    ActorCount {
        /// Where the count came from (`-n`, `actors`).
        what: &'static str,
        /// The count.
        got: u16,
        /// [`proto::MAX_ACTORS`].
        max: usize,
    },
    /// A run with neither an episode nor a step budget.
    #[error("{0}")]
    NoBudget(&'static str),
    /// Another supervisor holds the run folder's lock.
    #[error("{} is in use by another spawn-actors{} (wait for it, or stop it first)", .dir.display(), .holder.map(|p| format!(" (pid {p})")).unwrap_or_default())]
    Locked {
        /// The run folder.
        dir: PathBuf,
        /// The holder's pid, as it wrote it into the lock file.
        holder: Option<u32>,
    },
    /// The run folder already holds a run.
    #[error("{} already holds a run (pass --resume to continue it, or choose another --out)", .0.display())]
    RunExists(PathBuf),
    /// A method the distributed runtime cannot run, and why.
    #[error("the distributed runtime does not run {method}: {why}")]
    Unsupported {
        /// The method.
        method: Method,
        /// Why not.
        why: &'static str,
    },
    /// An actor id outside the run's actors.
    #[error("actor id {id} out of range (run has {actors} actors)")]
    ActorId {
        /// The id.
        id: u16,
        /// The run's actor count.
        actors: u16,
    },
    /// A peer did not come up in time.
    #[error("actor {id} waited {waited_s:.0} s for {missing}")]
    Timeout {
        /// The actor.
        id: u16,
        /// Seconds waited.
        waited_s: f64,
        /// What never arrived.
        missing: String,
    },
    /// Starting a child process failed.
    #[error("starting {role} ({})", .exe.display())]
    Spawn {
        /// The child's role.
        role: String,
        /// The executable.
        exe: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// Waiting for a child process failed.
    #[error("waiting for {role}")]
    Wait {
        /// The child's role.
        role: String,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// A child died more often than [`crate::MAX_RESTARTS`] allows.
    #[error("{role} failed {times} times ({status}); see {}", .log.display())]
    GaveUp {
        /// The child's role.
        role: String,
        /// Times it failed.
        times: u32,
        /// Its last exit status.
        status: ExitStatus,
        /// Its log.
        log: PathBuf,
    },
    /// The learner did not stop cleanly (no final checkpoint or policy).
    #[error("the learner did not stop cleanly: {last} (see {})", .log.display())]
    LearnerUnclean {
        /// The learner's log.
        log: PathBuf,
        /// The log's last line (its error, e.g. a full disk), or what is known without it.
        last: String,
    },
    /// An actor process's books do not add up at the end of the run (summary.json is
    /// written and says which).
    #[error(
        "the books do not balance: actor {actor} process {incarnation} published {published} forward transitions, but {accounted} are accounted for (received, received by earlier learners, lost, dropped); see summary.json"
    )]
    Unbalanced {
        /// The actor.
        actor: u16,
        /// Its process.
        incarnation: u16,
        /// What it published.
        published: u64,
        /// What the books account for.
        accounted: u64,
    },
    /// Something this runtime does not do (yet), said as such.
    #[error("not supported: {0}")]
    NotSupported(&'static str),
    /// The network between hosts failed (the session, a message).
    #[error("network")]
    Net(#[from] net::NetError),
    /// The learner host would not have this actor host.
    #[error("the learner host refused host {host:?}: {reason}")]
    JoinRefused {
        /// This host's name.
        host: String,
        /// The learner host's reason.
        reason: String,
    },
    /// The learner host disappeared while this actor host ran its slots.
    #[error("the learner host is gone (its liveliness token went); the actors were stopped")]
    LearnerHostLost,
    /// A message from the other host that this build cannot use.
    #[error("a message from the other host: {0}")]
    BadMessage(String),
    /// The actor host cannot be named in the run.
    #[error("{0}")]
    HostName(String),
    /// The learner host's bridge thread ended before the run did.
    #[error("the bridge to the actor hosts stopped (see logs/bridge.log)")]
    BridgeStopped,
    /// The learner host never took this host's final message.
    #[error("the learner host did not file this host's final books")]
    NotFiled,
    /// A state the code rules out (a bug).
    #[error("internal: {0}")]
    Invariant(&'static str),
    /// A termination request stopped the process before it started its work; not a failure.
    #[error("stopped")]
    Stopped,
}

impl RuntimeError {
    /// An I/O failure of `op` on `path`, for `map_err`.
    pub(crate) fn io<'a>(
        op: &'static str,
        path: &'a Path,
    ) -> impl FnOnce(std::io::Error) -> Self + 'a {
        move |e| RuntimeError::File(proto::json_file::io_error(op, path)(e))
    }
}

/// The learner, RND and curriculum code a runtime process drives directly fails as it does
/// inside the episode loop: as an [`ActorError`].
macro_rules! through_actor_error {
    ($($t:ty),*) => {$(
        impl From<$t> for RuntimeError {
            fn from(e: $t) -> Self {
                RuntimeError::Actor(ActorError::from(e))
            }
        }
    )*};
}
through_actor_error!(
    learner::Error,
    learner::BlobError,
    novelty::Error,
    novelty::BlobError
);

/// Through the [`actor::Brain`] trait a remote brain's failure travels as an [`ActorError`]
/// (its source kept); a stop stays a stop, an episode-loop error stays itself.
impl From<RuntimeError> for ActorError {
    fn from(e: RuntimeError) -> Self {
        match e {
            RuntimeError::Actor(a) => a,
            RuntimeError::Stopped => ActorError::Stopped,
            e => ActorError::Brain(Box::new(e)),
        }
    }
}

/// The reverse: a remote brain's own error comes back as itself.
impl From<ActorError> for RuntimeError {
    fn from(e: ActorError) -> Self {
        match e {
            ActorError::Brain(b) => match b.downcast::<RuntimeError>() {
                Ok(r) => *r,
                Err(b) => RuntimeError::Actor(ActorError::Brain(b)),
            },
            ActorError::Stopped => RuntimeError::Stopped,
            e => RuntimeError::Actor(e),
        }
    }
}
