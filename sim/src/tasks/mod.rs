//! The five tasks of the paper, each a closed road network with numbered initial states,
//! one goal, the ego's forward and return routes, and the routes surrounding traffic uses.
//! The list of tasks itself (names, step limits) is `av_task`'s, shared with the records.

mod detour;
mod intersection;
mod roundabout;

use crate::math::Real;
use crate::road::{LaneId, RoadMap};
pub use av_task::{Task, UnknownTask};

/// A numbered initial state: the ego's place on the approach plus a traffic scenario.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InitialState {
    /// Arc length of the ego on the forward route.
    pub s: Real,
    /// Surrounding vehicles spawned by the scenario.
    pub npc_count: usize,
    /// Seed word of the scenario's traffic (mixed with the episode seed).
    pub traffic_seed: u64,
}

/// Everything static about a task.
#[derive(Clone, Debug)]
pub struct TaskSpec {
    /// Which task.
    pub task: Task,
    /// The road network.
    pub map: RoadMap,
    /// Lanes of the ego's forward route (approach lane first, goal lane last).
    pub ego_forward: Vec<LaneId>,
    /// Arc length of the goal on the last lane of `ego_forward`.
    pub goal_s_on_lane: Real,
    /// Lanes of the return route, from the goal lane back to the approach lane.
    pub ego_return: Vec<LaneId>,
    /// The initial states.
    pub initial_states: Vec<InitialState>,
    /// Routes of surrounding traffic (each from a spawn lane to an exit lane).
    pub traffic_routes: Vec<Vec<LaneId>>,
    /// Speed limit of the map (m/s).
    pub v_limit: Real,
    /// Range of steps a traffic slot waits before a vehicle respawns at a route start.
    pub respawn_delay: (u32, u32),
}

impl TaskSpec {
    /// Builds the task's network and scenarios.
    pub fn build(task: Task) -> TaskSpec {
        match task {
            Task::Detour => detour::build(),
            Task::ThreeWay => intersection::build(task, &[270.0, 0.0, 180.0], 0, 2, 10.0, 5),
            Task::FourWay => intersection::build(task, &[270.0, 0.0, 90.0, 180.0], 0, 2, 10.0, 6),
            Task::FiveWay => {
                intersection::build(task, &[270.0, 342.0, 54.0, 126.0, 198.0], 0, 3, 13.0, 6)
            }
            Task::Roundabout => roundabout::build(),
        }
    }
}

/// A junction task (intersection or roundabout): approach arms of `ARM_LEN`, goal 25 m
/// down the exit lane, 8 initial states on the approach, traffic gaps of 1–7 s.
pub(crate) fn junction_task(
    task: Task,
    map: RoadMap,
    ego_forward: Vec<LaneId>,
    ego_return: Vec<LaneId>,
    traffic_routes: Vec<Vec<LaneId>>,
    base_npcs: usize,
) -> TaskSpec {
    TaskSpec {
        task,
        map,
        ego_forward,
        goal_s_on_lane: 25.0,
        ego_return,
        initial_states: approach_initial_states(intersection::ARM_LEN, base_npcs),
        traffic_routes,
        v_limit: 10.0,
        respawn_delay: (10, 70),
    }
}

/// Eight initial states on the approach lane (`approach_len` long, junction at its end):
/// the ego stands `d` metres before the junction, with a scenario whose density varies.
pub(crate) fn approach_initial_states(approach_len: Real, base_npcs: usize) -> Vec<InitialState> {
    let dists = [12.0, 17.0, 22.0, 27.0, 32.0, 37.0, 42.0, 47.0];
    dists
        .iter()
        .enumerate()
        .map(|(i, &d)| InitialState {
            s: approach_len - d,
            npc_count: (base_npcs + i % 3).saturating_sub(1),
            traffic_seed: 0x5eed_0000 + i as u64,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for t in Task::ALL {
            assert_eq!(t.name().parse::<Task>().ok(), Some(t));
        }
        assert!("five_way".parse::<Task>().is_err());
    }

    #[test]
    fn every_task_is_a_closed_network() {
        for t in Task::ALL {
            let spec = TaskSpec::build(t);
            assert!(spec.initial_states.len() >= 8, "{t}");
            let m = &spec.map;
            let approach = spec.ego_forward[0];
            let goal = *spec.ego_forward.last().unwrap_or(&0);
            // Forward and return routes are legal lane sequences.
            for route in [&spec.ego_forward, &spec.ego_return] {
                for w in route.windows(2) {
                    assert!(m.lanes[w[0]].successors.contains(&w[1]), "{t}: {w:?}");
                }
            }
            assert_eq!(spec.ego_return[0], goal);
            assert_eq!(*spec.ego_return.last().unwrap_or(&usize::MAX), approach);
            // From every lane there is a route back to the approach lane (closed network).
            for l in 0..m.lanes.len() {
                assert!(
                    m.shortest_route(l, approach).is_some(),
                    "{t}: lane {l} cannot return"
                );
            }
            for r in &spec.traffic_routes {
                for w in r.windows(2) {
                    assert!(m.lanes[w[0]].successors.contains(&w[1]));
                }
            }
            // Lanes are continuous: each successor starts where its predecessor ends.
            for (i, lane) in m.lanes.iter().enumerate() {
                let (end, h) = m.lane_end(i);
                for &s in &lane.successors {
                    let (start, h2) = m.lane_start(s);
                    assert!(
                        (end - start).norm() < 0.05,
                        "{t}: gap between lanes {i} and {s}"
                    );
                    assert!(
                        crate::math::wrap_angle(h - h2).abs() < 0.05,
                        "{t}: kink between lanes {i} and {s}"
                    );
                }
            }
            // No curve tighter than a car can drive.
            for lane in &m.lanes {
                for seg in &lane.segments {
                    assert!(
                        seg.curvature().abs() < 1.0 / 5.0,
                        "{t}: radius {}",
                        1.0 / seg.curvature().abs()
                    );
                }
            }
        }
    }
}
