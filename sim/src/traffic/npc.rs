//! A surrounding vehicle's state.

use crate::math::Real;

/// State of one surrounding vehicle slot.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Npc {
    /// Whether the slot currently holds a vehicle on the road.
    pub active: bool,
    /// Index of its path in the task's path list.
    pub path: usize,
    /// Arc length of its centre on the path.
    pub s: Real,
    /// Speed.
    pub v: Real,
    /// Last acceleration.
    pub a: Real,
    /// Desired speed.
    pub v0: Real,
    /// Steps to wait before respawning after leaving the map.
    pub respawn_in: u32,
    /// Its driver's reaction time, in steps: it sees the ego as the ego was this many steps
    /// ago (drawn per vehicle when it spawns).
    pub reaction_steps: u8,
    /// Whether it is braking for the ego: it decided to yield to the ego in a crossing or
    /// oncoming zone ahead (it could still stop comfortably when it saw the ego there), or it
    /// is braking hard because a collision with the ego was otherwise certain. Kept until the
    /// ego, as this driver sees it, no longer occupies such a zone ahead.
    pub braking_for_ego: bool,
    /// While it waits for the ego in a crossing or oncoming zone: the end, on the ego's
    /// route, of the earliest such zone (infinite otherwise).
    pub ego_zone_end: Real,
}
