//! What a run reports: `summary.json` ([`SpawnSummary`], from the episode logs and the
//! actors' and the learner's reports, all read typed), live tallies, and the ingest
//! benchmark's result.

use std::path::Path;

pub use proto::{Accounting, HostBooks, IngestResult, SpawnSummary};
use proto::{ActorReport, LearnerReport, ManualReset, RunCounters, json_file};

use crate::bridge::learner_host::{HostState, RemoteBooks};
use crate::children::{Proc, Role};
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

/// The books: the learner's report against every actor process's (both read typed; a
/// process killed before writing its report has none). `learner_known`: the last learner
/// stopped cleanly and reported; when it did not, what it received is unknown and no
/// process's balance can be checked (`balanced: None`). `remote`: the books of the slots run
/// by actor hosts (their processes' reports were filed here by the bridge; a lost host's
/// unreported processes count what its bridge last said it forwarded, less what arrived,
/// as lost).
pub(crate) fn account(
    dir: &Path,
    procs: &[Proc],
    s: &mut SpawnSummary,
    learner_known: bool,
    remote: Option<&RemoteBooks>,
) -> Result<(), RuntimeError> {
    let learner = learner_report(dir)?;
    s.updates = learner.updates;
    s.predictor_updates = learner.predictor_updates;
    s.transitions_received = learner.received;
    for p in procs {
        let Role::Actor(id) = p.role else { continue };
        let newest = remote.and_then(|r| r.newest.get(&id).copied());
        let incarnations = match newest {
            // A remote slot: every process it had, on any host or here.
            Some(n) => 1..=n.max(p.incarnation),
            None => p.incarnation.saturating_sub(p.restarts as u16)..=p.incarnation,
        };
        for inc in incarnations {
            if inc == 0 {
                continue;
            }
            let rep = actor_report(dir, id, inc)?;
            let recv = learner.received_from(id, inc);
            let host = remote.and_then(|r| r.ran_on.get(&(id, inc)).cloned());
            if newest.is_some() && rep.is_none() && recv == 0 && host.is_none() {
                continue;
            }
            let relay = remote.map_or(0, |r| r.relay_dropped.get(&(id, inc)).copied().unwrap_or(0));
            let lost_with_host = remote.and_then(|r| r.lost_with_host.get(&(id, inc)).copied());
            let a = match (&rep, lost_with_host) {
                (Some(r), _) => Accounting {
                    actor: id,
                    incarnation: inc,
                    published: Some(r.published),
                    received: recv,
                    received_earlier: Some(r.received_by_earlier_learners),
                    lost: Some(r.lost),
                    dropped: Some(r.dropped + relay),
                    balanced: learner_known.then(|| {
                        r.published
                            == recv + r.received_by_earlier_learners + r.lost + r.dropped + relay
                    }),
                    host,
                },
                (None, Some(sent)) => {
                    // Lost with its host: what left that host, as of its last books.
                    let published = sent.max(recv + relay);
                    Accounting {
                        actor: id,
                        incarnation: inc,
                        published: Some(published),
                        received: recv,
                        received_earlier: None,
                        lost: Some(published - recv - relay),
                        dropped: Some(relay),
                        balanced: None,
                        host,
                    }
                }
                (None, None) => Accounting {
                    actor: id,
                    incarnation: inc,
                    received: recv,
                    host,
                    ..Accounting::default()
                },
            };
            s.unacked_at_learner_restart +=
                rep.as_ref().map_or(0, |r| r.unacked_at_learner_restart);
            s.transitions_published += a.published.unwrap_or(0);
            s.dropped_samples += a.dropped.unwrap_or(0);
            s.transitions_received_by_earlier_learners += a.received_earlier.unwrap_or(0);
            s.transitions_lost += a.lost.unwrap_or(0);
            s.accounting.push(a);
        }
    }
    s.balanced = s
        .accounting
        .iter()
        .filter_map(|a| a.balanced)
        .reduce(|a, b| a && b);
    if let Some(r) = remote {
        s.hosts = r
            .hosts
            .iter()
            .map(|(name, h)| host_books(name, h, &s.accounting))
            .collect();
    }
    Ok(())
}

/// One actor host's books from its processes' rows.
fn host_books(name: &str, h: &HostState, rows: &[Accounting]) -> HostBooks {
    let mut b = HostBooks {
        host: name.to_owned(),
        actors: h.actors.clone(),
        lost: h.lost,
        finished: h.finished,
        balanced: true,
        ..HostBooks::default()
    };
    for a in rows.iter().filter(|a| a.host.as_deref() == Some(name)) {
        b.published += a.published.unwrap_or(0);
        b.received += a.received + a.received_earlier.unwrap_or(0);
        b.dropped += a.dropped.unwrap_or(0);
        b.lost_transitions += a.lost.unwrap_or(0);
        if a.balanced == Some(false) {
            b.balanced = false;
        }
    }
    b.balanced &= b.published == b.received + b.dropped + b.lost_transitions;
    b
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
