//! DETOUR: a straight two-way road whose eastbound lane is blocked by parked vehicles; the
//! ego passes through the oncoming lane (crossing the centre line) against oncoming traffic.

use super::intersection::turnaround;
use super::{InitialState, Task, TaskSpec};
use crate::math::{Real, deg, pt, vec2};
use crate::road::{CentreLine, LANE_WIDTH, LaneKind, Obstacle, RoadMap, Segment, biarc};

const HALF_LEN: Real = 120.0;
const BYPASS_START: Real = -22.0;
const BYPASS_FULL: Real = -8.0;

pub(crate) fn build() -> TaskSpec {
    let mut map = RoadMap::default();
    let y_e = -LANE_WIDTH / 2.0;
    let y_w = LANE_WIDTH / 2.0;
    let e1 = map.add_lane(
        vec![Segment::line(pt(-HALF_LEN, y_e), pt(BYPASS_START, y_e))],
        LaneKind::Inbound,
    );
    let mut bypass = biarc(pt(BYPASS_START, y_e), 0.0, pt(BYPASS_FULL, y_w), 0.0);
    bypass.push(Segment::line(pt(BYPASS_FULL, y_w), pt(-BYPASS_FULL, y_w)));
    bypass.extend(biarc(
        pt(-BYPASS_FULL, y_w),
        0.0,
        pt(-BYPASS_START, y_e),
        0.0,
    ));
    let by = map.add_lane(bypass, LaneKind::Bypass);
    let e2 = map.add_lane(
        vec![Segment::line(pt(-BYPASS_START, y_e), pt(HALF_LEN, y_e))],
        LaneKind::Outbound,
    );
    let w = map.add_lane(
        vec![Segment::line(pt(HALF_LEN, y_w), pt(-HALF_LEN, y_w))],
        LaneKind::Inbound,
    );
    let loop_e = map.add_lane(turnaround(pt(HALF_LEN, y_e), 0.0), LaneKind::Loop);
    let loop_w = map.add_lane(turnaround(pt(-HALF_LEN, y_w), deg(180.0)), LaneKind::Loop);
    map.connect(e1, by);
    map.connect(by, e2);
    map.connect(e2, loop_e);
    map.connect(loop_e, w);
    map.connect(w, loop_w);
    map.connect(loop_w, e1);
    map.centre_lines.push(CentreLine {
        a: pt(-HALF_LEN, 0.0),
        b: pt(HALF_LEN, 0.0),
    });
    for x in [-3.0, 3.0] {
        map.obstacles.push(Obstacle {
            centre: pt(x, y_e),
            heading: 0.0,
            half: vec2(2.3, 0.95),
        });
    }
    let e1_len = map.lanes[e1].length;
    let initial_states = [10.0, 15.0, 20.0, 25.0, 30.0, 35.0, 40.0, 45.0]
        .iter()
        .enumerate()
        .map(|(i, &d)| InitialState {
            s: e1_len - d,
            npc_count: 3 + i % 2,
            traffic_seed: 0xde70_0000 + i as u64,
        })
        .collect();
    TaskSpec {
        task: Task::Detour,
        map,
        ego_forward: vec![e1, by, e2],
        goal_s_on_lane: 20.0,
        ego_return: vec![e2, loop_e, w, loop_w, e1],
        initial_states,
        traffic_routes: vec![vec![w]],
        v_limit: 10.0,
        respawn_delay: (30, 150),
    }
}
