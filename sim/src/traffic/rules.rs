//! The rules surrounding drivers follow where their paths meet others. Pure functions of
//! zone geometry and kinematics, so each rule can be tested alone; `Traffic` applies them.
//!
//! - **Leaders**: a vehicle follows the nearest vehicle ahead on a shared stretch (IDM).
//! - **Keep the box clear**: before a junction's box (crossing/oncoming zones closer than a
//!   car length plus 2 m, merged) a vehicle stops short of the box while anything occupies a
//!   zone in it; inside the box it yields only to the ego, so vehicles that entered a clear
//!   box never wait for each other in it and traffic cannot lock itself up in a cycle.
//! - **The ego is not expected**: drivers see the ego with their reaction time
//!   ([`super::perception`]); they yield to it in a crossing or oncoming zone only if it was
//!   there while they could still stop comfortably ([`can_stop_comfortably`]), and
//!   otherwise brake — hard — only when a collision is otherwise certain
//!   ([`collision_certain`]). A car that crawls in front of them gets no free pass.

use crate::conflict::{Conflict, ConflictKind, ConflictTable, merge_zones};
use crate::math::Real;

/// Margin a driver keeps to where it stops (m).
pub const STOP_MARGIN: Real = 1.0;
/// Margin a driver keeps to an oncoming zone the ego occupies (m): the ego swerves back into
/// its own lane at the zone's end, next to where the driver waits.
pub const ONCOMING_STOP_MARGIN: Real = 4.0;

/// The margin a driver keeps to where it stops for the ego in a zone of kind `kind`.
#[inline]
pub fn ego_stop_margin(kind: ConflictKind) -> Real {
    if kind == ConflictKind::Opposite {
        ONCOMING_STOP_MARGIN
    } else {
        STOP_MARGIN
    }
}

/// Whether a vehicle at `sj` on the zone's other path is inside crossing/oncoming zone `c`.
#[inline]
pub fn occupies(c: &Conflict, sj: Real, len: Real) -> bool {
    sj + len / 2.0 > c.b0 && sj - len / 2.0 < c.b1
}

/// Where a surrounding vehicle with its nose at `front` stops for an occupied zone that
/// starts at `zone` on its path, or `None` if it drives on (module docs: keep the box clear;
/// `ego`: the zone is occupied by the ego, which is yielded to inside the box too).
#[inline]
pub fn stop_for(boxes: &[(Real, Real)], zone: Real, front: Real, ego: bool) -> Option<Real> {
    if front >= zone + 0.5 {
        return None;
    }
    let start = boxes
        .iter()
        .find(|b| zone >= b.0 - 0.01 && zone <= b.1 + 0.01)
        .map_or(zone, |b| b.0);
    if front < start + 0.5 {
        Some(start)
    } else {
        ego.then_some(zone)
    }
}

/// For a `Follow` zone `c` between a vehicle at `s` and another at `sj` on the zone's other
/// path: the other's arc length mapped onto the first path, if it is a leader — its nose
/// inside the shared stretch (the rule by which the rule-based agent considers itself
/// committed) and ahead.
#[inline]
pub fn leader_position(c: &Conflict, sj: Real, s: Real, len: Real) -> Option<Real> {
    if sj + len / 2.0 > c.b0 + 0.5 && sj - len / 2.0 <= c.b1 {
        let m = c.map_b_to_a(sj);
        (m > s + 0.01).then_some(m)
    } else {
        None
    }
}

/// Whether a driver closing at `closing` m/s on something `gap` metres ahead (bumper to
/// where it must stop) can still stop, or match speed, braking at no more than
/// `comfortable` m/s².
#[inline]
pub fn can_stop_comfortably(closing: Real, gap: Real, comfortable: Real) -> bool {
    closing < 0.5 || closing * closing / (2.0 * comfortable) <= gap
}

/// Whether a collision is otherwise certain: braking at `emergency` m/s² from the next step
/// on (one step of `dt` to react), the driver would only just stop within `gap`.
#[inline]
pub fn collision_certain(closing: Real, gap: Real, emergency: Real, dt: Real) -> bool {
    closing > 0.0 && closing * closing / (2.0 * emergency) + closing * dt >= gap - 0.5
}

/// The most a driver brakes for the ego as a leader: `comfortable`, unless that cannot avoid
/// the collision (the deceleration needed to match speeds within the gap exceeds it), then
/// `emergency`.
#[inline]
pub fn brake_limit_for_leader(
    closing: Real,
    gap: Real,
    comfortable: Real,
    emergency: Real,
) -> Real {
    if closing <= 0.0 || closing * closing / (2.0 * (gap - 0.5).max(0.1)) <= comfortable {
        comfortable
    } else {
        emergency
    }
}

/// The crossing and oncoming zones of path `path` against every other path, merged into
/// boxes a surrounding vehicle cannot stop inside without blocking a crossing route (zones
/// closer than a car length plus 2 m), in order along `path`.
pub fn crossing_boxes(table: &ConflictTable, path: usize, car_len: Real) -> Vec<(Real, Real)> {
    let zones = (0..table.len())
        .filter(|&other| other != path)
        .flat_map(|other| table.get(path, other).iter())
        .filter(|c| c.kind != ConflictKind::Follow)
        .map(|c| (c.a0, c.a1));
    merge_zones(zones.collect(), car_len)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn zone(a0: Real, a1: Real, b0: Real, b1: Real) -> Conflict {
        Conflict {
            a0,
            a1,
            b0,
            b1,
            anchor: (a0, b0),
            kind: ConflictKind::Cross,
        }
    }

    #[test]
    fn box_is_kept_clear_and_the_ego_is_yielded_to_inside_it() {
        let boxes = [(20.0, 40.0)];
        let inner = zone(30.0, 34.0, 10.0, 14.0);
        // Before the box: stop at its start, for anyone.
        assert_eq!(stop_for(&boxes, inner.a0, 10.0, false), Some(20.0));
        assert_eq!(stop_for(&boxes, inner.a0, 10.0, true), Some(20.0));
        // Inside the box, before the zone: only the ego is yielded to.
        assert_eq!(stop_for(&boxes, inner.a0, 25.0, false), None);
        assert_eq!(stop_for(&boxes, inner.a0, 25.0, true), Some(30.0));
        // Inside the zone: too late for anyone.
        assert_eq!(stop_for(&boxes, inner.a0, 31.0, true), None);
    }

    #[test]
    fn comfortable_stop_and_certain_collision() {
        // 9 m/s at 3.5 m/s² needs 11.6 m.
        assert!(can_stop_comfortably(9.0, 12.0, 3.5));
        assert!(!can_stop_comfortably(9.0, 11.0, 3.5));
        assert!(can_stop_comfortably(0.2, 0.0, 3.5), "standing still");
        // At 8 m/s² it needs 5.1 m plus 0.9 m of reaction step: certain below ~6.5 m.
        assert!(collision_certain(9.0, 6.0, 8.0, 0.1));
        assert!(!collision_certain(9.0, 8.0, 8.0, 0.1));
        assert!(!collision_certain(0.0, 0.0, 8.0, 0.1));
    }

    #[test]
    fn a_cut_in_is_met_with_comfortable_braking_unless_it_cannot_avoid_the_crash() {
        // Closing at 3 m/s with 10 m: 0.47 m/s² needed.
        assert_eq!(brake_limit_for_leader(3.0, 10.0, 3.5, 8.0), 3.5);
        // Closing at 8 m/s with 5 m: 7.1 m/s² needed.
        assert_eq!(brake_limit_for_leader(8.0, 5.0, 3.5, 8.0), 8.0);
        assert_eq!(brake_limit_for_leader(-2.0, 1.0, 3.5, 8.0), 3.5);
    }

    #[test]
    fn occupancy_and_leaders() {
        let c = zone(0.0, 10.0, 50.0, 60.0);
        assert!(occupies(&c, 48.0, 4.6));
        assert!(!occupies(&c, 47.0, 4.6));
        assert!(!occupies(&c, 63.0, 4.6));
        let f = Conflict {
            kind: ConflictKind::Follow,
            anchor: (0.0, 50.0),
            ..c
        };
        assert_eq!(leader_position(&f, 55.0, 1.0, 4.6), Some(5.0));
        assert_eq!(leader_position(&f, 55.0, 6.0, 4.6), None, "behind");
        assert_eq!(
            leader_position(&f, 40.0, 1.0, 4.6),
            None,
            "not on the stretch"
        );
    }
}
