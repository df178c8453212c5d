//! What each process of a distributed run leaves in its run folder when it ends, read back
//! (typed) by the supervisor for `summary.json`'s books: `actors/actor-<id>-<incarnation>.json`
//! ([`ActorReport`]), `learner.json` ([`LearnerReport`], with per-actor-process
//! [`SourceStats`]) and `curriculum.json` ([`CurriculumReport`]).

use serde::{Deserialize, Serialize};

/// What an actor process did.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ActorReport {
    /// The actor.
    pub actor: u16,
    /// Its process.
    pub incarnation: u16,
    /// Episodes this process finished.
    pub episodes: u64,
    /// Forward steps (= forward transitions published).
    pub forward_steps: u64,
    /// Rule-based steps.
    pub reset_steps: u64,
    /// Forward transitions sent.
    pub published: u64,
    /// Forward transitions the transport refused for a full learner queue.
    pub dropped: u64,
    /// Forward batches not yet acknowledged when the learner was replaced.
    pub unacked_at_learner_restart: u64,
    /// Forward transitions acknowledged by learner processes replaced since (a learner's
    /// receipts die with it; these are what it had confirmed).
    pub received_by_earlier_learners: u64,
    /// Forward transitions no learner will count: unacknowledged when their learner was
    /// replaced, or sent while no learner was subscribed.
    pub lost: u64,
    /// Reset-phase states sent to the curriculum daemon.
    pub reset_published: u64,
    /// Reset-phase states the transport refused.
    pub reset_dropped: u64,
    /// Seconds spent waiting for the learner's credit.
    pub credit_wait_s: f64,
    /// Host monotonic clock at the first step, ns (0: it never stepped).
    pub start_ns: u64,
    /// Host monotonic clock after the last batch was sent, ns.
    pub end_ns: u64,
}

/// What a transition subscriber received from one actor process.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct SourceStats {
    /// The actor.
    pub actor_id: u16,
    /// Its process (1, 2, … over restarts).
    pub incarnation: u16,
    /// Batches received.
    pub batches: u64,
    /// Records received.
    pub records: u64,
    /// Batches missing from its sequence.
    pub lost_batches: u64,
    /// Its next expected batch sequence number.
    pub next_seq: u64,
}

/// What the learner process did.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LearnerReport {
    /// Identifies the process.
    pub incarnation: u64,
    /// Resumed from a checkpoint.
    pub resumed: bool,
    /// The checkpoint folder a resume loaded (empty when not resumed).
    pub resumed_from: String,
    /// Newer checkpoints a resume skipped because they failed a check, each with why.
    pub checkpoints_skipped: Vec<String>,
    /// Replay records a resume restored (0 without `learner.checkpoint-replay`).
    pub replay_restored: u64,
    /// SAC updates (over the whole run, including before a resume).
    pub updates: u64,
    /// RND predictor updates.
    pub predictor_updates: u64,
    /// Forward transitions received by this process.
    pub received: u64,
    /// Batches missing from actors' sequences.
    pub lost_batches: u64,
    /// Per actor process.
    pub sources: Vec<SourceStats>,
    /// Checkpoints written.
    pub checkpoints: u64,
    /// Periodic checkpoints that failed (and were retried at the next interval).
    pub checkpoint_failures: u64,
    /// Seconds this process ran.
    pub wall_s: f64,
}

impl LearnerReport {
    /// Records received from process `incarnation` of actor `actor` (0 if none arrived).
    pub fn received_from(&self, actor: u16, incarnation: u16) -> u64 {
        self.sources
            .iter()
            .find(|s| s.actor_id == actor && s.incarnation == incarnation)
            .map_or(0, |s| s.records)
    }
}

/// What the curriculum daemon did.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct CurriculumReport {
    /// Reset-phase states received.
    pub states: u64,
    /// Batches missing from actors' sequences.
    pub lost_batches: u64,
    /// Predictor weight versions imported.
    pub predictor_versions: u64,
    /// Sets published.
    pub sets: u64,
    /// The last set.
    pub last_set: Vec<usize>,
}
