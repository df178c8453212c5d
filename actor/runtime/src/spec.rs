//! What every process of a distributed run reads first: the manifest `spawn-actors` writes to
//! `DIR/manifest.json` (protocol facts, run configuration, the training configuration as
//! TOML), checked against this build and parsed once into a [`RunSpec`].

use std::path::{Path, PathBuf};

use actor::{LocalConfig, Method, MethodStrategies, Strategies};
use iceoryx2::prelude::*;
use proto::{RunKind, RunManifest, ServiceNames};
use sim::Task;
use sim::math::mix_seed;
use transport::{TransportError, TransportSizing};

use crate::error::RuntimeError;

/// Why `lnt` runs in one process only.
pub const LNT_IN_PROCESS: &str = "its reset agent learns from every reset-phase step and judges every forward action, and the runtime has no stream of reset-phase transitions to a learner nor of reset-agent weights to actors; use `actor local` or `reproduce`";

/// Why `learner.predictor.hold-back` runs in one process only.
pub const HOLD_BACK_IN_PROCESS: &str = "with learner.predictor.hold-back: the learner holds forward states back until their drive proves safe, and the runtime sends it no word of how an actor's drive to the goal ended; use `actor local` or `reproduce`";

/// The episode strategies of a run of `kind`, refusing those this runtime cannot run: a
/// learned reset agent (see [`LNT_IN_PROCESS`]).
pub fn strategies_of(kind: RunKind) -> Result<Strategies, RuntimeError> {
    match kind {
        RunKind::IngestOnly => Ok(Strategies::INGEST),
        RunKind::IngestInference => Ok(Strategies::INGEST_INFERENCE),
        RunKind::Train(method) if method.strategies().uses_reset_agent() => {
            Err(RuntimeError::Unsupported {
                method,
                why: LNT_IN_PROCESS,
            })
        }
        RunKind::Train(method) => Ok(method.strategies()),
    }
}

/// Refuses training settings only the in-process brain implements (see
/// [`HOLD_BACK_IN_PROCESS`]).
pub fn check_in_process_only(kind: RunKind, cfg: &LocalConfig) -> Result<(), RuntimeError> {
    let RunKind::Train(method) = kind else {
        return Ok(());
    };
    if cfg.learner.predictor.hold_back > 0 && method.strategies().trains_predictor() {
        return Err(RuntimeError::Unsupported {
            method,
            why: HOLD_BACK_IN_PROCESS,
        });
    }
    Ok(())
}

/// File name of the manifest inside the run folder.
pub const MANIFEST: &str = "manifest.json";

/// A parsed, checked manifest.
#[derive(Clone, Debug)]
pub struct RunSpec {
    /// What was written.
    pub manifest: RunManifest,
    /// The task.
    pub task: Task,
    /// Its number of initial states.
    pub initial_states: usize,
    /// Train a method, or only measure ingest.
    pub kind: RunKind,
    /// The episode strategies every actor runs (the method's, or the ingest benchmark's).
    pub strategies: Strategies,
    /// The training configuration.
    pub training: LocalConfig,
    /// The run folder.
    pub dir: PathBuf,
    /// Service names of the run.
    pub names: ServiceNames,
    /// Service sizing.
    pub sizing: TransportSizing,
}

impl RunSpec {
    /// Builds the spec from a manifest (validates task, method, run id, training config).
    pub fn from_manifest(manifest: RunManifest) -> Result<Self, RuntimeError> {
        manifest.check().map_err(RuntimeError::ForeignManifest)?;
        let c = &manifest.config;
        let task = c.task;
        let kind = c.kind().map_err(RuntimeError::RunConfig)?;
        let strategies = strategies_of(kind)?;
        let training: LocalConfig =
            toml::from_str(&c.training).map_err(|e| RuntimeError::TrainingParse(Box::new(e)))?;
        check_in_process_only(kind, &training)?;
        let names = ServiceNames::new(&c.run_id).map_err(|source| RuntimeError::RunId {
            id: c.run_id.clone(),
            source,
        })?;
        if c.actors == 0 || usize::from(c.actors) > proto::MAX_ACTORS {
            return Err(RuntimeError::ActorCount {
                what: "actors",
                got: c.actors,
                max: proto::MAX_ACTORS,
            });
        }
        let sizing = TransportSizing::from_config(c);
        Ok(RunSpec {
            task,
            initial_states: sim::tasks::TaskSpec::build(task).initial_states.len(),
            kind,
            strategies,
            training,
            dir: PathBuf::from(&c.out_dir),
            names,
            sizing,
            manifest,
        })
    }

    /// Reads and checks `DIR/manifest.json`.
    pub fn load(path: &Path) -> Result<Self, RuntimeError> {
        Self::from_manifest(proto::json_file::read(path)?)
    }

    /// Writes the manifest into the run folder (atomically: temp file, then rename).
    pub fn save(&self) -> Result<PathBuf, RuntimeError> {
        let path = self.dir.join(MANIFEST);
        proto::json_file::write(&path, &self.manifest)?;
        Ok(path)
    }

    /// Number of actors.
    pub fn actors(&self) -> u16 {
        self.manifest.config.actors
    }

    /// Base seed.
    pub fn seed(&self) -> u64 {
        self.manifest.config.seed
    }

    /// The method trained (none in ingest-only mode).
    pub fn method(&self) -> Option<Method> {
        match self.kind {
            RunKind::Train(m) => Some(m),
            RunKind::IngestOnly | RunKind::IngestInference => None,
        }
    }

    /// Whether the learner only ingests.
    pub fn ingest_only(&self) -> bool {
        self.kind.is_ingest()
    }

    /// Whether actors wait for credit instead of letting the transport drop (and count).
    pub fn lossless(&self) -> bool {
        self.manifest.config.lossless
    }

    /// Actor `id`'s share of `total` (an even split, the first `total % n` get one more).
    fn share(&self, total: u64, id: u16) -> u64 {
        let n = u64::from(self.actors());
        total / n + u64::from(u64::from(id) < total % n)
    }

    /// Episodes actor `id` runs over all its processes: its share of the run's budget (0
    /// when there are more actors than episodes), `None` for a run without an episode
    /// budget (ingest-only runs to a step budget).
    pub fn episode_quota(&self, id: u16) -> Option<u64> {
        let total = self.manifest.config.episodes;
        (total > 0).then(|| self.share(total, id))
    }

    /// Forward steps actor `id` runs (0: no step budget).
    pub fn step_quota(&self, id: u16) -> u64 {
        self.share(self.manifest.config.total_steps, id)
    }

    /// Seed of process `incarnation` of actor `id` (a restart does not replay its
    /// predecessor's episodes).
    pub fn actor_seed(&self, id: u16, incarnation: u16) -> u64 {
        mix_seed(&[self.seed(), 0xac7, u64::from(id), u64::from(incarnation)])
    }

    /// Folder of the learner's checkpoints.
    pub fn checkpoint_dir(&self) -> PathBuf {
        self.dir.join("checkpoints")
    }

    /// The final policy blob the learner leaves for evaluation.
    pub fn policy_path(&self) -> PathBuf {
        self.dir.join("policy.blob")
    }

    /// An iceoryx2 node for this process, with iceoryx2's signal handling off (see
    /// [`crate::signals`]).
    pub fn node(&self, role: &str) -> Result<Node<ipc::Service>, RuntimeError> {
        iceoryx2::prelude::set_log_level(iceoryx2::prelude::LogLevel::Error);
        let text = format!("{}-{role}", self.names.run_id());
        let name = NodeName::new(&text).map_err(|e| TransportError::Name {
            what: "node name",
            name: text.clone(),
            source: Box::new(e),
        })?;
        Ok(NodeBuilder::new()
            .name(&name)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(|e| TransportError::Node(Box::new(e)))?)
    }
}
