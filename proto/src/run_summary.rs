//! What `spawn-actors` reports at the end of a run: `DIR/summary.json` ([`SpawnSummary`], with
//! per-actor-process [`Accounting`]) and the ingest benchmark's result ([`IngestResult`],
//! `--ingest-only --json`).

use serde::{Deserialize, Serialize};

use crate::Task;
use crate::evaluation::Evaluation;
use crate::run_config::Method;
use crate::run_record::RunCounters;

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
    /// Whether the learner's checkpoints hold its replay (`learner.checkpoint-replay`): if
    /// not, every learner restart and resume began from an empty replay (the networks,
    /// optimiser and schedule are restored either way).
    pub replay_checkpointed: bool,
    /// Curriculum daemon restarts.
    pub curriculum_restarts: u32,
    /// Final evaluation success rate (external resets; not counted as manual resets).
    pub success_rate: Option<f64>,
    /// Final evaluation average steps.
    pub avg_steps: Option<f64>,
    /// The final evaluation in full (held-out scenarios).
    pub evaluation: Option<Evaluation>,
    /// Seconds from start to summary (summed over the run's segments).
    pub wall_s: f64,
    /// Stopped by Ctrl-C before the budget was done.
    pub interrupted: bool,
    /// The failure that ended this segment when the books could still be written (a learner
    /// that could not stop cleanly); `--resume` continues such a run.
    pub failed: Option<String>,
    /// Per actor process: published = received + dropped?
    pub accounting: Vec<Accounting>,
    /// Per actor host that joined over the network, its books (empty for a one-host run).
    pub hosts: Vec<HostBooks>,
    /// The run's segments (a first start and each `--resume`), oldest first: the totals
    /// above cover all of them; each entry is what that segment alone did.
    pub segments: Vec<Segment>,
}

/// What one segment of a run (its first start, or one `--resume`) did.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Segment {
    /// Episodes on record when the segment ended (cumulative).
    pub episodes_at_end: u64,
    /// Forward transitions its actors sent.
    pub transitions_published: u64,
    /// Of those, received by its learner processes.
    pub transitions_received: u64,
    /// Lost with a replaced learner or sent while none listened.
    pub transitions_lost: u64,
    /// Dropped by the transport.
    pub dropped_samples: u64,
    /// Seconds it ran.
    pub wall_s: f64,
    /// Stopped by Ctrl-C before the budget was done.
    pub interrupted: bool,
}

impl SpawnSummary {
    /// This segment's own books as a [`Segment`] (before [`SpawnSummary::continue_from`]).
    pub fn segment(&self) -> Segment {
        Segment {
            episodes_at_end: self.counters.episodes,
            transitions_published: self.transitions_published,
            transitions_received: self.transitions_received
                + self.transitions_received_by_earlier_learners,
            transitions_lost: self.transitions_lost,
            dropped_samples: self.dropped_samples,
            wall_s: self.wall_s,
            interrupted: self.interrupted,
        }
    }

    /// Folds the summary of the run's earlier segments (`earlier`, the `summary.json` a
    /// resume found) into this segment's, so the totals cover the whole run: what earlier
    /// segments' learners received counts as received by earlier learners, their actor
    /// processes' books are kept (received likewise moved to `received_earlier`), restarts
    /// and seconds add up, and `segments` lists every segment. Episode counters are not
    /// touched: they come from the episode logs, which already span the run.
    pub fn continue_from(&mut self, mut earlier: SpawnSummary) {
        let this = self.segment();
        self.segments = if earlier.segments.is_empty() {
            vec![earlier.segment()]
        } else {
            std::mem::take(&mut earlier.segments)
        };
        self.segments.push(this);
        self.transitions_published += earlier.transitions_published;
        self.transitions_received_by_earlier_learners +=
            earlier.transitions_received + earlier.transitions_received_by_earlier_learners;
        self.transitions_lost += earlier.transitions_lost;
        self.dropped_samples += earlier.dropped_samples;
        self.unacked_at_learner_restart += earlier.unacked_at_learner_restart;
        self.actor_restarts += earlier.actor_restarts;
        self.learner_restarts += earlier.learner_restarts;
        self.curriculum_restarts += earlier.curriculum_restarts;
        self.wall_s += earlier.wall_s;
        let mut accounting: Vec<Accounting> = earlier
            .accounting
            .into_iter()
            .map(|mut a| {
                a.received_earlier = Some(a.received_earlier.unwrap_or(0) + a.received);
                a.received = 0;
                a
            })
            .collect();
        accounting.append(&mut self.accounting);
        self.accounting = accounting;
        self.balanced = self
            .accounting
            .iter()
            .filter_map(|a| a.balanced)
            .reduce(|a, b| a && b);
    }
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
    /// The actor host it ran on (`None`: the learner host).
    pub host: Option<String>,
}

/// One actor host's books in the learner host's `summary.json`.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct HostBooks {
    /// The host's name.
    pub host: String,
    /// The actor slots it ran.
    pub actors: Vec<u16>,
    /// Whether it disappeared at least once before it finished (killed, unplugged).
    pub lost: bool,
    /// Whether it finished and filed its reports.
    pub finished: bool,
    /// Forward transitions its actor processes sent (from their reports; for a lost host,
    /// what its bridge had forwarded by its last books message, or what arrived if more).
    pub published: u64,
    /// Received by the learner from its processes.
    pub received: u64,
    /// Dropped on the way and counted: by its transport, or by the learner host's relay.
    pub dropped: u64,
    /// Lost with a replaced learner (counted by its actors), or in flight when the host
    /// was lost (`published - received` of a lost host's unreported processes).
    pub lost_transitions: u64,
    /// `published == received + dropped + lost_transitions` (a finished host's books are
    /// exact; a lost host's `published` is as of its last books message).
    pub balanced: bool,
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

#[cfg(test)]
mod tests {
    use super::*;

    fn segment(
        published: u64,
        received: u64,
        earlier: u64,
        lost: u64,
        dropped: u64,
    ) -> SpawnSummary {
        let a = Accounting {
            actor: 0,
            incarnation: 1,
            published: Some(published),
            received,
            received_earlier: Some(earlier),
            lost: Some(lost),
            dropped: Some(dropped),
            balanced: Some(published == received + earlier + lost + dropped),
            host: None,
        };
        SpawnSummary {
            transitions_published: published,
            transitions_received: received,
            transitions_received_by_earlier_learners: earlier,
            transitions_lost: lost,
            dropped_samples: dropped,
            learner_restarts: 1,
            wall_s: 10.0,
            balanced: a.balanced,
            accounting: vec![a],
            ..SpawnSummary::default()
        }
    }

    /// Three segments: totals over all, the last learner's receipts apart, every actor
    /// process's books kept and still balancing, one entry per segment.
    #[test]
    fn resumed_books_continue_across_segments() {
        let mut second = segment(50, 40, 0, 10, 0);
        second.accounting[0].incarnation = 2;
        second.continue_from(segment(100, 70, 20, 5, 5));
        let mut third = segment(30, 30, 0, 0, 0);
        third.accounting[0].incarnation = 3;
        third.interrupted = false;
        third.continue_from(second);
        assert_eq!(third.transitions_published, 180);
        assert_eq!(third.transitions_received, 30);
        assert_eq!(third.transitions_received_by_earlier_learners, 130);
        assert_eq!(third.transitions_lost, 15);
        assert_eq!(third.dropped_samples, 5);
        assert_eq!(
            third.transitions_published,
            third.transitions_received
                + third.transitions_received_by_earlier_learners
                + third.transitions_lost
                + third.dropped_samples
        );
        assert_eq!(third.learner_restarts, 3);
        assert_eq!(third.wall_s, 30.0);
        assert_eq!(third.balanced, Some(true));
        let incs: Vec<u16> = third.accounting.iter().map(|a| a.incarnation).collect();
        assert_eq!(incs, [1, 2, 3]);
        assert_eq!(third.accounting[0].received, 0);
        assert_eq!(third.accounting[0].received_earlier, Some(90));
        let published: Vec<u64> = third
            .segments
            .iter()
            .map(|s| s.transitions_published)
            .collect();
        assert_eq!(published, [100, 50, 30]);
        // An unbalanced earlier process stays visible in the totals' verdict.
        let mut bad = segment(10, 10, 0, 0, 0);
        bad.continue_from(segment(10, 5, 0, 0, 0));
        assert_eq!(bad.balanced, Some(false));
    }
}
