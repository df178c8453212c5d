//! A single-lane, counter-clockwise roundabout with four two-way arms.

use super::intersection::add_arm;
use super::{Task, TaskSpec, junction_task};
use crate::math::{Point2, Real, deg, pt, unit};
use crate::road::{LANE_WIDTH, LaneId, LaneKind, RoadMap, Segment, biarc};

const RING_R: Real = 16.0;
const ARM_R0: Real = RING_R + 11.0;
const SPLIT: Real = 22.0;

fn ring_pose(phi: Real) -> (Point2, Real) {
    (pt(0.0, 0.0) + unit(phi) * RING_R, phi + deg(90.0))
}

pub(crate) fn build() -> TaskSpec {
    let mut map = RoadMap::default();
    let angles = [270.0, 0.0, 90.0, 180.0];
    let arms: Vec<_> = angles
        .iter()
        .map(|&a| add_arm(&mut map, pt(0.0, 0.0), deg(a), ARM_R0))
        .collect();
    let n = arms.len();
    // Ring pieces: pass_k from exit_k (θk − SPLIT) to entry_k (θk + SPLIT); gap_k from
    // entry_k to exit_{k+1}.
    let mut pass = Vec::with_capacity(n);
    let mut gap = Vec::with_capacity(n);
    for k in 0..n {
        let th = deg(angles[k]);
        let next = deg(angles[(k + 1) % n]);
        let mut span = next - th;
        while span <= 0.0 {
            span += deg(360.0);
        }
        let (p, h) = ring_pose(th - deg(SPLIT));
        pass.push(map.add_lane(
            vec![Segment::arc_from_pose(p, h, RING_R, deg(2.0 * SPLIT))],
            LaneKind::Ring,
        ));
        let (p, h) = ring_pose(th + deg(SPLIT));
        gap.push(map.add_lane(
            vec![Segment::arc_from_pose(
                p,
                h,
                RING_R,
                span - deg(2.0 * SPLIT),
            )],
            LaneKind::Ring,
        ));
    }
    let mut entry: Vec<LaneId> = Vec::with_capacity(n);
    let mut exit: Vec<LaneId> = Vec::with_capacity(n);
    for k in 0..n {
        let th = deg(angles[k]);
        map.connect(pass[k], gap[k]);
        map.connect(gap[k], pass[(k + 1) % n]);
        let (p1, h1) = map.lane_end(arms[k].inbound);
        let (p2, h2) = ring_pose(th + deg(SPLIT));
        let e = map.add_lane(biarc(p1, h1, p2, h2), LaneKind::Connector);
        map.connect(arms[k].inbound, e);
        map.connect(e, gap[k]);
        entry.push(e);
        let (p1, h1) = ring_pose(th - deg(SPLIT));
        let (p2, h2) = map.lane_start(arms[k].outbound);
        let x = map.add_lane(biarc(p1, h1, p2, h2), LaneKind::Connector);
        map.connect(gap[(k + n - 1) % n], x);
        map.connect(x, arms[k].outbound);
        exit.push(x);
    }
    map.paved_discs
        .push((pt(0.0, 0.0), RING_R + LANE_WIDTH / 2.0 + 1.0));
    map.islands
        .push((pt(0.0, 0.0), RING_R - LANE_WIDTH / 2.0 - 0.3));
    let (approach, goal) = (0, 3);
    let ego_forward = map
        .shortest_route(arms[approach].inbound, arms[goal].outbound)
        .unwrap_or_default();
    let ego_return = map
        .shortest_route(arms[goal].outbound, arms[approach].inbound)
        .unwrap_or_default();
    let mut traffic_routes = Vec::new();
    for i in 0..n {
        if i == approach {
            continue;
        }
        for j in 0..n {
            if i == j {
                continue;
            }
            if let Some(r) = map.shortest_route(arms[i].inbound, arms[j].outbound) {
                traffic_routes.push(r);
            }
        }
    }
    junction_task(
        Task::Roundabout,
        map,
        ego_forward,
        ego_return,
        traffic_routes,
        7,
    )
}
