//! What a run reports: `summary.json` ([`SpawnSummary`], from the episode logs and the
//! actors' and the learner's reports, all read typed), live tallies, and the ingest
//! benchmark's result.

use std::path::Path;

pub use proto::{Accounting, IngestResult, SpawnSummary};
use proto::{ActorReport, LearnerReport, ManualReset, RunCounters, json_file};

use crate::episode_log::{EpisodeRecord, log_path, read_records, repair_and_read};
use crate::error::RuntimeError;
use crate::spec::RunSpec;

/// Live counters from the episode logs.
#[derive(Debug, Default)]
pub(crate) struct Tally {
    pub(crate) counters: RunCounters,
    recent: std::collections::VecDeque<bool>,
}

impl Tally {
    pub(crate) fn add(&mut self, r: &EpisodeRecord) {
        self.counters.record(&r.outcome);
        if r.outcome.manual_reset != Some(ManualReset::Lost) {
            self.recent.push_back(r.outcome.reached_goal);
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
pub(crate) fn read_all_logs(
    dir: &Path,
    n: u16,
    initial_states: usize,
    repair: bool,
) -> Result<Tally, RuntimeError> {
    let mut t = Tally {
        counters: RunCounters::new(initial_states),
        ..Tally::default()
    };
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

/// `DIR/learner.json`, or an empty report where the learner never wrote one (it was killed).
pub(crate) fn learner_report(dir: &Path) -> Result<LearnerReport, RuntimeError> {
    optional(json_file::read(&dir.join("learner.json")))
}

/// `DIR/actors/actor-<id>-<incarnation>.json`, or `None` where that process never wrote one
/// (it was killed).
pub(crate) fn actor_report(
    dir: &Path,
    id: u16,
    incarnation: u16,
) -> Result<Option<ActorReport>, RuntimeError> {
    let path = dir
        .join("actors")
        .join(format!("actor-{id}-{incarnation}.json"));
    optional(json_file::read(&path).map(Some))
}

/// A missing file is the default; a present but unreadable one is an error.
fn optional<T: Default>(r: Result<T, proto::FileError>) -> Result<T, RuntimeError> {
    match r {
        Err(e) if e.is_not_found() => Ok(T::default()),
        r => Ok(r?),
    }
}

/// Reads the actors' reports of an ingest-only run.
pub fn ingest_result(spec: &RunSpec, s: &SpawnSummary) -> Result<IngestResult, RuntimeError> {
    let (mut start, mut end) = (u64::MAX, 0u64);
    for a in &s.accounting {
        if let Some(r) = actor_report(&spec.dir, a.actor, a.incarnation)?
            && r.start_ns > 0
        {
            start = start.min(r.start_ns);
            end = end.max(r.end_ns);
        }
    }
    let span = end.saturating_sub(start) as f64 / 1e9;
    let lost =
        learner_report(&spec.dir)?.lost_batches * u64::from(spec.manifest.config.batch_records);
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
