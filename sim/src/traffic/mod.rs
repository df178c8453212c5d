//! Surrounding traffic: vehicles that follow fixed routes with IDM car-following, ignore
//! right of way among themselves but keep a junction's box clear, and do not expect the ego:
//! they see it with a reaction time, yield to it only when they could still stop comfortably,
//! and otherwise brake hard only when a collision is otherwise certain. The rules are in
//! `rules`; this module applies them each step and spawns the scenario's vehicles.

pub mod idm;
pub mod npc;
pub mod perception;
pub mod rules;

pub use idm::Idm;
pub use npc::Npc;
pub use perception::{EgoSeen, EgoTrack};

use crate::conflict::{Conflict, ConflictKind, ConflictTable};
use crate::math::{Point2, Real, Rng, Vec2};
use crate::road::Path;
use crate::tasks::TaskSpec;
use rules::{
    STOP_MARGIN, brake_limit_for_leader, can_stop_comfortably, collision_certain, ego_stop_margin,
    leader_position, occupies, stop_for,
};
use serde::{Deserialize, Serialize};

/// Index of the first traffic path in the environment's path list (0 and 1 are the ego's).
pub(crate) const TRAFFIC0: usize = 2;

/// How surrounding drivers behave (serde, every field defaulted, unknown keys refused).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields, rename_all = "kebab-case")]
pub struct TrafficConfig {
    /// Multiplier on every scenario's number of surrounding vehicles.
    pub scale: Real,
    /// Shortest reaction time of a driver to the ego (s); each vehicle draws its own,
    /// uniformly between this and `reaction-max`.
    pub reaction_min: Real,
    /// Longest reaction time (s), at most 1.5.
    pub reaction_max: Real,
    /// Deceleration a driver accepts to yield to the ego or to follow a car that cut in
    /// (m/s²); harder braking (up to `idm.max-brake`) only when a collision is otherwise
    /// certain.
    pub comfortable_decel: Real,
    /// Car-following model.
    pub idm: Idm,
}

impl Default for TrafficConfig {
    fn default() -> Self {
        Self {
            scale: 1.0,
            reaction_min: 0.5,
            reaction_max: 1.0,
            comfortable_decel: 3.5,
            idm: Idm::default(),
        }
    }
}

/// The static road the traffic drives on.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Road<'a> {
    pub paths: &'a [Path],
    pub conflicts: &'a ConflictTable,
    pub spec: &'a TaskSpec,
    /// Vehicle length (m).
    pub len: Real,
    /// Vehicle width (m).
    pub width: Real,
    /// Step (s).
    pub dt: Real,
}

/// For a vehicle at `s` on path A inside crossing/oncoming zone `c` (A against the ego's
/// path) that the ego, seen at `e`, occupies: the gap (bumper to the ego's body, along A)
/// if the ego is ahead of it — head-on along the shared stretch of an oncoming zone, or
/// across its path at the crossing point of a crossing zone.
fn ego_ahead_in_zone(c: &Conflict, s: Real, e: EgoSeen, len: Real, width: Real) -> Option<Real> {
    let (a, b) = c.anchor;
    let g = match c.kind {
        ConflictKind::Opposite => a - (e.s - b) - s - len,
        ConflictKind::Cross if (e.s - b).abs() < len / 2.0 + width => {
            a - width / 2.0 - 0.3 - (s + len / 2.0)
        }
        _ => return None,
    };
    (g > -0.5).then_some(g.max(0.0))
}

/// Surrounding vehicles waiting for the ego ([`Traffic::held_by_ego`]).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Held {
    /// Bit `i`: vehicle slot `i` is held (slots past 128 never are).
    pub mask: u128,
    /// Arc length on the ego's path whose passing by the ego's rear may release the first of
    /// them (the earliest end of a zone that holds one; infinite when none is held).
    pub release_s: Real,
}

impl Held {
    /// Whether vehicle slot `i` is held.
    #[inline]
    pub fn contains(&self, i: usize) -> bool {
        i < 128 && self.mask & (1 << i) != 0
    }
}

/// The surrounding vehicles of one environment.
#[derive(Clone, Debug)]
pub(crate) struct Traffic {
    /// Vehicle slots (inactive ones wait to respawn).
    pub npcs: Vec<Npc>,
    /// Slots the current scenario uses.
    pub episode_npcs: usize,
    /// Per path: its junction boxes ([`rules::crossing_boxes`]).
    boxes: Vec<Vec<(Real, Real)>>,
    /// The ego's recent states, as drivers see them.
    pub seen: EgoTrack,
    rng: Rng,
    cfg: TrafficConfig,
    /// Half extents of every surrounding vehicle.
    pub half: Vec2,
}

impl Traffic {
    /// Traffic for a task whose paths have `boxes`, with room for `slots` vehicles.
    pub fn new(
        boxes: Vec<Vec<(Real, Real)>>,
        slots: usize,
        cfg: TrafficConfig,
        half: Vec2,
    ) -> Self {
        Self {
            npcs: vec![Npc::default(); slots],
            episode_npcs: 0,
            boxes,
            seen: EgoTrack::default(),
            rng: Rng::new(0),
            cfg,
            half,
        }
    }

    /// The scenario's number of vehicles for a base count.
    pub fn scaled(&self, n: usize) -> usize {
        (n as Real * self.cfg.scale).round().max(0.0) as usize
    }

    /// Removes every vehicle and stops respawning.
    pub fn clear(&mut self) {
        self.npcs.fill(Npc::default());
        self.episode_npcs = 0;
    }

    /// Starts a scenario of `count` vehicles from `rng`, placed clear of the ego (at `ego`,
    /// seen standing at `seen`) and of each other.
    pub fn spawn_scenario(&mut self, road: &Road<'_>, count: usize, rng: Rng, ego: Point2) {
        self.rng = rng;
        self.npcs.fill(Npc::default());
        self.episode_npcs = count;
        let routes = road.paths.len() - TRAFFIC0;
        for k in 0..count {
            for _attempt in 0..12 {
                let path = TRAFFIC0 + self.rng.below(routes);
                let entry =
                    road.spec.map.lanes[road.spec.traffic_routes[path - TRAFFIC0][0]].length;
                let s = self.rng.range(0.0, entry + 4.0);
                let p = road.paths[path].point_at(s);
                if self.clear_of_vehicles(road, p, 14.0, ego) {
                    let v0 = self.rng.range(7.0, 10.0);
                    let v = v0 * self.rng.range(0.6, 1.0);
                    self.npcs[k] = self.vehicle(path, s, v, v0, road.dt);
                    break;
                }
            }
            if !self.npcs[k].active {
                self.npcs[k].respawn_in = self.respawn_delay(road);
            }
        }
    }

    /// A new vehicle, with its driver's reaction time drawn.
    fn vehicle(&mut self, path: usize, s: Real, v: Real, v0: Real, dt: Real) -> Npc {
        let t = self.rng.range(self.cfg.reaction_min, self.cfg.reaction_max);
        Npc {
            active: true,
            path,
            s,
            v,
            v0,
            reaction_steps: (t / dt)
                .round()
                .clamp(0.0, perception::MAX_REACTION_STEPS as Real)
                as u8,
            ego_zone_end: Real::INFINITY,
            ..Npc::default()
        }
    }

    /// Puts a vehicle on path `path` at `s` with speed `v` (constructed scenarios; it never
    /// respawns). Its driver reacts at the shortest reaction time.
    pub fn place(&mut self, path: usize, s: Real, v: Real, dt: Real) {
        if self.npcs.iter().all(|n| n.active) {
            self.npcs.push(Npc::default());
        }
        let reaction_steps = (self.cfg.reaction_min / dt).round() as u8;
        if let Some(slot) = self.npcs.iter_mut().find(|n| !n.active) {
            *slot = Npc {
                active: true,
                path,
                s,
                v,
                v0: v.max(1.0),
                respawn_in: u32::MAX,
                reaction_steps,
                ego_zone_end: Real::INFINITY,
                ..Npc::default()
            };
        }
    }

    fn respawn_delay(&mut self, road: &Road<'_>) -> u32 {
        let (lo, hi) = road.spec.respawn_delay;
        lo + self.rng.below((hi - lo + 1) as usize) as u32
    }

    fn clear_of_vehicles(&self, road: &Road<'_>, p: Point2, radius: Real, ego: Point2) -> bool {
        let r2 = radius * radius;
        if (ego - p).norm_squared() < r2 {
            return false;
        }
        self.npcs
            .iter()
            .filter(|n| n.active)
            .all(|n| (road.paths[n.path].point_at(n.s) - p).norm_squared() >= r2)
    }

    /// One step: the drivers see the ego at `seen` (now; each reacts to an older state) and
    /// accelerate from the current state (Jacobi), then everything integrates; vehicles
    /// that left the map respawn at a route start after a delay, clear of the ego at `ego`.
    pub fn step(&mut self, road: &Road<'_>, seen: EgoSeen, ego: Point2) {
        self.seen.push(seen);
        for i in 0..self.npcs.len() {
            if self.npcs[i].active {
                let (a, braking, zone_end) = self.accel(road, i);
                let n = &mut self.npcs[i];
                n.a = a;
                n.braking_for_ego = braking;
                n.ego_zone_end = zone_end;
            }
        }
        let dt = road.dt;
        for i in 0..self.npcs.len() {
            let n = &mut self.npcs[i];
            if n.active {
                let v_new = (n.v + n.a * dt).max(0.0);
                n.s += 0.5 * (n.v + v_new) * dt;
                n.v = v_new;
                if n.s >= road.paths[n.path].length() {
                    n.active = false;
                    let delay = self.respawn_delay(road);
                    self.npcs[i].respawn_in = delay;
                }
            } else if i < self.episode_npcs {
                if n.respawn_in > 0 {
                    n.respawn_in -= 1;
                } else {
                    self.try_respawn(road, i, ego);
                }
            }
        }
    }

    fn try_respawn(&mut self, road: &Road<'_>, i: usize, ego: Point2) {
        let routes = road.paths.len() - TRAFFIC0;
        let path = TRAFFIC0 + self.rng.below(routes);
        let p = road.paths[path].point_at(0.0);
        if self.clear_of_vehicles(road, p, 20.0, ego) {
            let v0 = self.rng.range(7.0, 10.0);
            self.npcs[i] = self.vehicle(path, 0.0, v0 * 0.8, v0, road.dt);
        } else {
            self.npcs[i].respawn_in = 5;
        }
    }

    /// IDM acceleration of vehicle `i` against everything in its path, whether it is braking
    /// for the ego, and (when it waits for the ego in a crossing or oncoming zone and can
    /// stop there) that zone's end on the ego's route.
    fn accel(&self, road: &Road<'_>, i: usize) -> (Real, bool, Real) {
        let me = self.npcs[i];
        let len = road.len;
        let idm = &self.cfg.idm;
        let path = &road.paths[me.path];
        let v_des = me.v0.min(path.vmax_at(me.s + me.v));
        let boxes = &self.boxes[me.path];
        let front = me.s + len / 2.0;
        // Other surrounding vehicles: seen as they are.
        let (mut gap, mut dv) = (Real::INFINITY, 0.0);
        for (j, o) in self.npcs.iter().enumerate() {
            if j == i || !o.active {
                continue;
            }
            for c in road.conflicts.get(me.path, o.path) {
                let g = match c.kind {
                    ConflictKind::Follow => {
                        leader_position(c, o.s, me.s, len).map(|m| (m - me.s - len, me.v - o.v))
                    }
                    ConflictKind::Cross | ConflictKind::Opposite => {
                        if occupies(c, o.s, len) {
                            stop_for(boxes, c.a0, front, false)
                                .map(|stop_at| (stop_at - front - STOP_MARGIN, me.v))
                        } else {
                            None
                        }
                    }
                };
                if let Some((g, d)) = g
                    && g < gap
                {
                    (gap, dv) = (g, d);
                }
            }
        }
        let mut a = idm.accel(me.v, v_des, gap, dv);
        // The ego: seen as it was one reaction time ago, and not expected.
        let e = self.seen.ago(me.reaction_steps as usize);
        let (b_comf, b_max) = (self.cfg.comfortable_decel, idm.max_brake);
        let (mut eg, mut edv, mut limit) = (Real::INFINITY, 0.0, b_max);
        let mut braking = false;
        let mut zone_end = Real::INFINITY;
        for c in road.conflicts.get(me.path, e.path) {
            match c.kind {
                ConflictKind::Follow => {
                    if let Some(m) = leader_position(c, e.s, me.s, len) {
                        let g = m - me.s - len;
                        if g < eg {
                            (eg, edv) = (g, me.v - e.v);
                            limit = brake_limit_for_leader(edv, g, b_comf, b_max);
                        }
                    }
                }
                ConflictKind::Cross | ConflictKind::Opposite => {
                    if !occupies(c, e.s, len) {
                        continue;
                    }
                    let Some(stop_at) = stop_for(boxes, c.a0, front, true) else {
                        // Already inside the zone: only a crash that is otherwise certain
                        // makes it brake, for the ego ahead on its path.
                        if let Some(g) = ego_ahead_in_zone(c, me.s, e, len, road.width)
                            && (me.braking_for_ego
                                || collision_certain(me.v + e.v * 0.5, g, b_max, road.dt))
                        {
                            braking = true;
                            if g < eg {
                                (eg, edv, limit) = (g, me.v, b_max);
                            }
                            // Stopped (or stopping) for it, it waits until the ego has left
                            // the zone.
                            zone_end = zone_end.min(c.b1);
                        }
                        continue;
                    };
                    let g = stop_at - front - ego_stop_margin(c.kind);
                    // Yield if it could still stop comfortably when it saw the ego there
                    // (and keep yielding), else brake only if a crash is otherwise certain.
                    if me.braking_for_ego
                        || can_stop_comfortably(me.v, g, b_comf)
                        || collision_certain(me.v, g, b_max, road.dt)
                    {
                        braking = true;
                        if g < eg {
                            (eg, edv, limit) = (g, me.v, b_max);
                        }
                        let stoppable =
                            me.v < 0.1 || me.v * me.v / (2.0 * 0.75 * b_max) + me.v * road.dt < g;
                        if stoppable {
                            zone_end = zone_end.min(c.b1);
                        }
                    }
                }
            }
        }
        if eg.is_finite() {
            a = a.min(idm.accel(me.v, v_des, eg, edv).max(-limit));
        }
        (a, braking, zone_end)
    }

    /// Whether a driver on `path` with its nose at `front` and speed `v` when it first sees
    /// the ego in a zone of kind `kind` starting at `zone` on its path yields to it (the rule
    /// of [`Traffic::accel`]), with `margin` metres to spare.
    pub fn would_yield(
        &self,
        path: usize,
        zone: Real,
        kind: ConflictKind,
        front: Real,
        v: Real,
        margin: Real,
    ) -> bool {
        stop_for(&self.boxes[path], zone, front, true).is_some_and(|stop_at| {
            let gap = stop_at - front - ego_stop_margin(kind) - margin;
            can_stop_comfortably(v, gap, self.cfg.comfortable_decel)
        })
    }

    /// The longest reaction time of a driver (s).
    pub fn reaction_max(&self) -> Real {
        self.cfg.reaction_max
    }

    /// The vehicles that cannot move on before the ego does: those waiting for a zone the
    /// ego occupies ([`Npc::ego_zone_end`]), and those waiting for a held vehicle — queued
    /// behind one (the nearest leader is held) or at the box of a zone one occupies.
    pub fn held_by_ego(&self, road: &Road<'_>) -> Held {
        let n = self.npcs.len().min(128);
        let mut held = Held {
            mask: 0,
            release_s: Real::INFINITY,
        };
        for (i, me) in self.npcs[..n].iter().enumerate() {
            if me.active && me.ego_zone_end.is_finite() {
                held.mask |= 1 << i;
                held.release_s = held.release_s.min(me.ego_zone_end);
            }
        }
        if held.mask == 0 {
            return held;
        }
        // Each pass adds the vehicles waiting for one held so far.
        loop {
            let before = held.mask;
            for (i, me) in self.npcs[..n].iter().enumerate() {
                if held.contains(i) || !me.active {
                    continue;
                }
                let behind_held = self.leader(road, i).is_some_and(|l| held.contains(l));
                let at_held = self.npcs[..n]
                    .iter()
                    .enumerate()
                    .any(|(k, o)| held.contains(k) && self.waits_for(road, me, o));
                if behind_held || at_held {
                    held.mask |= 1 << i;
                }
            }
            if held.mask == before {
                return held;
            }
        }
    }

    /// Whether vehicle `me` stops, and can still stop, for a crossing or oncoming zone that
    /// vehicle `o` occupies (the rule of [`Traffic::accel`] between surrounding vehicles).
    fn waits_for(&self, road: &Road<'_>, me: &Npc, o: &Npc) -> bool {
        let len = road.len;
        let front = me.s + len / 2.0;
        let braking = me.v * me.v / (2.0 * 0.75 * self.cfg.idm.max_brake) + me.v * road.dt;
        road.conflicts.get(me.path, o.path).iter().any(|c| {
            c.kind != ConflictKind::Follow
                && occupies(c, o.s, len)
                && stop_for(&self.boxes[me.path], c.a0, front, false)
                    .is_some_and(|stop_at| me.v < 0.1 || stop_at - front - STOP_MARGIN > braking)
        })
    }

    /// The nearest vehicle ahead of vehicle `i` on a shared stretch (the leader its IDM
    /// follows).
    fn leader(&self, road: &Road<'_>, i: usize) -> Option<usize> {
        let me = &self.npcs[i];
        let mut best: Option<(usize, Real)> = None;
        for (j, o) in self.npcs.iter().enumerate() {
            if j == i || !o.active {
                continue;
            }
            for c in road.conflicts.get(me.path, o.path) {
                if c.kind != ConflictKind::Follow {
                    continue;
                }
                if let Some(m) = leader_position(c, o.s, me.s, road.len)
                    && best.is_none_or(|(_, b)| m < b)
                {
                    best = Some((j, m));
                }
            }
        }
        best.map(|(j, _)| j)
    }
}
