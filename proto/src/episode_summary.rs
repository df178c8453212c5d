//! One finished (or lost) episode, as each actor writes it (one JSON line per episode) and
//! the supervisor reads it back for live progress and the exact final counts.

use serde::{Deserialize, Serialize};

/// One finished (or lost) episode.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct EpisodeRecord {
    /// The actor.
    pub actor: u16,
    /// Its process (1, 2, … over restarts).
    pub incarnation: u16,
    /// The actor's episode number (over all its processes).
    pub episode: u64,
    /// The initial state it started from.
    pub initial_state: usize,
    /// Forward-policy steps.
    pub forward_steps: u32,
    /// Rule-based (or reset-policy) steps, to the goal and back.
    pub reset_steps: u32,
    /// The forward policy reached the goal.
    pub reached_goal: bool,
    /// Aborted (novelty, or LNT's reset Q).
    pub aborted: bool,
    /// The manual reset it ended in: `teleport`, `collision`, `goal-failure`,
    /// `return-failure`, `lost` (the actor process died mid-episode), or none.
    pub manual_reset: Option<String>,
    /// The next episode's initial state.
    pub next_initial_state: usize,
    /// Policy version in use at the episode's end.
    pub policy_version: u64,
}

impl EpisodeRecord {
    /// `manual_reset` of an episode lost with its actor process.
    pub const LOST: &'static str = "lost";

    /// The record of an episode lost with its actor process.
    pub fn lost(actor: u16, incarnation: u16, episode: u64) -> Self {
        EpisodeRecord {
            actor,
            incarnation,
            episode,
            manual_reset: Some(Self::LOST.to_owned()),
            ..EpisodeRecord::default()
        }
    }
}
