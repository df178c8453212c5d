//! One finished episode (actor → learner metrics, supervisor).

use iceoryx2::prelude::ZeroCopySend;
use serde::{Deserialize, Serialize};

/// How an episode's forward phase ended.
#[repr(u8)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Outcome {
    /// Reached the goal.
    Goal = 0,
    /// Aborted by the novelty rule (or the learned reset rule).
    Aborted = 1,
    /// Collided.
    Collision = 2,
    /// Ran out of steps.
    Timeout = 3,
}

/// Why the harness had to teleport the car (a manual reset), if it had to.
#[repr(u8)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ManualResetCause {
    /// No manual reset: the car got back on its own.
    None = 0,
    /// A collision (irreversible).
    Collision = 1,
    /// The way back failed to reach the goal.
    GoalNotReached = 2,
    /// The return drive failed to reach an initial state.
    ReturnFailed = 3,
    /// The method always teleports (Random, Oracle baselines).
    Teleport = 4,
}

impl Outcome {
    /// From the wire code.
    pub const fn from_u8(v: u8) -> Option<Outcome> {
        match v {
            0 => Some(Outcome::Goal),
            1 => Some(Outcome::Aborted),
            2 => Some(Outcome::Collision),
            3 => Some(Outcome::Timeout),
            _ => None,
        }
    }
}

impl ManualResetCause {
    /// From the wire code.
    pub const fn from_u8(v: u8) -> Option<ManualResetCause> {
        match v {
            0 => Some(ManualResetCause::None),
            1 => Some(ManualResetCause::Collision),
            2 => Some(ManualResetCause::GoalNotReached),
            3 => Some(ManualResetCause::ReturnFailed),
            4 => Some(ManualResetCause::Teleport),
            _ => None,
        }
    }
}

/// Summary of one episode. Enums travel as `u8` codes (read them with the accessors).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[type_name("proto::EpisodeSummary")]
pub struct EpisodeSummary {
    /// Episode id, unique per actor.
    pub episode_id: u64,
    /// Policy version at the episode's start.
    pub policy_version: u64,
    /// Sum of forward-phase rewards.
    pub total_reward: f32,
    /// Forward-phase steps.
    pub steps: u32,
    /// Reset-to-goal plus return steps.
    pub reset_steps: u32,
    /// The actor.
    pub actor_id: u16,
    /// The initial state it started from.
    pub initial_state: u16,
    /// [`Outcome`] code.
    pub outcome: u8,
    /// [`ManualResetCause`] code.
    pub manual_reset: u8,
    /// Explicit padding, zero.
    pub _reserved: [u8; 6],
}

impl EpisodeSummary {
    /// The outcome; `None` for an unknown code.
    pub const fn outcome(&self) -> Option<Outcome> {
        Outcome::from_u8(self.outcome)
    }

    /// The manual-reset cause; `None` for an unknown code.
    pub const fn manual_reset(&self) -> Option<ManualResetCause> {
        ManualResetCause::from_u8(self.manual_reset)
    }
}
