//! The environment: one task's world (ego, surrounding traffic, static obstacles), stepped
//! at a fixed rate. Reset (a teleport — in training, a manual reset), step with a
//! high-level action, switch the ego between its forward and return routes, and read
//! events, rewards and observations.

use crate::agent::{crossing_boxes, static_clusters};
use crate::config::EnvConfig;
use crate::conflict::{Conflict, ConflictKind, ConflictTable};
use crate::error::SimError;
use crate::events::{Action, Events, StepResult};
use crate::math::{Iso2, Point2, Real, Rng, cross, mix_seed, unit};
use crate::obs::raster::MapRaster;
use crate::road::{LANE_WIDTH, Path, SpeedProfile};
use crate::tasks::{Task, TaskSpec};
use crate::traffic::Npc;
use crate::vehicle::{EgoState, corners, pure_pursuit, speed_control};
use parry2d::shape::Cuboid;

/// Index of the ego's forward path in [`Env::paths`].
pub const FORWARD: usize = 0;
/// Index of the ego's return path.
pub const RETURN: usize = 1;
/// Index of the first traffic path.
pub(crate) const TRAFFIC0: usize = 2;

/// Which route the ego is on and who is expected to drive.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// A forward episode from an initial state towards the goal.
    Forward,
    /// Driving on to the goal after an abort (same route, reset step budget).
    ToGoal,
    /// Returning from the goal to an initial state.
    Return,
}

/// A read-only view of a surrounding vehicle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VehicleView {
    /// Body centre.
    pub centre: Point2,
    /// Heading.
    pub heading: Real,
    /// Speed.
    pub speed: Real,
    /// Index into the task's traffic routes.
    pub route: usize,
    /// Arc length along the route.
    pub s: Real,
}

/// One task's world.
#[derive(Debug)]
pub struct Env {
    pub(crate) spec: TaskSpec,
    pub(crate) cfg: EnvConfig,
    pub(crate) paths: Vec<Path>,
    pub(crate) conflicts: ConflictTable,
    pub(crate) raster: MapRaster,
    pub(crate) ego: EgoState,
    pub(crate) ego_path: usize,
    pub(crate) ego_s: Real,
    pub(crate) goal_s: Real,
    pub(crate) return_base: Real,
    pub(crate) return_target: usize,
    pub(crate) npcs: Vec<Npc>,
    pub(crate) episode_npcs: usize,
    pub(crate) rng: Rng,
    pub(crate) initial_state: usize,
    pub(crate) informative: bool,
    pub(crate) phase: Phase,
    pub(crate) steps_in_phase: u32,
    pub(crate) step_count: u64,
    pub(crate) npc_half: nalgebra::Vector2<Real>,
    /// Arc length up to which the rule-based agent has committed to a conflict cluster.
    pub(crate) agent_commit: Real,
    /// Static conflict clusters of the forward and return routes.
    pub(crate) ego_clusters: [Vec<(Real, Real)>; 2],
    /// Per path: its crossing/oncoming zones against every other path, merged into the
    /// stretches a surrounding vehicle must clear in one go (the "box" of a junction).
    pub(crate) npc_boxes: Vec<Vec<(Real, Real)>>,
}

impl Env {
    /// Builds the task's world. All static precomputation (paths, conflict zones, the map
    /// raster) happens here, so steps allocate nothing.
    pub fn new(task: Task, cfg: EnvConfig) -> Env {
        let spec = TaskSpec::build(task);
        let prof = SpeedProfile {
            v_limit: spec.v_limit,
            a_lat: 2.5,
            decel: 2.5,
        };
        let m = &spec.map;
        let fwd_last = *spec.ego_forward.last().unwrap_or(&0);
        let forward = m.route_path(&spec.ego_forward, 0.0, m.lanes[fwd_last].length, prof);
        let ret_last = *spec.ego_return.last().unwrap_or(&0);
        let first_ret = spec.ego_return[0];
        let ret = m.route_path(
            &spec.ego_return,
            spec.goal_s_on_lane.min(m.lanes[first_ret].length),
            m.lanes[ret_last].length,
            prof,
        );
        let before_goal: Real = spec.ego_forward[..spec.ego_forward.len() - 1]
            .iter()
            .map(|&l| m.lanes[l].length)
            .sum();
        let goal_s = before_goal + spec.goal_s_on_lane;
        // Arc length on the return path where the approach lane begins.
        let return_base = spec.ego_return[..spec.ego_return.len() - 1]
            .iter()
            .map(|&l| m.lanes[l].length)
            .sum::<Real>()
            - spec.goal_s_on_lane;
        let mut paths = vec![forward, ret];
        for r in &spec.traffic_routes {
            let last = *r.last().unwrap_or(&0);
            paths.push(m.route_path(r, 0.0, m.lanes[last].length, prof));
        }
        let conflicts = ConflictTable::new(&paths.iter().collect::<Vec<_>>());
        let n_paths = paths.len();
        let ego_clusters = [FORWARD, RETURN]
            .map(|e| static_clusters(&conflicts, e, TRAFFIC0..n_paths, cfg.car.length));
        let npc_boxes = (0..n_paths)
            .map(|p| crossing_boxes(&conflicts, p, cfg.car.length))
            .collect();
        let raster = MapRaster::new(&spec.map, 0.25);
        let max_npcs = spec
            .initial_states
            .iter()
            .map(|s| scaled(s.npc_count, cfg.traffic_scale))
            .max()
            .unwrap_or(0);
        let npc_half = cfg.car.half_extents();
        let mut env = Env {
            spec,
            cfg,
            paths,
            conflicts,
            raster,
            ego: EgoState::default(),
            ego_path: FORWARD,
            ego_s: 0.0,
            goal_s,
            return_base,
            return_target: 0,
            npcs: vec![Npc::default(); max_npcs],
            episode_npcs: 0,
            rng: Rng::new(0),
            initial_state: 0,
            informative: true,
            phase: Phase::Forward,
            steps_in_phase: 0,
            step_count: 0,
            npc_half,
            agent_commit: Real::NEG_INFINITY,
            ego_clusters,
            npc_boxes,
        };
        // A valid state from the start; index 0 always exists.
        let _ = env.reset(0, 0);
        env
    }

    /// The task.
    pub fn task(&self) -> Task {
        self.spec.task
    }

    /// The static description of the task.
    pub fn spec(&self) -> &TaskSpec {
        &self.spec
    }

    /// The configuration.
    pub fn config(&self) -> &EnvConfig {
        &self.cfg
    }

    /// Step limit of a forward episode: the configured override, else the task's own.
    pub fn step_limit(&self) -> u32 {
        self.cfg
            .max_steps
            .unwrap_or_else(|| self.spec.task.step_limit())
    }

    /// Number of numbered initial states.
    pub fn num_initial_states(&self) -> usize {
        self.spec.initial_states.len()
    }

    /// Whether initial state `i` is marked non-informative in the configuration.
    pub fn is_non_informative(&self, i: usize) -> bool {
        self.cfg.non_informative.contains(&i)
    }

    /// The initial state the current episode started from (or the return is heading to).
    pub fn initial_state(&self) -> usize {
        self.initial_state
    }

    /// Current phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// Steps since the phase began.
    pub fn steps_in_phase(&self) -> u32 {
        self.steps_in_phase
    }

    /// Ego speed (m/s).
    pub fn ego_speed(&self) -> Real {
        self.ego.v
    }

    /// Ego body centre and heading.
    pub fn ego_pose(&self) -> (Point2, Real) {
        (self.ego.centre(&self.cfg.car), self.ego.heading)
    }

    /// Ego arc length on its current route, and that route's length.
    pub fn ego_progress(&self) -> (Real, Real) {
        (self.ego_s, self.paths[self.ego_path].length())
    }

    /// Signed arc length from the ego to where it must stop on its current route (the goal,
    /// or the initial state a return drive heads for); negative once past it.
    pub fn distance_to_target(&self) -> Real {
        self.target_s() - self.ego_s
    }

    /// The surrounding vehicles on the road now.
    pub fn traffic(&self) -> impl Iterator<Item = VehicleView> + '_ {
        self.npcs.iter().filter(|n| n.active).map(|n| VehicleView {
            centre: self.npc_centre(n),
            heading: self.npc_heading(n),
            speed: n.v,
            route: n.path - TRAFFIC0,
            s: n.s,
        })
    }

    /// Removes every surrounding vehicle and stops respawning (for constructed scenarios).
    pub fn clear_traffic(&mut self) {
        for n in self.npcs.iter_mut() {
            *n = Npc::default();
        }
        self.episode_npcs = 0;
    }

    /// Puts a surrounding vehicle on traffic route `route` at arc length `s` with speed `v`
    /// (for constructed scenarios). Fails when every vehicle slot is taken.
    pub fn place_traffic(&mut self, route: usize, s: Real, v: Real) -> Result<(), SimError> {
        let count = self.paths.len() - TRAFFIC0;
        if route >= count {
            return Err(SimError::RouteOutOfRange {
                index: route,
                count,
            });
        }
        if self.npcs.iter().all(|n| n.active) {
            self.npcs.push(Npc::default());
        }
        if let Some(slot) = self.npcs.iter_mut().find(|n| !n.active) {
            *slot = Npc {
                active: true,
                path: TRAFFIC0 + route,
                s,
                v,
                a: 0.0,
                v0: v.max(1.0),
                respawn_in: u32::MAX,
            };
        }
        Ok(())
    }

    /// The sampled paths: 0 forward, 1 return, then one per traffic route.
    pub fn paths(&self) -> &[Path] {
        &self.paths
    }

    fn check_index(&self, i: usize) -> Result<(), SimError> {
        let count = self.num_initial_states();
        if i >= count {
            return Err(SimError::InitialStateOutOfRange { index: i, count });
        }
        Ok(())
    }

    fn initial_pose(&self, i: usize) -> (Point2, Real) {
        let s = self.spec.initial_states[i].s;
        (
            self.paths[FORWARD].point_at(s),
            self.paths[FORWARD].heading_at(s),
        )
    }

    /// Teleports the ego to initial state `i` at rest and spawns the state's traffic
    /// scenario from `seed`. In training this is a manual reset.
    pub fn reset(&mut self, i: usize, seed: u64) -> Result<(), SimError> {
        self.check_index(i)?;
        let (p, h) = self.initial_pose(i);
        self.ego = EgoState::at_centre(p, h, &self.cfg.car);
        self.start_forward(i, seed);
        Ok(())
    }

    /// Starts a forward episode from initial state `i` where the ego already stands (after
    /// a return drive; no teleport). Respawns the scenario's traffic from `seed`.
    pub fn begin_episode(&mut self, i: usize, seed: u64) -> Result<(), SimError> {
        self.check_index(i)?;
        let (p, _) = self.initial_pose(i);
        let distance = (self.ego.centre(&self.cfg.car) - p).norm();
        if distance > 3.0 {
            return Err(SimError::NotAtInitialState { index: i, distance });
        }
        self.start_forward(i, seed);
        Ok(())
    }

    fn start_forward(&mut self, i: usize, seed: u64) {
        let st = self.spec.initial_states[i];
        self.initial_state = i;
        self.informative = !self.is_non_informative(i);
        self.ego_path = FORWARD;
        self.ego_s = self.paths[FORWARD]
            .project(self.ego.centre(&self.cfg.car), st.s, 4.0)
            .0;
        self.phase = Phase::Forward;
        self.steps_in_phase = 0;
        self.agent_commit = Real::NEG_INFINITY;
        self.rng = Rng::new(mix_seed(&[seed, st.traffic_seed, self.spec.task as u64]));
        self.episode_npcs = if self.informative {
            scaled(st.npc_count, self.cfg.traffic_scale)
        } else {
            0
        };
        self.spawn_scenario();
    }

    /// After an abort: the same route on to the goal, with the reset step budget.
    pub fn continue_to_goal(&mut self) {
        self.phase = Phase::ToGoal;
        self.steps_in_phase = 0;
    }

    /// Switches the ego onto the return route towards initial state `i` (it should be at
    /// the goal). Traffic keeps running.
    pub fn begin_return(&mut self, i: usize) -> Result<(), SimError> {
        self.check_index(i)?;
        self.return_target = i;
        self.initial_state = i;
        self.ego_path = RETURN;
        self.ego_s = self.paths[RETURN]
            .project(self.ego.centre(&self.cfg.car), 0.0, 8.0)
            .0;
        self.phase = Phase::Return;
        self.steps_in_phase = 0;
        self.agent_commit = Real::NEG_INFINITY;
        Ok(())
    }

    /// Arc length on the current route where the ego must stop (goal or initial state).
    pub(crate) fn target_s(&self) -> Real {
        match self.phase {
            Phase::Return => self.return_base + self.spec.initial_states[self.return_target].s,
            _ => self.goal_s,
        }
    }

    fn spawn_scenario(&mut self) {
        for n in self.npcs.iter_mut() {
            *n = Npc::default();
        }
        let routes = self.paths.len() - TRAFFIC0;
        for k in 0..self.episode_npcs {
            for _attempt in 0..12 {
                let path = TRAFFIC0 + self.rng.below(routes);
                let entry =
                    self.spec.map.lanes[self.spec.traffic_routes[path - TRAFFIC0][0]].length;
                let s = self.rng.range(0.0, entry + 4.0);
                let p = self.paths[path].point_at(s);
                if self.clear_of_vehicles(p, 14.0) {
                    let v0 = self.rng.range(7.0, 10.0);
                    let v = v0 * self.rng.range(0.6, 1.0);
                    self.npcs[k] = Npc {
                        active: true,
                        path,
                        s,
                        v,
                        a: 0.0,
                        v0,
                        respawn_in: 0,
                    };
                    break;
                }
            }
            if !self.npcs[k].active {
                let (lo, hi) = self.spec.respawn_delay;
                self.npcs[k].respawn_in = lo + self.rng.below((hi - lo + 1) as usize) as u32;
            }
        }
    }

    fn clear_of_vehicles(&self, p: Point2, radius: Real) -> bool {
        let r2 = radius * radius;
        if (self.ego.centre(&self.cfg.car) - p).norm_squared() < r2 {
            return false;
        }
        self.npcs
            .iter()
            .filter(|n| n.active)
            .all(|n| (self.npc_centre(n) - p).norm_squared() >= r2)
    }

    #[inline]
    pub(crate) fn npc_centre(&self, n: &Npc) -> Point2 {
        self.paths[n.path].point_at(n.s)
    }

    #[inline]
    pub(crate) fn npc_heading(&self, n: &Npc) -> Real {
        self.paths[n.path].heading_at(n.s)
    }

    /// Target speed of a high-level action at the ego's position.
    pub(crate) fn action_speed(&self, action: Action) -> Real {
        let path = &self.paths[self.ego_path];
        let v_curve = path.vmax_at(self.ego_s + self.ego.v * 1.0);
        match action {
            Action::Go => self.cfg.v_go.min(v_curve),
            Action::Crawl => self.cfg.v_crawl.min(v_curve),
            Action::Stop => 0.0,
        }
    }

    /// Advances the world by one step with the ego commanded by `action`.
    pub fn step(&mut self, action: Action) -> StepResult {
        let dt = self.cfg.dt;
        // Ego: low-level controllers track the route at the action's target speed.
        let v_target = self.action_speed(action);
        let accel = speed_control(self.ego.v, v_target);
        let steer = pure_pursuit(
            &self.ego,
            &self.cfg.car,
            &self.paths[self.ego_path],
            self.ego_s,
        );
        self.ego.integrate(&self.cfg.car, accel, steer, dt);
        let c = self.ego.centre(&self.cfg.car);
        self.ego_s = self.paths[self.ego_path].project(c, self.ego_s, 6.0).0;
        // Traffic: accelerations from the current state (Jacobi), then integrate.
        for i in 0..self.npcs.len() {
            if self.npcs[i].active {
                self.npcs[i].a = self.npc_accel(i);
            }
        }
        for i in 0..self.npcs.len() {
            let n = &mut self.npcs[i];
            if n.active {
                let v_new = (n.v + n.a * dt).max(0.0);
                n.s += 0.5 * (n.v + v_new) * dt;
                n.v = v_new;
                if n.s >= self.paths[n.path].length() {
                    n.active = false;
                    let (lo, hi) = self.spec.respawn_delay;
                    n.respawn_in = lo + self.rng.below((hi - lo + 1) as usize) as u32;
                }
            } else if i < self.episode_npcs {
                if n.respawn_in > 0 {
                    n.respawn_in -= 1;
                } else {
                    self.try_respawn(i);
                }
            }
        }
        self.step_count += 1;
        self.steps_in_phase += 1;
        let events = self.detect_events();
        self.finish_step(events)
    }

    fn try_respawn(&mut self, i: usize) {
        let routes = self.paths.len() - TRAFFIC0;
        let path = TRAFFIC0 + self.rng.below(routes);
        let p = self.paths[path].point_at(0.0);
        if self.clear_of_vehicles(p, 20.0) {
            let v0 = self.rng.range(7.0, 10.0);
            self.npcs[i] = Npc {
                active: true,
                path,
                s: 0.0,
                v: v0 * 0.8,
                a: 0.0,
                v0,
                respawn_in: 0,
            };
        } else {
            self.npcs[i].respawn_in = 5;
        }
    }

    /// IDM acceleration of surrounding vehicle `i` against everything in its path.
    fn npc_accel(&self, i: usize) -> Real {
        let me = self.npcs[i];
        let len = self.cfg.car.length;
        let path = &self.paths[me.path];
        let v_des = me.v0.min(path.vmax_at(me.s + me.v));
        let mut gap = Real::INFINITY;
        let mut dv = 0.0;
        let boxes = &self.npc_boxes[me.path];
        let front = me.s + len / 2.0;
        let mut consider = |pj: usize, sj: Real, vj: Real, ego: bool| {
            for c in self.conflicts.get(me.path, pj) {
                match c.kind {
                    ConflictKind::Follow => {
                        if let Some(m) = leader_position(c, sj, me.s, len) {
                            let g = m - me.s - len;
                            if g < gap {
                                gap = g;
                                dv = me.v - vj;
                            }
                        }
                    }
                    ConflictKind::Cross | ConflictKind::Opposite => {
                        if !occupies(c, sj, len) {
                            continue;
                        }
                        if let Some(stop_at) = stop_for(boxes, c, front, ego) {
                            let g = stop_at - front - 1.0;
                            if g < gap {
                                gap = g;
                                dv = me.v;
                            }
                        }
                    }
                }
            }
        };
        for (j, o) in self.npcs.iter().enumerate() {
            if j != i && o.active {
                consider(o.path, o.s, o.v, false);
            }
        }
        consider(self.ego_path, self.ego_s, self.ego.v, true);
        self.cfg.idm.accel(me.v, v_des, gap, dv)
    }

    /// The surrounding vehicles that cannot move on before the ego does: those waiting for
    /// a zone the ego occupies (as [`Env::npc_accel`] has them stop), and those waiting for
    /// a held vehicle — queued behind one (the nearest leader is held) or at the box of a
    /// zone one occupies.
    pub(crate) fn npcs_held_by_ego(&self) -> Held {
        let n = self.npcs.len().min(128);
        let mut held = Held {
            mask: 0,
            release_s: Real::INFINITY,
        };
        for (i, me) in self.npcs[..n].iter().enumerate() {
            if let Some(b1) = self.npc_waits_for_ego(me) {
                held.mask |= 1 << i;
                held.release_s = held.release_s.min(b1);
            }
        }
        if held.mask == 0 {
            return held;
        }
        // Each pass adds the vehicles waiting for one held so far.
        loop {
            let before = held.mask;
            for (i, me) in self.npcs[..n].iter().enumerate() {
                if held.contains(i) {
                    continue;
                }
                let behind_held = self.npc_leader(i).is_some_and(|l| held.contains(l));
                let at_held = self.npcs[..n].iter().enumerate().any(|(k, o)| {
                    held.contains(k) && self.waits_for(me, o.path, o.s, false).is_some()
                });
                if me.active && (behind_held || at_held) {
                    held.mask |= 1 << i;
                }
            }
            if held.mask == before {
                return held;
            }
        }
    }

    /// For a surrounding vehicle that waits for a zone the ego occupies: the earliest end
    /// on the ego's route of such a zone.
    pub(crate) fn npc_waits_for_ego(&self, me: &Npc) -> Option<Real> {
        self.waits_for(me, self.ego_path, self.ego_s, true)
    }

    /// Whether surrounding vehicle `me` stops, and can still stop, for a crossing or
    /// oncoming zone occupied by a vehicle at `sj` on path `pj` (`ego`: that vehicle is the
    /// ego) — the rule of [`Env::npc_accel`]: the earliest end on `pj` of such a zone.
    fn waits_for(&self, me: &Npc, pj: usize, sj: Real, ego: bool) -> Option<Real> {
        if !me.active {
            return None;
        }
        let len = self.cfg.car.length;
        let front = me.s + len / 2.0;
        let braking = me.v * me.v / (2.0 * 6.0) + me.v * self.cfg.dt;
        self.conflicts
            .get(me.path, pj)
            .iter()
            .filter(|c| {
                c.kind != ConflictKind::Follow
                    && occupies(c, sj, len)
                    && stop_for(&self.npc_boxes[me.path], c, front, ego)
                        .is_some_and(|stop_at| me.v < 0.1 || stop_at - front - 1.0 > braking)
            })
            .map(|c| c.b1)
            .min_by(Real::total_cmp)
    }

    /// The nearest surrounding vehicle ahead of vehicle `i` on a shared stretch (the leader
    /// its IDM follows).
    fn npc_leader(&self, i: usize) -> Option<usize> {
        let me = &self.npcs[i];
        let len = self.cfg.car.length;
        let mut best: Option<(usize, Real)> = None;
        for (j, o) in self.npcs.iter().enumerate() {
            if j == i || !o.active {
                continue;
            }
            for c in self.conflicts.get(me.path, o.path) {
                if c.kind != ConflictKind::Follow {
                    continue;
                }
                if let Some(m) = leader_position(c, o.s, me.s, len)
                    && best.is_none_or(|(_, b)| m < b)
                {
                    best = Some((j, m));
                }
            }
        }
        best.map(|(j, _)| j)
    }

    fn detect_events(&self) -> Events {
        let mut ev = Events::empty();
        let car = &self.cfg.car;
        let ego_iso = self.ego.iso(car);
        let ego_shape = Cuboid::new(car.half_extents());
        let reach = car.half_extents().norm() * 2.0 + self.cfg.safe_distance;
        let mut check = |iso: Iso2, half: nalgebra::Vector2<Real>| {
            let d2 = (iso.translation.vector - ego_iso.translation.vector).norm_squared();
            if d2 > reach * reach {
                return;
            }
            let other = Cuboid::new(half);
            if parry2d::query::intersection_test(&ego_iso, &ego_shape, &iso, &other)
                .unwrap_or(false)
            {
                ev.insert(Events::COLLISION);
            } else if parry2d::query::distance(&ego_iso, &ego_shape, &iso, &other)
                .unwrap_or(Real::INFINITY)
                < self.cfg.safe_distance
            {
                ev.insert(Events::UNSAFE_DISTANCE);
            }
        };
        for n in self.npcs.iter().filter(|n| n.active) {
            let c = self.npc_centre(n);
            check(Iso2::new(c.coords, self.npc_heading(n)), self.npc_half);
        }
        for o in &self.spec.map.obstacles {
            check(Iso2::new(o.centre.coords, o.heading), o.half);
        }
        if self.over_centre_line() {
            ev.insert(Events::CENTRE_LINE);
        }
        let target = self.target_s();
        match self.phase {
            Phase::Forward | Phase::ToGoal => {
                if self.ego_s >= target {
                    ev.insert(Events::GOAL);
                }
            }
            Phase::Return => {
                if self.ego_s >= target - 1.5 && self.ego.v < 0.3 {
                    ev.insert(Events::ARRIVED);
                }
            }
        }
        let budget = if self.phase == Phase::Forward {
            self.step_limit()
        } else {
            self.cfg.reset_max_steps
        };
        if self.steps_in_phase >= budget {
            ev.insert(Events::TIMEOUT);
        }
        ev
    }

    /// Whether any corner of the ego is over a centre line on the side of oncoming traffic.
    pub(crate) fn over_centre_line(&self) -> bool {
        let car = &self.cfg.car;
        let cs = corners(self.ego.centre(car), self.ego.heading, car.half_extents());
        let fwd = unit(self.ego.heading);
        self.spec.map.centre_lines.iter().any(|cl| {
            let d = cl.b - cl.a;
            let len = d.norm();
            let dir = d / len.max(1e-6);
            let oncoming_left = fwd.dot(&dir) > 0.0;
            cs.iter().any(|p| {
                let o = p - cl.a;
                let t = o.dot(&dir);
                let lat = cross(dir, o);
                t > 0.5 && t < len - 0.5 && lat.abs() < LANE_WIDTH && (lat > 0.0) == oncoming_left
            })
        })
    }

    fn finish_step(&self, ev: Events) -> StepResult {
        let r = &self.cfg.reward;
        let collided = ev.contains(Events::COLLISION);
        // Eq. (4)'s λc·1c with separate weights for touching and for a close pass.
        let c = if collided {
            r.collision
        } else if ev.contains(Events::UNSAFE_DISTANCE) {
            r.unsafe_distance
        } else {
            0.0
        };
        let terminal_ok = match self.phase {
            Phase::Return => ev.contains(Events::ARRIVED),
            _ => ev.contains(Events::GOAL),
        };
        let done = collided || terminal_ok;
        let survive = if done { 0.0 } else { 1.0 };
        let reward = if self.spec.task.is_detour() {
            let g = if ev.contains(Events::GOAL) { 1.0 } else { 0.0 };
            let p = if ev.contains(Events::CENTRE_LINE) {
                1.0
            } else {
                0.0
            };
            let v = if r.detour_speed {
                r.speed * self.ego.v / self.spec.v_limit
            } else {
                0.0
            };
            r.goal * g - r.centre_line * p - c - r.survive * survive + v
        } else {
            r.speed * self.ego.v / self.spec.v_limit - c - r.survive * survive
        };
        StepResult {
            reward,
            events: ev,
            done,
            truncated: !done && ev.contains(Events::TIMEOUT),
        }
    }

    /// A digest of the whole dynamic state (for determinism checks).
    pub fn state_digest(&self) -> u64 {
        let mut words: Vec<u64> = vec![
            self.ego.rear.x.to_bits() as u64,
            self.ego.rear.y.to_bits() as u64,
            self.ego.heading.to_bits() as u64,
            self.ego.v.to_bits() as u64,
            self.ego.steer.to_bits() as u64,
            self.ego_s.to_bits() as u64,
        ];
        for n in &self.npcs {
            words.extend([
                n.active as u64,
                n.path as u64,
                n.s.to_bits() as u64,
                n.v.to_bits() as u64,
            ]);
        }
        mix_seed(&words)
    }
}

fn scaled(n: usize, scale: Real) -> usize {
    (n as Real * scale).round().max(0.0) as usize
}

/// Surrounding vehicles waiting for the ego ([`Env::npcs_held_by_ego`]).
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

/// Whether a vehicle at `sj` on the zone's other path is inside crossing/oncoming zone `c`.
#[inline]
fn occupies(c: &Conflict, sj: Real, len: Real) -> bool {
    sj + len / 2.0 > c.b0 && sj - len / 2.0 < c.b1
}

/// Where a surrounding vehicle with its nose at `front` stops for occupied zone `c`, or
/// `None` if it drives on. Keep the box clear: before a junction's box (see
/// [`Env::npc_boxes`]) it stops short of the box while anything occupies a zone in it;
/// inside the box it yields only to the ego (`ego`), so vehicles that entered a clear box
/// never wait for each other in it and traffic cannot lock itself up in a cycle.
#[inline]
fn stop_for(boxes: &[(Real, Real)], c: &Conflict, front: Real, ego: bool) -> Option<Real> {
    if front >= c.a0 + 0.5 {
        return None;
    }
    let start = boxes
        .iter()
        .find(|b| c.a0 >= b.0 - 0.01 && c.a0 <= b.1 + 0.01)
        .map_or(c.a0, |b| b.0);
    if front < start + 0.5 {
        Some(start)
    } else {
        ego.then_some(c.a0)
    }
}

/// For a `Follow` zone `c` between a vehicle at `s` and another at `sj` on the zone's other
/// path: the other's arc length mapped onto the first path, if it is a leader — its nose
/// inside the shared stretch (the rule by which the rule-based agent considers itself
/// committed) and ahead.
#[inline]
fn leader_position(c: &Conflict, sj: Real, s: Real, len: Real) -> Option<Real> {
    if sj + len / 2.0 > c.b0 + 0.5 && sj - len / 2.0 <= c.b1 {
        let m = c.map_b_to_a(sj);
        (m > s + 0.01).then_some(m)
    } else {
        None
    }
}
