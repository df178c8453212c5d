//! A route's centre line resampled at a uniform arc-length step, so that every lookup by
//! arc length is O(1) and every projection is a short local search.

use super::segment::Segment;
use crate::math::{Point2, Real, Vec2, pt, unit, wrap_angle};

/// Sampling step of every path (metres).
pub const PATH_DS: Real = 0.5;

/// A uniformly sampled centre line with a curvature-aware speed limit profile.
#[derive(Clone, Debug, Default)]
pub struct Path {
    xs: Vec<Real>,
    ys: Vec<Real>,
    hs: Vec<Real>,
    ks: Vec<Real>,
    vmax: Vec<Real>,
    length: Real,
}

/// Parameters of the speed limit profile.
#[derive(Clone, Copy, Debug)]
pub struct SpeedProfile {
    /// Upper bound everywhere (m/s).
    pub v_limit: Real,
    /// Lateral acceleration allowed in curves (m/s²).
    pub a_lat: Real,
    /// Deceleration assumed when slowing ahead of a curve (m/s²).
    pub decel: Real,
}

impl Path {
    /// Samples `segments` (contiguous) from arc length `s0` to `s1` of their concatenation.
    pub fn from_segments(segments: &[Segment], s0: Real, s1: Real, profile: SpeedProfile) -> Path {
        let total: Real = segments.iter().map(Segment::length).sum();
        let s1 = s1.min(total);
        let s0 = s0.clamp(0.0, s1);
        let n = (((s1 - s0) / PATH_DS).floor() as usize).max(1) + 1;
        let mut p = Path {
            xs: Vec::with_capacity(n),
            ys: Vec::with_capacity(n),
            hs: Vec::with_capacity(n),
            ks: Vec::with_capacity(n),
            vmax: Vec::with_capacity(n),
            length: (n - 1) as Real * PATH_DS,
        };
        let mut seg_idx = 0;
        let mut seg_start = 0.0;
        for i in 0..n {
            let s = s0 + i as Real * PATH_DS;
            while seg_idx + 1 < segments.len() && s > seg_start + segments[seg_idx].length() {
                seg_start += segments[seg_idx].length();
                seg_idx += 1;
            }
            let seg = &segments[seg_idx];
            let (q, h) = seg.pose_at(s - seg_start);
            p.xs.push(q.x);
            p.ys.push(q.y);
            p.hs.push(h);
            p.ks.push(seg.curvature());
        }
        p.build_profile(profile);
        p
    }

    fn build_profile(&mut self, prof: SpeedProfile) {
        let n = self.xs.len();
        // Curvature is piecewise constant; look 3 m either way so a car slows before a bend.
        let w = (3.0 / PATH_DS) as usize;
        self.vmax = (0..n)
            .map(|i| {
                let lo = i.saturating_sub(w);
                let hi = (i + w).min(n - 1);
                let k = self.ks[lo..=hi]
                    .iter()
                    .fold(0.0 as Real, |m, k| m.max(k.abs()));
                if k > 1e-4 {
                    (prof.a_lat / k).sqrt().min(prof.v_limit)
                } else {
                    prof.v_limit
                }
            })
            .collect();
        for i in (0..n.saturating_sub(1)).rev() {
            let reach = (self.vmax[i + 1] * self.vmax[i + 1] + 2.0 * prof.decel * PATH_DS).sqrt();
            self.vmax[i] = self.vmax[i].min(reach);
        }
    }

    /// Length in metres.
    #[inline]
    pub fn length(&self) -> Real {
        self.length
    }

    /// Number of samples.
    #[inline]
    pub fn len(&self) -> usize {
        self.xs.len()
    }

    /// Whether the path has no samples.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.xs.is_empty()
    }

    #[inline]
    fn index(&self, s: Real) -> (usize, Real) {
        let f = (s / PATH_DS).clamp(0.0, (self.xs.len() - 1) as Real);
        let i = (f as usize).min(self.xs.len().saturating_sub(2));
        (i, f - i as Real)
    }

    /// Position at arc length `s` (clamped to the path; extrapolated beyond the end).
    #[inline]
    pub fn point_at(&self, s: Real) -> Point2 {
        if s > self.length {
            let last = self.xs.len() - 1;
            return pt(self.xs[last], self.ys[last]) + unit(self.hs[last]) * (s - self.length);
        }
        let (i, t) = self.index(s);
        pt(
            self.xs[i] + (self.xs[i + 1] - self.xs[i]) * t,
            self.ys[i] + (self.ys[i + 1] - self.ys[i]) * t,
        )
    }

    /// Heading at arc length `s`.
    #[inline]
    pub fn heading_at(&self, s: Real) -> Real {
        let (i, t) = self.index(s);
        let d = wrap_angle(self.hs[i + 1] - self.hs[i]);
        self.hs[i] + d * t
    }

    /// Speed limit at arc length `s`.
    #[inline]
    pub fn vmax_at(&self, s: Real) -> Real {
        let (i, _) = self.index(s);
        self.vmax[i]
    }

    /// Signed curvature at arc length `s`.
    #[inline]
    pub fn curvature_at(&self, s: Real) -> Real {
        let (i, _) = self.index(s);
        self.ks[i]
    }

    /// Sample `i` as a point.
    #[inline]
    pub fn sample(&self, i: usize) -> Point2 {
        pt(self.xs[i], self.ys[i])
    }

    /// Projects `p` onto the path, searching `window` metres either side of `hint`.
    /// Returns (arc length, signed lateral offset, positive = left of the path).
    pub fn project(&self, p: Point2, hint: Real, window: Real) -> (Real, Real) {
        let n = self.xs.len();
        let lo = ((hint - window) / PATH_DS).floor().max(0.0) as usize;
        let hi = (((hint + window) / PATH_DS).ceil() as usize).min(n - 1);
        let mut best = lo;
        let mut best_d = Real::INFINITY;
        for i in lo..=hi {
            let dx = self.xs[i] - p.x;
            let dy = self.ys[i] - p.y;
            let d = dx * dx + dy * dy;
            if d < best_d {
                best_d = d;
                best = i;
            }
        }
        let i = best.min(n.saturating_sub(2));
        let a = self.sample(i);
        let b = self.sample(i + 1);
        let ab: Vec2 = b - a;
        let t = ((p - a).dot(&ab) / ab.norm_squared().max(1e-9)).clamp(-1.0, 2.0);
        let s = (i as Real + t) * PATH_DS;
        let dir = ab / ab.norm().max(1e-9);
        let off = p - a;
        let lat = dir.x * off.y - dir.y * off.x;
        (s.clamp(0.0, self.length), lat)
    }

    /// Projects `p` searching the whole path.
    pub fn project_global(&self, p: Point2) -> (Real, Real) {
        self.project(p, self.length * 0.5, self.length * 0.5 + 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::deg;

    fn prof() -> SpeedProfile {
        SpeedProfile {
            v_limit: 10.0,
            a_lat: 2.5,
            decel: 2.0,
        }
    }

    #[test]
    fn uniform_sampling_and_lookup() {
        let segs = [
            Segment::line(pt(0.0, 0.0), pt(10.0, 0.0)),
            Segment::arc_from_pose(pt(10.0, 0.0), 0.0, 10.0, deg(90.0)),
        ];
        let p = Path::from_segments(&segs, 0.0, 1000.0, prof());
        let total = 10.0 + 10.0 * std::f32::consts::FRAC_PI_2;
        assert!((p.length() - total).abs() < PATH_DS);
        assert!((p.point_at(5.0) - pt(5.0, 0.0)).norm() < 1e-4);
        let end = p.point_at(p.length());
        assert!((end - pt(20.0, 10.0)).norm() < 0.6);
        // The bend forces a lower speed limit than the straight, and the straight slows ahead of it.
        assert!(p.vmax_at(15.0) < 6.0);
        assert!(p.vmax_at(0.0) > p.vmax_at(9.0));
    }

    #[test]
    fn projection_recovers_arc_length_and_side() {
        let segs = [Segment::line(pt(0.0, 0.0), pt(50.0, 0.0))];
        let p = Path::from_segments(&segs, 0.0, 50.0, prof());
        let (s, lat) = p.project(pt(12.3, 1.5), 10.0, 5.0);
        assert!((s - 12.3).abs() < 1e-3 && (lat - 1.5).abs() < 1e-4);
        let (s, lat) = p.project_global(pt(40.0, -2.0));
        assert!((s - 40.0).abs() < 1e-3 && (lat + 2.0).abs() < 1e-4);
    }

    #[test]
    fn sub_range_sampling() {
        let segs = [Segment::line(pt(0.0, 0.0), pt(50.0, 0.0))];
        let p = Path::from_segments(&segs, 10.0, 30.0, prof());
        assert!((p.point_at(0.0) - pt(10.0, 0.0)).norm() < 1e-4);
        assert!((p.length() - 20.0).abs() < 1e-4);
    }
}
