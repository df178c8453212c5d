//! Control-plane messages (serde, through [`crate::codec`]): the run configuration and the
//! run manifest that `spawn-actors` writes and every process reads.

use serde::{Deserialize, Serialize};

use crate::Task;
use crate::error::RunConfigError;

/// A training method of the paper's Table II (the strategies each combines — abort rule,
/// way back, next initial state — are the actor's method table).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Random actions, teleport after every episode.
    Random,
    /// SAC with a teleport after every episode.
    Oracle,
    /// Leave No Trace (Eysenbach et al. 2018): aborts when a learned reset agent's Q of the
    /// forward action falls below `q-min`; the reset policy drives back; uniform initial states.
    Lnt,
    /// No aborts, rule-based way back, uniform initial states.
    OursWoCurr,
    /// Novelty aborts, rule-based way back, informative initial states.
    #[default]
    Ours,
    /// Ablation of `ours` (Figs. 6–7): novelty aborts and the rule-based way back, but
    /// uniform initial states instead of the informative set.
    OursUniform,
}

impl Method {
    /// Every method of Table II, in its order.
    pub const ALL: [Method; 5] = [
        Method::Random,
        Method::Oracle,
        Method::Lnt,
        Method::OursWoCurr,
        Method::Ours,
    ];

    /// Ablations: runnable by name, not rows of Table II.
    pub const ABLATIONS: [Method; 1] = [Method::OursUniform];

    /// Command-line (and serde) name.
    pub fn name(self) -> &'static str {
        match self {
            Method::Random => "random",
            Method::Oracle => "oracle",
            Method::Lnt => "lnt",
            Method::OursWoCurr => "ours-wo-curr",
            Method::Ours => "ours",
            Method::OursUniform => "ours-uniform",
        }
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Error for an unknown method name.
#[derive(Debug, thiserror::Error)]
#[error(
    "unknown method '{0}' (expected one of: random, oracle, lnt, ours-wo-curr, ours, ours-uniform)"
)]
pub struct UnknownMethod(pub String);

impl std::str::FromStr for Method {
    type Err = UnknownMethod;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Method::ALL
            .into_iter()
            .chain(Method::ABLATIONS)
            .find(|m| m.name() == s)
            .ok_or_else(|| UnknownMethod(s.to_owned()))
    }
}

/// What the learner does with the transitions it receives.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LearnerMode {
    /// SAC (and RND predictor) updates at the configured samples-per-insert ratio.
    #[default]
    Train,
    /// Receive and count only (the ingest benchmark).
    IngestOnly,
}

/// What a run does, as every process reads it from the manifest.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RunKind {
    /// Train a method (its strategies decide the processes and the data flow).
    Train(Method),
    /// The ingest benchmark: actors drive randomly and send every record with its BEV, the
    /// learner only receives and counts. No method is involved.
    IngestOnly,
    /// The ingest benchmark with an actor's per-step work of `ours`: the policy's inference
    /// chooses every action and every rendered state's RND novelty is computed (untrained
    /// networks built in the actor, never aborting), so the rate is simulator + inference +
    /// novelty + transport.
    IngestInference,
}

impl RunKind {
    /// Whether the learner only receives (either ingest benchmark).
    pub fn is_ingest(self) -> bool {
        matches!(self, RunKind::IngestOnly | RunKind::IngestInference)
    }
}

/// Configuration of one training run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields, rename_all = "kebab-case")]
pub struct RunConfig {
    /// Run id, the prefix of every service name (see [`crate::RunId`]).
    pub run_id: String,
    /// The task.
    pub task: Task,
    /// The method of a training run (none in ingest-only mode; manifests written before
    /// that mode stood on its own say `random` there, which is ignored).
    pub method: Option<Method>,
    /// Number of actor processes.
    pub actors: u16,
    /// Of those, the last `remote_actors` ids are slots for actor hosts that join over the
    /// network (0: every actor runs on this host).
    pub remote_actors: u16,
    /// Base seed; actor `i` uses a seed derived from it.
    pub seed: u64,
    /// Episodes over all actors before the run stops (training; 0 = no episode budget).
    pub episodes: u64,
    /// Environment steps over all actors before the run stops (0 = no step budget).
    pub total_steps: u64,
    /// Train, or only ingest.
    pub mode: LearnerMode,
    /// With `mode = ingest-only`: actors run the policy and the novelty check in the loop
    /// ([`RunKind::IngestInference`]) instead of driving randomly.
    pub ingest_inference: bool,
    /// Lossless flow control (actors wait for the learner's credit) instead of counted drops.
    pub lossless: bool,
    /// Transitions per published batch.
    pub batch_records: u32,
    /// Batches each actor may have in flight to the learner (its credit window); the
    /// learner queues up to `window` batches per actor.
    pub window_batches: u32,
    /// Largest weight blob the weights service is sized for, in bytes.
    pub max_weight_bytes: u64,
    /// The run folder (episode logs, checkpoints, metrics).
    pub out_dir: String,
    /// The training configuration (a TOML document the actor crate parses).
    pub training: String,
}

impl Default for RunConfig {
    fn default() -> Self {
        RunConfig {
            run_id: "run".to_owned(),
            task: Task::FourWay,
            method: Some(Method::Ours),
            actors: 4,
            remote_actors: 0,
            seed: 0,
            episodes: 600,
            total_steps: 0,
            mode: LearnerMode::Train,
            ingest_inference: false,
            lossless: true,
            batch_records: 16,
            window_batches: 4,
            max_weight_bytes: 4 << 20,
            out_dir: String::new(),
            training: String::new(),
        }
    }
}

impl RunConfig {
    /// What the run does: [`RunKind::IngestOnly`] in that mode, else training its method.
    pub fn kind(&self) -> Result<RunKind, RunConfigError> {
        match (self.mode, self.method) {
            (LearnerMode::IngestOnly, _) if self.ingest_inference => Ok(RunKind::IngestInference),
            (LearnerMode::IngestOnly, _) => Ok(RunKind::IngestOnly),
            (LearnerMode::Train, Some(m)) => Ok(RunKind::Train(m)),
            (LearnerMode::Train, None) => Err(RunConfigError::NoMethod),
        }
    }
}

/// One actor's entry in the manifest.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields, rename_all = "kebab-case")]
pub struct ActorEntry {
    /// Actor id.
    pub id: u16,
    /// Its seed.
    pub seed: u64,
}

/// What a run is: its configuration plus the protocol facts every process must share.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields, rename_all = "kebab-case")]
pub struct RunManifest {
    /// [`crate::PROTOCOL_VERSION`] of the writer.
    pub protocol_version: u32,
    /// [`crate::layout_hash()`] of the writer.
    pub layout_hash: u64,
    /// The configuration.
    pub config: RunConfig,
    /// The actors.
    pub actors: Vec<ActorEntry>,
    /// Wall-clock start, milliseconds since the Unix epoch.
    pub created_unix_ms: u64,
}

impl Default for RunManifest {
    fn default() -> Self {
        RunManifest {
            protocol_version: crate::PROTOCOL_VERSION,
            layout_hash: crate::LAYOUT_HASH,
            config: RunConfig::default(),
            actors: Vec::new(),
            created_unix_ms: 0,
        }
    }
}

impl RunManifest {
    /// Checks the manifest's protocol facts against this build's.
    pub fn check(&self) -> Result<(), crate::HandshakeError> {
        crate::Handshake {
            protocol_version: self.protocol_version,
            _reserved: 0,
            layout_hash: self.layout_hash,
        }
        .check()
    }
}
