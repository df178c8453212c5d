//! Unsignalised N-way intersections: two-way arms around a junction disc, connectors from
//! every inbound lane to every other arm's outbound lane, and a turn-around loop at every
//! arm's end so that the network is closed.

use super::{Task, TaskSpec, junction_task};
use crate::math::{Point2, Real, deg, unit};
use crate::road::{CentreLine, LANE_WIDTH, LaneId, LaneKind, RoadMap, Segment, biarc};

/// Length of every arm (junction edge to loop).
pub(crate) const ARM_LEN: Real = 70.0;
/// Radius of the turn-around loops' big arc.
const LOOP_R: Real = 8.0;

/// Lanes of one two-way arm.
pub(crate) struct Arm {
    pub inbound: LaneId,
    pub outbound: LaneId,
}

/// Adds a two-way arm along `axis` (outward direction), from radius `r0` to `r0 + ARM_LEN`,
/// with its turn-around loop.
pub(crate) fn add_arm(map: &mut RoadMap, centre: Point2, axis: Real, r0: Real) -> Arm {
    let u = unit(axis);
    let off_out = unit(axis - deg(90.0)) * (LANE_WIDTH / 2.0);
    let off_in = -off_out;
    let near = centre + u * r0;
    let far = centre + u * (r0 + ARM_LEN);
    let outbound = map.add_lane(
        vec![Segment::line(near + off_out, far + off_out)],
        LaneKind::Outbound,
    );
    let inbound = map.add_lane(
        vec![Segment::line(far + off_in, near + off_in)],
        LaneKind::Inbound,
    );
    let lp = map.add_lane(turnaround(far + off_out, axis), LaneKind::Loop);
    map.connect(outbound, lp);
    map.connect(lp, inbound);
    map.centre_lines.push(CentreLine { a: near, b: far });
    Arm { inbound, outbound }
}

/// A teardrop loop from a lane end heading `axis` back into the opposite lane (one lane
/// width to the left, heading `axis + π`): right arc, big left arc, right arc.
pub(crate) fn turnaround(start: Point2, axis: Real) -> Vec<Segment> {
    let r1 = LOOP_R;
    let beta = ((LANE_WIDTH / 2.0 + r1) / (r1 + LOOP_R)).acos();
    let a = Segment::arc_from_pose(start, axis, r1, -beta);
    let (p, h) = a.end_pose();
    let b = Segment::arc_from_pose(p, h, LOOP_R, std::f32::consts::PI + 2.0 * beta);
    let (p, h) = b.end_pose();
    let c = Segment::arc_from_pose(p, h, r1, -beta);
    vec![a, b, c]
}

/// Builds an intersection task with arms at `angles` (degrees), the ego approaching on arm
/// `approach` and leaving on arm `goal_arm`.
pub(crate) fn build(
    task: Task,
    angles: &[Real],
    approach: usize,
    goal_arm: usize,
    r_junction: Real,
    base_npcs: usize,
) -> TaskSpec {
    let mut map = RoadMap::default();
    let centre = Point2::origin();
    let arms: Vec<Arm> = angles
        .iter()
        .map(|&a| add_arm(&mut map, centre, deg(a), r_junction))
        .collect();
    let mut connector = vec![vec![usize::MAX; arms.len()]; arms.len()];
    for (i, from) in arms.iter().enumerate() {
        for (j, to) in arms.iter().enumerate() {
            if i == j {
                continue;
            }
            let (p1, h1) = map.lane_end(from.inbound);
            let (p2, h2) = map.lane_start(to.outbound);
            let c = map.add_lane(biarc(p1, h1, p2, h2), LaneKind::Connector);
            map.connect(from.inbound, c);
            map.connect(c, to.outbound);
            connector[i][j] = c;
        }
    }
    map.paved_discs.push((centre, r_junction + 2.5));
    let ego_forward = vec![
        arms[approach].inbound,
        connector[approach][goal_arm],
        arms[goal_arm].outbound,
    ];
    // Every arm ends in a loop, so this route exists (a test checks every task is closed).
    let ego_return = map
        .shortest_route(arms[goal_arm].outbound, arms[approach].inbound)
        .unwrap_or_default();
    let mut traffic_routes = Vec::new();
    for (i, from) in arms.iter().enumerate() {
        if i == approach {
            continue;
        }
        for (j, to) in arms.iter().enumerate() {
            if i != j {
                traffic_routes.push(vec![from.inbound, connector[i][j], to.outbound]);
            }
        }
    }
    junction_task(
        task,
        map,
        ego_forward,
        ego_return,
        traffic_routes,
        base_npcs,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{pt, wrap_angle};

    #[test]
    fn turnaround_lands_on_the_opposite_lane() {
        for axis in [0.0, 1.0, deg(198.0)] {
            let start = pt(5.0, -3.0);
            let segs = turnaround(start, axis);
            let (end, h) = segs[2].end_pose();
            let expected = start + unit(axis + deg(90.0)) * LANE_WIDTH;
            assert!((end - expected).norm() < 1e-3, "{end:?} vs {expected:?}");
            assert!(wrap_angle(h - axis - std::f32::consts::PI).abs() < 1e-3);
        }
    }
}
