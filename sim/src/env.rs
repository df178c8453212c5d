//! The environment: one task's world (ego, surrounding traffic, static obstacles), stepped
//! at a fixed rate. Reset (a teleport — in training, a manual reset), step with a
//! high-level action, switch the ego between its forward and return routes, and read
//! events, rewards and observations.

use crate::config::EnvConfig;
use crate::conflict::ConflictTable;
use crate::error::SimError;
use crate::events::{Action, Command, Events, StepResult};
use crate::math::{Iso2, Point2, Real, Rng, cross, mix_seed, unit};
use crate::reward;
use crate::road::raster::MapRaster;
use crate::road::{LANE_WIDTH, Path, SpeedProfile};
use crate::tasks::{Task, TaskSpec};
use crate::traffic::rules::crossing_boxes;
use crate::traffic::{EgoSeen, Held, Npc, Road, TRAFFIC0, Traffic};
use crate::vehicle::{EgoState, Gear, corners, pure_pursuit, reverse_pursuit, speed_control};
use parry2d::shape::Cuboid;

/// Speed at which the ego backs up ([`Command::BackUp`], m/s).
pub const BACK_UP_SPEED: Real = 1.0;

/// Index of the ego's forward path in [`Env::paths`].
pub const FORWARD: usize = 0;
/// Index of the ego's return path.
pub const RETURN: usize = 1;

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
#[derive(Clone, Debug)]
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
    /// The surrounding vehicles and their drivers.
    pub(crate) traffic: Traffic,
    pub(crate) initial_state: usize,
    pub(crate) informative: bool,
    pub(crate) phase: Phase,
    pub(crate) steps_in_phase: u32,
    pub(crate) step_count: u64,
    /// Phases begun so far (forward episodes and return drives): a `RuleBasedAgent`
    /// forgets its commitments when this changes.
    pub(crate) phases_begun: u64,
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
        let boxes = (0..n_paths)
            .map(|p| crossing_boxes(&conflicts, p, cfg.car.length))
            .collect();
        let raster = MapRaster::new(&spec.map, 0.25);
        let mut traffic = Traffic::new(boxes, 0, cfg.traffic, cfg.car.half_extents());
        let max_npcs = spec
            .initial_states
            .iter()
            .map(|s| traffic.scaled(s.npc_count))
            .max()
            .unwrap_or(0);
        traffic.npcs.resize(max_npcs, Npc::default());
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
            traffic,
            initial_state: 0,
            informative: true,
            phase: Phase::Forward,
            steps_in_phase: 0,
            step_count: 0,
            phases_begun: 0,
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

    /// Ego speed along its heading (m/s; negative while the rule-based agent backs up).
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
        self.traffic
            .npcs
            .iter()
            .filter(|n| n.active)
            .map(|n| VehicleView {
                centre: self.npc_centre(n),
                heading: self.npc_heading(n),
                speed: n.v,
                route: n.path - TRAFFIC0,
                s: n.s,
            })
    }

    /// Removes every surrounding vehicle and stops respawning (for constructed scenarios).
    pub fn clear_traffic(&mut self) {
        self.traffic.clear();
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
        self.traffic.place(TRAFFIC0 + route, s, v, self.cfg.dt);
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
        self.phases_begun += 1;
        let rng = Rng::new(mix_seed(&[seed, st.traffic_seed, self.spec.task as u64]));
        let count = if self.informative {
            self.traffic.scaled(st.npc_count)
        } else {
            0
        };
        let ego = self.ego.centre(&self.cfg.car);
        let seen = self.ego_seen();
        self.traffic.seen.reset(seen);
        let road = road(&self.paths, &self.conflicts, &self.spec, &self.cfg);
        self.traffic.spawn_scenario(&road, count, rng, ego);
    }

    /// The ego as surrounding drivers see it now.
    fn ego_seen(&self) -> EgoSeen {
        EgoSeen {
            path: self.ego_path,
            s: self.ego_s,
            v: self.ego.v,
        }
    }

    /// The static road, for the traffic's rules.
    pub(crate) fn road(&self) -> Road<'_> {
        road(&self.paths, &self.conflicts, &self.spec, &self.cfg)
    }

    /// The surrounding vehicles that cannot move on before the ego does.
    pub(crate) fn held_by_ego(&self) -> Held {
        self.traffic.held_by_ego(&self.road())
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
        self.phases_begun += 1;
        Ok(())
    }

    /// Arc length on the current route where the ego must stop (goal or initial state).
    pub(crate) fn target_s(&self) -> Real {
        match self.phase {
            Phase::Return => self.return_base + self.spec.initial_states[self.return_target].s,
            _ => self.goal_s,
        }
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

    /// Advances the world by one step with the ego commanded by `command` (an [`Action`],
    /// or the rule-based agent's [`Command::BackUp`]).
    pub fn step(&mut self, command: impl Into<Command>) -> StepResult {
        let dt = self.cfg.dt;
        // Ego: low-level controllers track the route at the command's target speed.
        let path = &self.paths[self.ego_path];
        let (v_target, steer, gear) = match command.into() {
            Command::Act(action) => (
                self.action_speed(action),
                pure_pursuit(&self.ego, &self.cfg.car, path, self.ego_s),
                Gear::Forward,
            ),
            Command::BackUp => (
                -BACK_UP_SPEED,
                reverse_pursuit(&self.ego, &self.cfg.car, path, self.ego_s),
                Gear::Reverse,
            ),
        };
        let accel = speed_control(self.ego.v, v_target);
        self.ego.integrate(&self.cfg.car, accel, steer, dt, gear);
        let c = self.ego.centre(&self.cfg.car);
        self.ego_s = self.paths[self.ego_path].project(c, self.ego_s, 6.0).0;
        // Traffic sees the ego (with its drivers' reaction times) and moves.
        let seen = self.ego_seen();
        let road = road(&self.paths, &self.conflicts, &self.spec, &self.cfg);
        self.traffic.step(&road, seen, c);
        self.step_count += 1;
        self.steps_in_phase += 1;
        let events = self.detect_events();
        self.finish_step(events)
    }

    /// The pose and half extents of every surrounding vehicle on the road, then every
    /// obstacle.
    fn others(&self) -> impl Iterator<Item = (Iso2, nalgebra::Vector2<Real>)> + '_ {
        let npcs = self.traffic.npcs.iter().filter(|n| n.active).map(|n| {
            let c = self.npc_centre(n);
            (Iso2::new(c.coords, self.npc_heading(n)), self.traffic.half)
        });
        let obstacles = self
            .spec
            .map
            .obstacles
            .iter()
            .map(|o| (Iso2::new(o.centre.coords, o.heading), o.half));
        npcs.chain(obstacles)
    }

    /// Where the ego was hit, if it overlaps a vehicle or an obstacle now: the bearing of
    /// the first one's centre from the ego's heading, in radians (0 dead ahead, ±π behind,
    /// positive to the left). For telling rear-end crashes from the others.
    pub fn collision_bearing(&self) -> Option<Real> {
        let car = &self.cfg.car;
        let ego_iso = self.ego.iso(car);
        let ego_shape = Cuboid::new(car.half_extents());
        self.others().find_map(|(iso, half)| {
            parry2d::query::intersection_test(&ego_iso, &ego_shape, &iso, &Cuboid::new(half))
                .unwrap_or(false)
                .then(|| {
                    let d = iso.translation.vector - ego_iso.translation.vector;
                    let b = d.y.atan2(d.x) - self.ego.heading;
                    b.sin().atan2(b.cos())
                })
        })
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
        for (iso, half) in self.others() {
            check(iso, half);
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
        let collided = ev.contains(Events::COLLISION);
        let terminal_ok = match self.phase {
            Phase::Return => ev.contains(Events::ARRIVED),
            _ => ev.contains(Events::GOAL),
        };
        let done = collided || terminal_ok;
        let speed = self.ego.v / self.spec.v_limit;
        let reward = if self.spec.task.is_detour() {
            reward::detour(&self.cfg.reward, ev, done, speed)
        } else {
            reward::intersection(&self.cfg.reward, ev, done, speed)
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
        for n in &self.traffic.npcs {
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

/// The static road of an environment, for the traffic's rules.
fn road<'a>(
    paths: &'a [Path],
    conflicts: &'a ConflictTable,
    spec: &'a TaskSpec,
    cfg: &EnvConfig,
) -> Road<'a> {
    Road {
        paths,
        conflicts,
        spec,
        len: cfg.car.length,
        width: cfg.car.width,
        dt: cfg.dt,
    }
}
