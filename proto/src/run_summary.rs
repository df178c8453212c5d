//! What `spawn-actors` reports at the end of a run: `DIR/summary.json` ([`SpawnSummary`], with
//! per-actor-process [`Accounting`]) and the ingest benchmark's result ([`IngestResult`],
//! `--ingest-only --json`).

use serde::{Deserialize, Serialize};

use crate::evaluation::Evaluation;
use crate::run_config::Method;
use crate::run_record::RunCounters;
use crate::task::Task;

/// `DIR/summary.json`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SpawnSummary {
    /// Task.
    pub task: Option<Task>,
    /// Method (none in ingest-only mode).
    pub method: Option<Method>,
    /// Actor processes.
    pub n: u16,
    /// Base seed.
    pub seed: u64,
    /// Episodes (lost ones included), manual resets by cause (`mr_lost`: episodes lost with a
    /// killed actor process), forward successes, aborts, steps, visits.
    #[serde(flatten)]
    pub counters: RunCounters,
    /// Environment steps (forward + rule-based) of finished episodes.
    pub env_steps: u64,
    /// SAC updates.
    pub updates: u64,
    /// RND predictor updates.
    pub predictor_updates: u64,
    /// Forward transitions actors sent (processes that ended cleanly).
    pub transitions_published: u64,
    /// Forward transitions the last learner process received.
    pub transitions_received: u64,
    /// Forward transitions earlier learner processes acknowledged (from the processes that
    /// reported; with `transitions_received`, everything that reached a learner).
    pub transitions_received_by_earlier_learners: u64,
    /// Forward transitions lost with a replaced learner or sent while none listened.
    pub transitions_lost: u64,
    /// Every actor process that reported balances (`None`: none could be checked).
    pub balanced: Option<bool>,
    /// Transitions the transport dropped for a full learner queue (counted by actors).
    pub dropped_samples: u64,
    /// Forward batches sent to a learner that died before acknowledging them.
    pub unacked_at_learner_restart: u64,
    /// Actor restarts.
    pub actor_restarts: u32,
    /// Learner restarts.
    pub learner_restarts: u32,
    /// Curriculum daemon restarts.
    pub curriculum_restarts: u32,
    /// Final evaluation success rate (external resets; not counted as manual resets).
    pub success_rate: Option<f64>,
    /// Final evaluation average steps.
    pub avg_steps: Option<f64>,
    /// The final evaluation in full (held-out scenarios).
    pub evaluation: Option<Evaluation>,
    /// Seconds from start to summary.
    pub wall_s: f64,
    /// Stopped by Ctrl-C before the budget was done.
    pub interrupted: bool,
    /// Per actor process: published = received + dropped?
    pub accounting: Vec<Accounting>,
}

/// One actor process's books.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct Accounting {
    /// Actor.
    pub actor: u16,
    /// Process.
    pub incarnation: u16,
    /// Sent by the actor (`None`: killed, its count died with it).
    pub published: Option<u64>,
    /// Received by the last learner process.
    pub received: u64,
    /// Acknowledged by learner processes replaced since (counted by the actor).
    pub received_earlier: Option<u64>,
    /// Lost with a replaced learner or sent to none (counted by the actor).
    pub lost: Option<u64>,
    /// Dropped by the transport (counted by the actor).
    pub dropped: Option<u64>,
    /// `published == received + received_earlier + lost + dropped` (`None` where the
    /// process was killed before it reported).
    pub balanced: Option<bool>,
}

/// `spawn-actors --ingest-only --json` output.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct IngestResult {
    /// Actors.
    pub n: u16,
    /// Forward transitions published (each a full 29 KB record with its BEV).
    pub env_steps: u64,
    /// `env_steps` over the span from the first actor's first step to the last actor's end.
    pub env_steps_per_s: f64,
    /// Transitions dropped (counted by actors) plus batches the learner saw missing.
    pub dropped_samples: u64,
    /// Lossless flow control was on.
    pub lossless: bool,
    /// Forward transitions the learner received.
    pub received: u64,
}
