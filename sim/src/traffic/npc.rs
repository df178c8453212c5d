//! A surrounding vehicle: follows its route's centre line exactly (perfect tracking), with
//! IDM for speed. It brakes for whatever is *in* its path ahead — a leader on a shared
//! lane, or a vehicle already inside a conflict zone it has not entered yet — but it never
//! yields to a vehicle that is only about to enter: right of way is ignored. It keeps a
//! junction's box clear: before the box it stops short of it while any zone in it is
//! occupied; inside, it yields only to the ego (so traffic cannot lock itself up).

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
}
