//! Head-on standoffs and backing out of them. A car that pulled into an oncoming lane (to
//! pass DETOUR's parked cars) and stopped there can meet a driver who stopped in front of it,
//! waiting for it to leave the lane: the driver waits for the ego, the ego's way on is the
//! driver's place, and no forward action ends it — before backing up existed, such a drive
//! stood until its step budget ran out (a manual reset in training). The rule-based agent
//! (with `EnvConfig::agent_backs_up`) backs up along its route until its footprint has left
//! the oncoming zone, the driver passes, and the agent drives on by its gap acceptance.

use crate::conflict::ConflictKind;
use crate::env::Env;
use crate::math::Real;
use crate::traffic::rules::occupies;

/// Clearance kept behind the zone when backing out of it, and to a vehicle behind (m).
const BACK_UP_MARGIN: Real = 1.0;
/// The farthest the agent backs up to end one standoff (m): a standoff that needs more is
/// left as it is.
const MAX_BACK_UP: Real = 15.0;

impl Env {
    /// Whether one of the ego's routes runs head-on against a traffic route along a shared
    /// stretch (an oncoming zone): only then can a head-on standoff happen, and so only then
    /// can `agent_backs_up` change a trajectory.
    pub fn has_oncoming_zones(&self) -> bool {
        [crate::env::FORWARD, crate::env::RETURN].iter().any(|&e| {
            (crate::traffic::TRAFFIC0..self.paths.len()).any(|t| {
                self.conflicts
                    .get(t, e)
                    .iter()
                    .any(|c| c.kind == ConflictKind::Opposite)
            })
        })
    }

    /// If the ego stands in a head-on standoff now: the arc length on its route it must back
    /// up to (its footprint clear of every oncoming zone a standing driver waits for it to
    /// leave, by [`BACK_UP_MARGIN`]), provided that is within [`MAX_BACK_UP`] and nothing
    /// is in the way behind ([`Env::clear_behind`]).
    pub(crate) fn head_on_standoff(&self) -> Option<Real> {
        if self.ego.v.abs() >= 0.1 {
            return None;
        }
        let len = self.cfg.car.length;
        let mut to: Option<Real> = None;
        for n in self.traffic.npcs.iter() {
            if !n.active || n.v >= 0.1 || !n.ego_zone_end.is_finite() {
                continue;
            }
            for c in self.conflicts.get(n.path, self.ego_path) {
                if c.kind == ConflictKind::Opposite && occupies(c, self.ego_s, len) {
                    let t = c.b0 - len / 2.0 - BACK_UP_MARGIN;
                    to = Some(to.map_or(t, |x: Real| x.min(t)));
                }
            }
        }
        to.filter(|&t| t >= len && self.ego_s - t <= MAX_BACK_UP && self.clear_behind(t))
    }

    /// Whether the ego can back up to arc length `to` on its route: no surrounding vehicle
    /// on a stretch it shares with the ego is behind the ego and closer than a car length
    /// and [`BACK_UP_MARGIN`] behind `to`.
    pub(crate) fn clear_behind(&self, to: Real) -> bool {
        let len = self.cfg.car.length;
        self.traffic.npcs.iter().filter(|n| n.active).all(|n| {
            self.conflicts
                .get(self.ego_path, n.path)
                .iter()
                .filter(|c| c.kind == ConflictKind::Follow)
                .filter(|c| n.s >= c.b0 - len && n.s <= c.b1 + len)
                .all(|c| {
                    let m = c.map_b_to_a(n.s);
                    m >= self.ego_s || m < to - len - BACK_UP_MARGIN
                })
        })
    }
}
