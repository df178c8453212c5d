//! The road network: lanes (centre lines of segments), the lane graph of legal
//! connections, shortest-route planning, and the static features of a map (centre lines
//! that must not be crossed, parked obstacles, junction areas).

use super::path::{Path, SpeedProfile};
use super::segment::Segment;
use crate::math::{Point2, Real, Vec2};
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Index of a lane in [`RoadMap::lanes`].
pub type LaneId = usize;

/// Lane width (metres), the same on every map.
pub const LANE_WIDTH: Real = 3.5;

/// What role a lane plays (used for drawing and for traffic spawning).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LaneKind {
    /// A road lane towards a junction.
    Inbound,
    /// A road lane away from a junction.
    Outbound,
    /// A connector inside a junction.
    Connector,
    /// A turn-around loop at the end of a road (closes the network).
    Loop,
    /// A piece of a roundabout's ring.
    Ring,
    /// A lane that leaves the own lane to pass an obstacle through the oncoming lane.
    Bypass,
}

/// One directed lane.
#[derive(Clone, Debug)]
pub struct Lane {
    /// Centre-line pieces, contiguous.
    pub segments: Vec<Segment>,
    /// Total length.
    pub length: Real,
    /// Lanes a vehicle may continue onto from this lane's end.
    pub successors: Vec<LaneId>,
    /// Role.
    pub kind: LaneKind,
}

/// A parked vehicle or other static obstacle.
#[derive(Clone, Copy, Debug)]
pub struct Obstacle {
    /// Centre.
    pub centre: Point2,
    /// Heading.
    pub heading: Real,
    /// Half length, half width.
    pub half: Vec2,
}

/// A painted centre line between two opposite lanes: crossing it is flagged.
#[derive(Clone, Copy, Debug)]
pub struct CentreLine {
    /// Start point.
    pub a: Point2,
    /// End point.
    pub b: Point2,
}

/// A road network.
#[derive(Clone, Debug, Default)]
pub struct RoadMap {
    /// All lanes.
    pub lanes: Vec<Lane>,
    /// Centre lines.
    pub centre_lines: Vec<CentreLine>,
    /// Static obstacles.
    pub obstacles: Vec<Obstacle>,
    /// Paved discs (junction interiors, roundabout islands excluded), centre and radius.
    pub paved_discs: Vec<(Point2, Real)>,
    /// Unpaved discs drawn over the paving (roundabout central islands).
    pub islands: Vec<(Point2, Real)>,
}

#[derive(PartialEq)]
struct Item(Real, LaneId);
impl Eq for Item {}
impl PartialOrd for Item {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Item {
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0).then_with(|| o.1.cmp(&self.1))
    }
}

impl RoadMap {
    /// Adds a lane and returns its id.
    pub fn add_lane(&mut self, segments: Vec<Segment>, kind: LaneKind) -> LaneId {
        let length = segments.iter().map(Segment::length).sum();
        self.lanes.push(Lane {
            segments,
            length,
            successors: Vec::new(),
            kind,
        });
        self.lanes.len() - 1
    }

    /// Declares that `to` legally follows `from`.
    pub fn connect(&mut self, from: LaneId, to: LaneId) {
        if !self.lanes[from].successors.contains(&to) {
            self.lanes[from].successors.push(to);
        }
    }

    /// Shortest legal lane sequence from lane `from` to lane `to` (both included), by
    /// length; `None` if `to` cannot be reached.
    pub fn shortest_route(&self, from: LaneId, to: LaneId) -> Option<Vec<LaneId>> {
        if from == to {
            return Some(vec![from]);
        }
        let n = self.lanes.len();
        let mut dist = vec![Real::INFINITY; n];
        let mut prev = vec![usize::MAX; n];
        let mut heap = BinaryHeap::new();
        dist[from] = 0.0;
        heap.push(Item(0.0, from));
        while let Some(Item(d, u)) = heap.pop() {
            if u == to {
                break;
            }
            if d > dist[u] {
                continue;
            }
            for &v in &self.lanes[u].successors {
                let nd = d + self.lanes[v].length;
                if nd < dist[v] {
                    dist[v] = nd;
                    prev[v] = u;
                    heap.push(Item(nd, v));
                }
            }
        }
        if prev[to] == usize::MAX {
            return None;
        }
        let mut route = vec![to];
        let mut cur = to;
        while cur != from {
            cur = prev[cur];
            route.push(cur);
        }
        route.reverse();
        Some(route)
    }

    /// The centre-line segments of a lane sequence.
    pub fn route_segments(&self, route: &[LaneId]) -> Vec<Segment> {
        route
            .iter()
            .flat_map(|&l| self.lanes[l].segments.iter().copied())
            .collect()
    }

    /// A sampled path along `route`, from `s0` on its first lane to `s_end_on_last` on its
    /// last lane.
    pub fn route_path(
        &self,
        route: &[LaneId],
        s0: Real,
        s_end_on_last: Real,
        profile: SpeedProfile,
    ) -> Path {
        let segs = self.route_segments(route);
        let before_last: Real = route[..route.len() - 1]
            .iter()
            .map(|&l| self.lanes[l].length)
            .sum();
        Path::from_segments(&segs, s0, before_last + s_end_on_last, profile)
    }

    /// Lane start pose.
    pub fn lane_start(&self, l: LaneId) -> (Point2, Real) {
        self.lanes[l].segments[0].pose_at(0.0)
    }

    /// Lane end pose.
    pub fn lane_end(&self, l: LaneId) -> (Point2, Real) {
        let segs = &self.lanes[l].segments;
        segs[segs.len() - 1].end_pose()
    }

    /// Axis-aligned bounds of every lane sample, grown by `margin`.
    pub fn bounds(&self, margin: Real) -> (Point2, Point2) {
        let mut lo = Point2::new(Real::INFINITY, Real::INFINITY);
        let mut hi = Point2::new(-Real::INFINITY, -Real::INFINITY);
        for lane in &self.lanes {
            for seg in &lane.segments {
                let n = (seg.length() / 1.0).ceil() as usize + 1;
                for i in 0..=n {
                    let (p, _) = seg.pose_at(seg.length() * i as Real / n as Real);
                    lo = Point2::new(lo.x.min(p.x), lo.y.min(p.y));
                    hi = Point2::new(hi.x.max(p.x), hi.y.max(p.y));
                }
            }
        }
        (
            Point2::new(lo.x - margin, lo.y - margin),
            Point2::new(hi.x + margin, hi.y + margin),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::pt;

    #[test]
    fn shortest_route_prefers_the_shorter_branch() {
        let mut m = RoadMap::default();
        let a = m.add_lane(
            vec![Segment::line(pt(0.0, 0.0), pt(10.0, 0.0))],
            LaneKind::Inbound,
        );
        let long = m.add_lane(
            vec![
                Segment::line(pt(10.0, 0.0), pt(10.0, 50.0)),
                Segment::line(pt(10.0, 50.0), pt(20.0, 0.0)),
            ],
            LaneKind::Connector,
        );
        let short = m.add_lane(
            vec![Segment::line(pt(10.0, 0.0), pt(20.0, 0.0))],
            LaneKind::Connector,
        );
        let b = m.add_lane(
            vec![Segment::line(pt(20.0, 0.0), pt(30.0, 0.0))],
            LaneKind::Outbound,
        );
        m.connect(a, long);
        m.connect(a, short);
        m.connect(long, b);
        m.connect(short, b);
        assert_eq!(m.shortest_route(a, b), Some(vec![a, short, b]));
        assert_eq!(m.shortest_route(b, a), None);
        assert_eq!(m.shortest_route(a, a), Some(vec![a]));
    }
}
