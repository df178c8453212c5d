//! What every process of a distributed run reads first: the manifest `spawn-actors` writes to
//! `DIR/manifest.json` (protocol facts, run configuration, the training configuration as
//! TOML), checked against this build and parsed once into a [`RunSpec`].

use std::path::{Path, PathBuf};

use iceoryx2::prelude::*;
use proto::{LearnerMode, RunManifest, ServiceNames};
use sim::Task;
use sim::math::mix_seed;

use crate::error::{ActorError, TransportError};
use crate::local::LocalConfig;
use crate::method::Method;
use crate::transport::TransportSizing;

/// File name of the manifest inside the run folder.
pub const MANIFEST: &str = "manifest.json";

/// A parsed, checked manifest.
#[derive(Clone, Debug)]
pub struct RunSpec {
    /// What was written.
    pub manifest: RunManifest,
    /// The task.
    pub task: Task,
    /// The method.
    pub method: Method,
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
    pub fn from_manifest(manifest: RunManifest) -> Result<Self, ActorError> {
        manifest
            .check()
            .map_err(|e| ActorError::Config(format!("manifest from another build: {e}")))?;
        let c = &manifest.config;
        let task: Task = c
            .task
            .parse()
            .map_err(|e| ActorError::Config(format!("{e}")))?;
        let method = c.method;
        if method == Method::Lnt {
            return Err(ActorError::Config(
                "the distributed runtime does not run lnt: use `actor local` or `reproduce`".into(),
            ));
        }
        let training: LocalConfig = toml::from_str(&c.training).map_err(|e| {
            ActorError::Config(format!(
                "training configuration: {}",
                e.message().replace('\n', " ")
            ))
        })?;
        let names = ServiceNames::new(&c.run_id)
            .map_err(|e| ActorError::Config(format!("run id {:?}: {e}", c.run_id)))?;
        if c.actors == 0 || usize::from(c.actors) > proto::MAX_ACTORS {
            return Err(ActorError::Config(format!(
                "actors must be 1..={}, got {}",
                proto::MAX_ACTORS,
                c.actors
            )));
        }
        let sizing = TransportSizing::from_config(c);
        Ok(RunSpec {
            task,
            method,
            training,
            dir: PathBuf::from(&c.out_dir),
            names,
            sizing,
            manifest,
        })
    }

    /// Reads and checks `DIR/manifest.json`.
    pub fn load(path: &Path) -> Result<Self, ActorError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| ActorError::Io(format!("{}: {e}", path.display())))?;
        let m: RunManifest = serde_json::from_str(&text)
            .map_err(|e| ActorError::Config(format!("{}: {e}", path.display())))?;
        Self::from_manifest(m)
    }

    /// Writes the manifest into the run folder (atomically: temp file, then rename).
    pub fn save(&self) -> Result<PathBuf, ActorError> {
        let path = self.dir.join(MANIFEST);
        let tmp = self.dir.join(format!(".{MANIFEST}.tmp"));
        let text = serde_json::to_string_pretty(&self.manifest)
            .map_err(|e| ActorError::Io(e.to_string()))?;
        std::fs::write(&tmp, text + "\n")
            .and_then(|()| std::fs::rename(&tmp, &path))
            .map_err(|e| ActorError::Io(format!("{}: {e}", path.display())))?;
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

    /// Whether the learner only ingests.
    pub fn ingest_only(&self) -> bool {
        self.manifest.config.mode == LearnerMode::IngestOnly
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

    /// Episodes actor `id` runs over all its processes (0: no episode budget).
    pub fn episode_quota(&self, id: u16) -> u64 {
        self.share(self.manifest.config.episodes, id)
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
    /// [`crate::runtime::signals`]).
    pub fn node(&self, role: &str) -> Result<Node<ipc::Service>, ActorError> {
        iceoryx2::prelude::set_log_level(iceoryx2::prelude::LogLevel::Error);
        let name = NodeName::new(&format!("{}-{role}", self.names.run_id()))
            .map_err(|e| TransportError::Node(format!("{e:?}")))?;
        Ok(NodeBuilder::new()
            .name(&name)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(|e| TransportError::Node(format!("{e:?}")))?)
    }
}
