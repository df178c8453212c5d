//! Centre-line segments: straight lines and circular arcs, and the constructors that join
//! two poses with them (arcs from a pose, biarcs between poses).

use crate::math::{Point2, Real, Vec2, cross, heading_of, perp, unit};

/// One piece of a lane's centre line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Segment {
    /// A straight piece from `start` along the unit vector `dir` for `len` metres.
    Line { start: Point2, dir: Vec2, len: Real },
    /// A circular arc around `centre`; `start_angle` is the angle of the radius vector at
    /// the start, `sweep` the signed swept angle (positive = counter-clockwise = left turn).
    Arc {
        centre: Point2,
        radius: Real,
        start_angle: Real,
        sweep: Real,
    },
}

impl Segment {
    /// A straight piece between two points.
    pub fn line(a: Point2, b: Point2) -> Self {
        let d = b - a;
        let len = d.norm();
        let dir = if len > 0.0 {
            d / len
        } else {
            Vec2::new(1.0, 0.0)
        };
        Segment::Line { start: a, dir, len }
    }

    /// An arc starting at `start` with `heading`, turning by `sweep` (signed) on `radius`.
    pub fn arc_from_pose(start: Point2, heading: Real, radius: Real, sweep: Real) -> Self {
        let left = perp(unit(heading));
        if sweep >= 0.0 {
            let centre = start + left * radius;
            Segment::Arc {
                centre,
                radius,
                start_angle: heading - std::f32::consts::FRAC_PI_2,
                sweep,
            }
        } else {
            let centre = start - left * radius;
            Segment::Arc {
                centre,
                radius,
                start_angle: heading + std::f32::consts::FRAC_PI_2,
                sweep,
            }
        }
    }

    /// The arc (or line) that leaves `a` with unit tangent `ta` and passes through `b`.
    pub fn arc_through(a: Point2, ta: Vec2, b: Point2) -> Self {
        let c = b - a;
        let cc = c.norm_squared();
        let k = 2.0 * cross(ta, c) / cc.max(1e-12);
        if k.abs() < 1e-5 {
            return Segment::line(a, b);
        }
        let sweep = 2.0 * cross(ta, c).atan2(ta.dot(&c));
        Segment::arc_from_pose(a, heading_of(ta), 1.0 / k.abs(), sweep)
    }

    /// Length in metres.
    pub fn length(&self) -> Real {
        match *self {
            Segment::Line { len, .. } => len,
            Segment::Arc { radius, sweep, .. } => radius * sweep.abs(),
        }
    }

    /// Position and heading at arc length `u` from the start (clamped to the segment).
    pub fn pose_at(&self, u: Real) -> (Point2, Real) {
        match *self {
            Segment::Line { start, dir, len } => (start + dir * u.clamp(0.0, len), heading_of(dir)),
            Segment::Arc {
                centre,
                radius,
                start_angle,
                sweep,
            } => {
                let u = u.clamp(0.0, radius * sweep.abs());
                let sign = sweep.signum();
                let ang = start_angle + sign * u / radius;
                let p = centre + unit(ang) * radius;
                (p, ang + sign * std::f32::consts::FRAC_PI_2)
            }
        }
    }

    /// Signed curvature (1/m, positive = left).
    pub fn curvature(&self) -> Real {
        match *self {
            Segment::Line { .. } => 0.0,
            Segment::Arc { radius, sweep, .. } => sweep.signum() / radius,
        }
    }

    /// End pose.
    pub fn end_pose(&self) -> (Point2, Real) {
        self.pose_at(self.length())
    }
}

/// Joins pose (`p1`, heading `h1`) to pose (`p2`, heading `h2`) with two tangent-continuous
/// arcs (a biarc with equal tangent lengths). Degenerate pieces become lines.
pub fn biarc(p1: Point2, h1: Real, p2: Point2, h2: Real) -> Vec<Segment> {
    let t1 = unit(h1);
    let t2 = unit(h2);
    let v = p2 - p1;
    let t = t1 + t2;
    let denom = 2.0 * (1.0 - t1.dot(&t2));
    let d = if denom.abs() < 1e-6 {
        let vt2 = v.dot(&t2);
        if vt2.abs() < 1e-6 {
            return vec![Segment::line(p1, p2)];
        }
        v.norm_squared() / (4.0 * vt2)
    } else {
        let vt = v.dot(&t);
        (-vt + (vt * vt + denom * v.norm_squared()).sqrt()) / denom
    };
    let q1 = p1 + t1 * d;
    let q2 = p2 - t2 * d;
    let pm = Point2::from((q1.coords + q2.coords) * 0.5);
    let first = Segment::arc_through(p1, t1, pm);
    let (_, hm) = first.end_pose();
    let second = Segment::arc_through(pm, unit(hm), p2);
    let mut out = Vec::with_capacity(2);
    for s in [first, second] {
        if s.length() > 1e-4 {
            out.push(s);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{deg, pt, wrap_angle};

    #[test]
    fn line_pose_and_length() {
        let s = Segment::line(pt(0.0, 0.0), pt(3.0, 4.0));
        assert!((s.length() - 5.0).abs() < 1e-6);
        let (p, h) = s.pose_at(2.5);
        assert!((p - pt(1.5, 2.0)).norm() < 1e-5);
        assert!((h - (4.0f32).atan2(3.0)).abs() < 1e-6);
    }

    #[test]
    fn quarter_arc_left_and_right() {
        let left = Segment::arc_from_pose(pt(0.0, 0.0), 0.0, 10.0, deg(90.0));
        let (p, h) = left.end_pose();
        assert!((p - pt(10.0, 10.0)).norm() < 1e-4, "{p:?}");
        assert!((wrap_angle(h - deg(90.0))).abs() < 1e-5);
        assert!((left.length() - 10.0 * std::f32::consts::FRAC_PI_2).abs() < 1e-4);
        let right = Segment::arc_from_pose(pt(0.0, 0.0), 0.0, 10.0, -deg(90.0));
        let (p, h) = right.end_pose();
        assert!((p - pt(10.0, -10.0)).norm() < 1e-4);
        assert!((wrap_angle(h + deg(90.0))).abs() < 1e-5);
        assert!(left.curvature() > 0.0 && right.curvature() < 0.0);
    }

    #[test]
    fn biarc_hits_end_pose_for_turns_and_s_curves() {
        let cases = [
            (pt(1.75, -10.0), deg(90.0), pt(10.0, -1.75), 0.0),
            (pt(1.75, -10.0), deg(90.0), pt(-10.0, 1.75), deg(180.0)),
            (pt(0.0, 0.0), 0.0, pt(20.0, 3.5), 0.0),
            (pt(0.0, 0.0), 0.0, pt(30.0, 0.0), 0.0),
        ];
        for (p1, h1, p2, h2) in cases {
            let segs = biarc(p1, h1, p2, h2);
            let (mut p, mut h) = (p1, h1);
            for s in &segs {
                let (sp, sh) = s.pose_at(0.0);
                assert!((sp - p).norm() < 1e-3, "G0 continuity");
                assert!(wrap_angle(sh - h).abs() < 1e-3, "G1 continuity");
                (p, h) = s.end_pose();
            }
            assert!((p - p2).norm() < 1e-3, "end point {p:?} vs {p2:?}");
            assert!(wrap_angle(h - h2).abs() < 1e-3, "end heading");
        }
    }
}
