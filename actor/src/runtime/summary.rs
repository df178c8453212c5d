//! What a run reports: `summary.json` (from the episode logs, the actors' and the learner's
//! reports), the per-actor-process books, live tallies, and the ingest benchmark's result.

use std::path::Path;

use serde::Serialize;

use crate::error::ActorError;
use crate::runtime::episode_log::{EpisodeRecord, log_path, read_records, repair_and_read};
use crate::runtime::spec::RunSpec;

/// `DIR/summary.json`.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Summary {
    /// Task.
    pub task: String,
    /// Method.
    pub method: String,
    /// Actor processes.
    pub n: u16,
    /// Base seed.
    pub seed: u64,
    /// Episodes, including those lost with a killed actor.
    pub episodes: u64,
    /// Manual resets of every cause.
    pub manual_resets: u64,
    /// … collisions.
    pub mr_collisions: u64,
    /// … failures to reach the goal.
    pub mr_goal_failures: u64,
    /// … failures to return.
    pub mr_return_failures: u64,
    /// … episodes lost with a killed actor process.
    pub mr_lost: u64,
    /// Episodes whose forward policy reached the goal.
    pub forward_successes: u64,
    /// Episodes aborted by novelty.
    pub aborts: u64,
    /// Environment steps (forward + rule-based) of finished episodes.
    pub env_steps: u64,
    /// SAC updates.
    pub updates: u64,
    /// RND predictor updates.
    pub predictor_updates: u64,
    /// Forward transitions actors sent (processes that ended cleanly).
    pub transitions_published: u64,
    /// Forward transitions the (last) learner process received.
    pub transitions_received: u64,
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
    pub evaluation: Option<crate::episode::Evaluation>,
    /// Seconds from start to summary.
    pub wall_s: f64,
    /// Stopped by Ctrl-C before the budget was done.
    pub interrupted: bool,
    /// Per actor process that ended cleanly: published = received + dropped?
    pub accounting: Vec<Accounting>,
}

/// One actor process's books.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Accounting {
    /// Actor.
    pub actor: u16,
    /// Process.
    pub incarnation: u16,
    /// Sent by the actor (`None`: killed, its count died with it).
    pub published: Option<u64>,
    /// Received by the learner.
    pub received: u64,
    /// Dropped by the transport (counted by the actor).
    pub dropped: Option<u64>,
    /// `published == received + dropped` (`None` where `published` is unknown).
    pub balanced: Option<bool>,
}

/// Live counters from the episode logs.
#[derive(Debug, Default)]
pub(crate) struct Tally {
    pub(crate) s: Summary,
    recent: std::collections::VecDeque<bool>,
}

impl Tally {
    pub(crate) fn add(&mut self, r: &EpisodeRecord) {
        let s = &mut self.s;
        s.episodes += 1;
        s.forward_successes += u64::from(r.reached_goal);
        s.aborts += u64::from(r.aborted);
        s.env_steps += u64::from(r.forward_steps) + u64::from(r.reset_steps);
        if let Some(m) = &r.manual_reset {
            s.manual_resets += 1;
            match m.as_str() {
                "collision" => s.mr_collisions += 1,
                "goal-failure" => s.mr_goal_failures += 1,
                "return-failure" => s.mr_return_failures += 1,
                "lost" => s.mr_lost += 1,
                _ => {}
            }
        }
        if r.manual_reset.as_deref() != Some("lost") {
            self.recent.push_back(r.reached_goal);
            if self.recent.len() > 100 {
                self.recent.pop_front();
            }
        }
    }

    pub(crate) fn recent_success_rate(&self) -> f64 {
        if self.recent.is_empty() {
            return 0.0;
        }
        self.recent.iter().filter(|&&b| b).count() as f64 / self.recent.len() as f64
    }
}

/// Tallies every actor's log; `repair` cuts torn last lines (only once every writer is gone).
pub(crate) fn read_all_logs(dir: &Path, n: u16, repair: bool) -> Result<Tally, ActorError> {
    let mut t = Tally::default();
    for id in 0..n {
        let path = log_path(dir, id);
        let records = if repair {
            repair_and_read(&path)?
        } else {
            read_records(&path)?
        };
        for r in records {
            t.add(&r);
        }
    }
    Ok(t)
}

pub(crate) fn read_json(path: &Path) -> Option<serde_json::Value> {
    let text = std::fs::read_to_string(path).ok()?;
    serde_json::from_str(&text).ok()
}

/// `spawn-actors --ingest-only --json` output.
#[derive(Clone, Debug, Serialize)]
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

/// Reads the actors' reports of an ingest-only run.
pub fn ingest_result(spec: &RunSpec, s: &Summary) -> Result<IngestResult, ActorError> {
    let (mut start, mut end) = (u64::MAX, 0u64);
    let dir = spec.dir.join("actors");
    let entries =
        std::fs::read_dir(&dir).map_err(|e| ActorError::Io(format!("{}: {e}", dir.display())))?;
    for e in entries.flatten() {
        if let Some(v) = read_json(&e.path()) {
            let (a, b) = (
                v["start_ns"].as_u64().unwrap_or(0),
                v["end_ns"].as_u64().unwrap_or(0),
            );
            if a > 0 {
                start = start.min(a);
                end = end.max(b);
            }
        }
    }
    let span = end.saturating_sub(start) as f64 / 1e9;
    let learner = read_json(&spec.dir.join("learner.json")).unwrap_or_default();
    let lost = learner["lost_batches"].as_u64().unwrap_or(0)
        * u64::from(spec.manifest.config.batch_records);
    Ok(IngestResult {
        n: spec.actors(),
        env_steps: s.transitions_published,
        env_steps_per_s: if span > 0.0 {
            s.transitions_published as f64 / span
        } else {
            0.0
        },
        dropped_samples: s.dropped_samples + lost,
        lossless: spec.lossless(),
        received: s.transitions_received,
    })
}
