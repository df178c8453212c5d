//! The line-per-event logs of a run folder, one JSON object per line: the supervisor's
//! `metrics.jsonl` ([`ProgressLine`]), the learner's `learner-metrics.jsonl`
//! ([`LearnerMetricsLine`]), the curriculum daemon's `curriculum.jsonl` ([`CurriculumLine`]),
//! `actor local`'s `episodes.jsonl` ([`LocalEpisodeLine`]), and `pids.json` ([`ChildPid`]).

use serde::{Deserialize, Serialize};

/// One line of the supervisor's `metrics.jsonl` (every `runtime.progress-every-s`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ProgressLine {
    /// Seconds since the start.
    pub t_s: f64,
    /// Episodes finished over all actors.
    pub episodes: u64,
    /// Manual resets so far.
    pub manual_resets: u64,
    /// Aborts so far.
    pub aborts: u64,
    /// Share of the last 100 finished episodes whose forward policy reached the goal.
    pub recent_success_rate: f64,
    /// Environment steps of finished episodes.
    pub env_steps: u64,
    /// Environment steps per second over the last 10 s.
    pub env_steps_per_s: f64,
    /// SAC updates (learner status).
    pub updates: u64,
    /// SAC updates per second over the last 10 s.
    pub updates_per_s: f64,
    /// RND predictor updates.
    pub predictor_updates: u64,
    /// Forward transitions the learner received.
    pub received: u64,
    /// Batches the learner saw missing.
    pub lost_batches: u64,
    /// Transitions in replay.
    pub replay_len: u64,
    /// Restarts of every child so far.
    pub restarts: u32,
}

/// One line of the learner's `learner-metrics.jsonl` (the last SAC step's statistics are
/// absent before the first update and in ingest-only runs).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LearnerMetricsLine {
    /// Seconds since the learner process started.
    pub t_s: f64,
    /// SAC updates.
    pub updates: u64,
    /// RND predictor updates.
    pub predictor_updates: u64,
    /// Forward transitions received.
    pub received: u64,
    /// Batches missing from actors' sequences.
    pub lost_batches: u64,
    /// Transitions in replay.
    pub replay_len: u64,
    /// Version of the newest published policy.
    pub policy_version: u64,
    /// Critic 1's loss.
    pub q1_loss: Option<f32>,
    /// The actor's loss.
    pub actor_loss: Option<f32>,
    /// Policy entropy.
    pub entropy: Option<f32>,
    /// Temperature α.
    pub alpha: Option<f32>,
    /// Mean Q of the batch.
    pub mean_q: Option<f32>,
}

/// One line of the curriculum daemon's `curriculum.jsonl`: a published informative set.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct CurriculumLine {
    /// Seconds since the daemon started.
    pub t_s: f64,
    /// The set's version.
    pub version: u64,
    /// Version of the predictor weights it was scored with.
    pub predictor_version: u64,
    /// Reset-phase states received so far.
    pub states: u64,
    /// The informative initial states.
    pub members: Vec<usize>,
    /// Calibrated `e_i` per initial state (`None`: its reset buffer is empty).
    pub e: Vec<Option<f32>>,
    /// The novelty scale sent with the set (mean raw `e_i`).
    pub scale: Option<f32>,
}

/// One line of `actor local --out DIR`'s `episodes.jsonl`: the counters after an episode.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LocalEpisodeLine {
    /// Episodes run.
    pub episode: u64,
    /// Manual resets so far.
    pub manual_resets: u64,
    /// Aborts so far.
    pub aborts: u64,
    /// Forward-policy steps so far.
    pub forward_steps: u64,
    /// Rule-based (or reset-policy) steps so far.
    pub reset_steps: u64,
    /// Seconds since the start.
    pub wall_s: f64,
}

/// One entry of `DIR/pids.json`: a live child of the supervisor.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct ChildPid {
    /// `learner`, `curriculum` or `actor-<id>`.
    pub role: String,
    /// Its process id.
    pub pid: u32,
    /// Its incarnation (1, 2, … over restarts).
    pub incarnation: u16,
}
