//! What a training run in one process reports ([`LocalSummary`]: counters, final evaluation,
//! learning curves) and the file `reproduce` keeps per finished run ([`RunRecord`],
//! `runs/<task>-<method>-<seed>.json`). Fields added after the first runs were committed carry
//! `#[serde(default)]`, so every committed run file still loads.

use serde::{Deserialize, Serialize};

use crate::Task;
use crate::curves::Curves;
use crate::episode_summary::{EpisodeOutcome, ManualReset};
use crate::evaluation::Evaluation;
use crate::run_config::Method;

/// Counters over a run (one process's, or the supervisor's over all actors).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RunCounters {
    /// Episodes run.
    pub episodes: u64,
    /// Episodes whose forward policy reached the goal.
    pub forward_successes: u64,
    /// Episodes aborted (by novelty, or under LNT by the reset-Q rule).
    pub aborts: u64,
    /// Aborted episodes that still ended in a manual reset within
    /// [`crate::LATE_ABORT_STEPS`] steps of the way back: the abort came too late.
    pub late_aborts: u64,
    /// Manual resets of every cause.
    pub manual_resets: u64,
    /// … of which collisions.
    pub mr_collisions: u64,
    /// … of which failures to reach the goal.
    pub mr_goal_failures: u64,
    /// … of which failures to return.
    pub mr_return_failures: u64,
    /// … of which episodes lost with a killed actor process (distributed runs only).
    pub mr_lost: u64,
    /// Forward-policy steps.
    pub forward_steps: u64,
    /// Rule-based (LNT: reset-policy) steps.
    pub reset_steps: u64,
    /// Episodes started from each initial state.
    pub visits: Vec<u64>,
}

impl RunCounters {
    /// Counters for a task with `initial_states` initial states.
    pub fn new(initial_states: usize) -> Self {
        RunCounters {
            visits: vec![0; initial_states],
            ..RunCounters::default()
        }
    }

    /// Counts one finished (or lost) episode.
    pub fn record(&mut self, o: &EpisodeOutcome) {
        self.episodes += 1;
        self.forward_successes += u64::from(o.reached_goal);
        self.aborts += u64::from(o.aborted);
        self.late_aborts += u64::from(o.late_abort());
        self.forward_steps += u64::from(o.forward_steps);
        self.reset_steps += u64::from(o.reset_steps);
        if o.manual_reset != Some(ManualReset::Lost)
            && let Some(v) = self.visits.get_mut(o.initial_state)
        {
            *v += 1;
        }
        if let Some(m) = o.manual_reset {
            self.manual_resets += 1;
            match m {
                ManualReset::Collision => self.mr_collisions += 1,
                ManualReset::GoalFailure => self.mr_goal_failures += 1,
                ManualReset::ReturnFailure => self.mr_return_failures += 1,
                ManualReset::Lost => self.mr_lost += 1,
                ManualReset::Teleport => {}
            }
        }
    }

    /// Environment steps (forward + rule-based or reset-policy).
    pub fn env_steps(&self) -> u64 {
        self.forward_steps + self.reset_steps
    }
}

/// What LNT's reset agent did over a run.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LntStats {
    /// Reset-phase transitions it learned from.
    pub reset_transitions: u64,
    /// Its SAC updates.
    pub reset_updates: u64,
    /// Reset drives that ended at the next initial state.
    pub arrivals: u64,
    /// Abort checks (one per forward step).
    pub q_checks: u64,
    /// Checks below `q-min` (aborts).
    pub q_below: u64,
    /// Mean of the checked `Q(s, a)`.
    pub q_mean: f64,
    /// Smallest checked `Q(s, a)`.
    pub q_lowest: f64,
    /// Largest checked `Q(s, a)`.
    pub q_highest: f64,
}

/// What a training run in one process reports (`actor local`'s `summary.json`, and the
/// `detail` of every [`RunRecord`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LocalSummary {
    /// Task.
    pub task: Task,
    /// Method.
    pub method: Method,
    /// Seed.
    pub seed: u64,
    /// Training counters (episodes, manual resets by cause, steps, visits).
    #[serde(flatten)]
    pub counters: RunCounters,
    /// Environment steps (forward + rule-based).
    pub env_steps: u64,
    /// SAC updates.
    pub updates: u64,
    /// RND predictor updates.
    pub rnd_updates: u64,
    /// Success rate of the final evaluation.
    pub success_rate: f64,
    /// Average steps of the final evaluation.
    pub avg_steps: f64,
    /// The final evaluation in full (held-out scenarios; absent in files written before it
    /// was recorded).
    #[serde(default)]
    pub eval: Evaluation,
    /// Per-episode points, periodic evaluations, novelty maps (absent in the first runs).
    #[serde(default)]
    pub curves: Curves,
    /// LNT's reset agent (`lnt` only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lnt: Option<LntStats>,
    /// Wall-clock seconds of the whole run, where the caller measured it (`actor local`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall_s: Option<f64>,
}

/// One finished run, as `reproduce` stores it in `runs/<task>-<method>-<seed>.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// Task.
    pub task: Task,
    /// Method.
    pub method: Method,
    /// Seed.
    pub seed: u64,
    /// Training profile.
    pub profile: String,
    /// The digest of the configuration it was trained under (empty in files written before
    /// digests were recorded: such runs are never reused).
    #[serde(default)]
    pub profile_digest: String,
    /// Training episodes.
    pub episodes: u64,
    /// Manual resets over the whole run.
    pub manual_resets: u64,
    /// Success rate of the final evaluation.
    pub success_rate: f64,
    /// Average steps of the final evaluation.
    pub avg_steps: f64,
    /// The final evaluation in full (absent in files written before it was recorded).
    #[serde(default)]
    pub eval: Option<Evaluation>,
    /// Environment steps of training.
    pub env_steps: u64,
    /// Wall-clock seconds of the run.
    pub wall_s: f64,
    /// Seconds from the start of the run to the end of the training episodes behind each
    /// periodic evaluation in `detail.curves.evals` (same order; earlier evaluations' own time
    /// included). Empty in files written before the timings were recorded.
    #[serde(default)]
    pub eval_wall_s: Vec<f64>,
    /// Runs that were being trained at once (`reproduce --jobs`): wall-clock is comparable
    /// only between runs with the same value.
    #[serde(default = "one")]
    pub jobs: usize,
    /// Everything the run reported.
    pub detail: LocalSummary,
}

fn one() -> usize {
    1
}

impl RunRecord {
    /// Whether the run recorded the wall-clock of each of its periodic evaluations (every
    /// run with curves has at least the final evaluation; the first runs have no curves).
    pub fn timed(&self) -> bool {
        let evals = &self.detail.curves.evals;
        !evals.is_empty() && evals.len() == self.eval_wall_s.len()
    }
}
