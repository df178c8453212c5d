//! One finished (or lost) episode: what Algorithm 1's state machine reports for it
//! ([`EpisodeOutcome`], with the [`ManualReset`] it ended in), and the line each actor process
//! writes for it ([`EpisodeRecord`], one JSON line per episode) that the supervisor reads back
//! for live progress and the exact final counts.

use serde::{Deserialize, Serialize};

/// Why a person had to reset the car.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ManualReset {
    /// The method teleports after every episode.
    Teleport,
    /// A collision (forward, rule-based or reset policy).
    Collision,
    /// The rule-based agent (or LNT's reset policy) did not reach the goal in time.
    GoalFailure,
    /// The rule-based agent (or LNT's reset policy) did not get back to the next initial
    /// state in time; for LNT also: it stopped too far from it.
    ReturnFailure,
    /// The actor process died mid-episode (recorded by the supervisor, never by the state
    /// machine): a person has to put the car back.
    Lost,
}

/// What one episode did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct EpisodeOutcome {
    /// Initial state it started from.
    pub initial_state: usize,
    /// Steps under the forward policy.
    pub forward_steps: u32,
    /// Steps under the rule-based agent or the reset policy (to the goal and back).
    pub reset_steps: u32,
    /// The forward policy itself reached the goal.
    pub reached_goal: bool,
    /// The episode was aborted by the novelty rule (LNT: the reset-Q rule).
    pub aborted: bool,
    /// The manual reset it ended in, if any.
    pub manual_reset: Option<ManualReset>,
    /// Initial state of the next episode.
    pub next_initial_state: usize,
    /// Aborted episodes of runs that check their hand-overs: whether some driver could get
    /// from the hand-over state to the goal without a collision (`sim::eval::escapable`);
    /// `Some(false)`: the abort came too late for any driver tried, not just the rule-based
    /// agent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub handover_escapable: Option<bool>,
    /// Aborted episodes of runs that check their hand-overs: the car's speed (m/s) at the
    /// hand-over.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub handover_speed: Option<f32>,
    /// The abort preview (`rnd.abort-preview-decel`) fired the abort: the state at the
    /// car's stopping point was the novel one.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub preview_abort: bool,
    /// The rule-based drive on to the goal ended in a collision: the bearing (degrees, 0 dead
    /// ahead, ±180 behind, positive to the left) of what the car hit
    /// (`sim::Env::collision_bearing`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reset_crash_bearing: Option<f32>,
}

/// An aborted episode whose way back ends in a manual reset within this many steps counts
/// as a late abort ([`crate::RunCounters::late_aborts`]).
pub const LATE_ABORT_STEPS: u32 = 20;

impl EpisodeOutcome {
    /// Aborted, and the way back ended in a manual reset (not a lost process) within
    /// [`LATE_ABORT_STEPS`] steps.
    pub fn late_abort(&self) -> bool {
        self.aborted
            && self
                .manual_reset
                .is_some_and(|m| m != ManualReset::Lost && m != ManualReset::Teleport)
            && self.reset_steps <= LATE_ABORT_STEPS
    }
}

/// One finished (or lost) episode of one actor process.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct EpisodeRecord {
    /// The actor.
    pub actor: u16,
    /// Its process (1, 2, … over restarts).
    pub incarnation: u16,
    /// The actor's episode number (over all its processes).
    pub episode: u64,
    /// What the episode did.
    #[serde(flatten)]
    pub outcome: EpisodeOutcome,
    /// Policy version in use at the episode's end.
    pub policy_version: u64,
}

impl EpisodeRecord {
    /// The record of an episode lost with its actor process.
    pub fn lost(actor: u16, incarnation: u16, episode: u64) -> Self {
        EpisodeRecord {
            actor,
            incarnation,
            episode,
            outcome: EpisodeOutcome {
                manual_reset: Some(ManualReset::Lost),
                ..EpisodeOutcome::default()
            },
            ..EpisodeRecord::default()
        }
    }
}
