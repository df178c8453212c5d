//! The ego vehicle: a kinematic bicycle model (rear-axle reference) with acceleration,
//! steering and steering-rate limits, a footprint, and its low-level controllers (pure
//! pursuit for steering, a proportional speed controller).

use crate::math::{Iso2, Point2, Real, Vec2, unit, vec2, wrap_angle};
use crate::road::Path;
use serde::{Deserialize, Serialize};

/// Physical parameters of a car.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields, rename_all = "kebab-case")]
pub struct CarParams {
    /// Wheelbase (m).
    pub wheelbase: Real,
    /// Body length (m).
    pub length: Real,
    /// Body width (m).
    pub width: Real,
    /// Maximum steering angle (rad).
    pub max_steer: Real,
    /// Maximum steering rate (rad/s).
    pub max_steer_rate: Real,
    /// Maximum acceleration (m/s²).
    pub max_accel: Real,
    /// Maximum braking (m/s²).
    pub max_brake: Real,
}

impl Default for CarParams {
    fn default() -> Self {
        Self {
            wheelbase: 2.7,
            length: 4.6,
            width: 1.9,
            max_steer: 0.6,
            max_steer_rate: 1.0,
            max_accel: 2.5,
            max_brake: 6.0,
        }
    }
}

impl CarParams {
    /// Half length and half width.
    pub fn half_extents(&self) -> Vec2 {
        vec2(self.length / 2.0, self.width / 2.0)
    }
}

/// State of the ego car.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EgoState {
    /// Rear-axle position.
    pub rear: Point2,
    /// Heading.
    pub heading: Real,
    /// Speed along the heading (negative while backing up, [`Gear::Reverse`]).
    pub v: Real,
    /// Steering angle.
    pub steer: Real,
    /// Last acceleration.
    pub a: Real,
}

impl EgoState {
    /// Places the car with its body centre at `centre`.
    pub fn at_centre(centre: Point2, heading: Real, params: &CarParams) -> Self {
        Self {
            rear: centre - unit(heading) * (params.wheelbase / 2.0),
            heading,
            ..Default::default()
        }
    }

    /// Body centre (midway between the axles).
    #[inline]
    pub fn centre(&self, params: &CarParams) -> Point2 {
        self.rear + unit(self.heading) * (params.wheelbase / 2.0)
    }

    /// Pose of the body as an isometry.
    #[inline]
    pub fn iso(&self, params: &CarParams) -> Iso2 {
        let c = self.centre(params);
        Iso2::new(c.coords, self.heading)
    }

    /// Integrates one step of the kinematic bicycle model with commanded acceleration and
    /// steering (both limited by `params`) in `gear`. A car still moving against its gear
    /// brakes at its limit to a standstill first (the speed passes through zero, never
    /// jumps), whatever the command.
    pub fn integrate(
        &mut self,
        params: &CarParams,
        accel_cmd: Real,
        steer_cmd: Real,
        dt: Real,
        gear: Gear,
    ) {
        let a = accel_cmd.clamp(-params.max_brake, params.max_accel);
        let max_d = params.max_steer_rate * dt;
        let target = steer_cmd.clamp(-params.max_steer, params.max_steer);
        self.steer += (target - self.steer).clamp(-max_d, max_d);
        let v_new = match gear {
            Gear::Forward if self.v < 0.0 => (self.v + params.max_brake * dt).min(0.0),
            Gear::Forward => (self.v + a * dt).max(0.0),
            Gear::Reverse if self.v > 0.0 => (self.v - params.max_brake * dt).max(0.0),
            Gear::Reverse => (self.v + a * dt).min(0.0),
        };
        let v_mid = 0.5 * (self.v + v_new);
        self.a = (v_new - self.v) / dt;
        self.heading = wrap_angle(self.heading + v_mid / params.wheelbase * self.steer.tan() * dt);
        self.rear += unit(self.heading) * (v_mid * dt);
        self.v = v_new;
    }
}

/// Which way the car may move in a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Gear {
    /// Forward (speed ≥ 0): every high-level action.
    Forward,
    /// Backwards (speed ≤ 0): backing up.
    Reverse,
}

/// Steering for backing along `path` with the body centre at arc length `s`: pure pursuit
/// of the point 5 m behind, led by the rear axle (which leads when reversing), with the
/// curvature's sign flipped for the reversed direction of travel.
#[cold]
pub fn reverse_pursuit(ego: &EgoState, params: &CarParams, path: &Path, s: Real) -> Real {
    let target = path.point_at((s - 5.0).max(0.0));
    let d = target - ego.rear;
    let back = ego.heading + Real::from(std::f32::consts::PI);
    let alpha = wrap_angle(d.y.atan2(d.x) - back);
    let dist = d.norm().max(1.0);
    -(2.0 * params.wheelbase * alpha.sin() / dist).atan()
}

/// Pure-pursuit steering towards the point `lookahead` metres ahead of arc length `s`.
pub fn pure_pursuit(ego: &EgoState, params: &CarParams, path: &Path, s: Real) -> Real {
    let ld = (3.0 + 0.6 * ego.v).clamp(4.0, 12.0);
    let target = path.point_at(s + ld);
    let d = target - ego.rear;
    let alpha = wrap_angle(d.y.atan2(d.x) - ego.heading);
    let dist = d.norm().max(1.0);
    (2.0 * params.wheelbase * alpha.sin() / dist).atan()
}

/// Proportional speed control towards `v_target`.
#[inline]
pub fn speed_control(v: Real, v_target: Real) -> Real {
    let err = v_target - v;
    if (0.0..0.05).contains(&v_target) && v < 0.5 {
        // Hold still.
        return -6.0;
    }
    1.5 * err
}

/// The four corners of a footprint (for rasterising and drawing).
pub fn corners(centre: Point2, heading: Real, half: Vec2) -> [Point2; 4] {
    let f = unit(heading);
    let l = vec2(-f.y, f.x);
    [
        centre + f * half.x + l * half.y,
        centre - f * half.x + l * half.y,
        centre - f * half.x - l * half.y,
        centre + f * half.x - l * half.y,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::pt;
    use crate::road::{Segment, SpeedProfile};

    /// A path over `segs` at 8 m/s.
    fn test_path(segs: &[Segment]) -> Path {
        let profile = SpeedProfile {
            v_limit: 8.0,
            a_lat: 2.5,
            decel: 2.0,
        };
        Path::from_segments(segs, 0.0, 1e9, profile)
    }

    #[test]
    fn straight_driving_and_limits() {
        let p = CarParams::default();
        let mut e = EgoState::at_centre(pt(0.0, 0.0), 0.0, &p);
        for _ in 0..10 {
            e.integrate(&p, 100.0, 0.0, 0.1, Gear::Forward);
        }
        assert!((e.v - 2.5).abs() < 1e-4, "acceleration limited");
        assert!(e.heading.abs() < 1e-6 && e.rear.y.abs() < 1e-6);
        e.integrate(&p, -100.0, 1.0, 0.1, Gear::Forward);
        assert!((e.v - 1.9).abs() < 1e-4, "braking limited");
        assert!((e.steer - 0.1).abs() < 1e-5, "steering rate limited");
        for _ in 0..10 {
            e.integrate(&p, -100.0, 0.0, 0.1, Gear::Forward);
        }
        assert_eq!(e.v, 0.0, "never reverses");
    }

    #[test]
    fn constant_steer_drives_the_bicycle_circle() {
        let p = CarParams::default();
        let mut e = EgoState {
            v: 5.0,
            steer: 0.3,
            ..Default::default()
        };
        let r = p.wheelbase / 0.3f32.tan();
        for _ in 0..2000 {
            e.integrate(&p, 0.0, 0.3, 0.01, Gear::Forward);
        }
        // The rear axle stays on a circle of radius L / tan δ around (0, r).
        assert!(((e.rear - pt(0.0, r)).norm() - r).abs() < 0.05);
    }

    #[test]
    fn pure_pursuit_tracks_a_curve() {
        let p = CarParams::default();
        let segs = [
            Segment::line(pt(0.0, 0.0), pt(20.0, 0.0)),
            Segment::arc_from_pose(pt(20.0, 0.0), 0.0, 15.0, 1.5),
        ];
        let path = test_path(&segs);
        let mut e = EgoState::at_centre(pt(0.0, 0.5), 0.0, &p);
        let mut s = 0.0;
        let mut worst: Real = 0.0;
        for _ in 0..300 {
            let (ss, lat) = path.project(e.centre(&p), s, 5.0);
            s = ss;
            if s > 5.0 && s < path.length() - 5.0 {
                worst = worst.max(lat.abs());
            }
            let steer = pure_pursuit(&e, &p, &path, s);
            let a = speed_control(e.v, path.vmax_at(s));
            e.integrate(&p, a, steer, 0.1, Gear::Forward);
        }
        assert!(s > path.length() - 5.0, "made progress: {s}");
        assert!(worst < 0.6, "lateral error {worst}");
    }

    #[test]
    fn reverse_gear_stops_first_and_the_speed_never_jumps() {
        let p = CarParams::default();
        let mut e = EgoState {
            v: 1.2,
            ..Default::default()
        };
        e.integrate(&p, -1.5, 0.0, 0.1, Gear::Reverse);
        assert!(
            (e.v - 0.6).abs() < 1e-5,
            "brakes at its limit first: {}",
            e.v
        );
        e.integrate(&p, -1.5, 0.0, 0.1, Gear::Reverse);
        assert_eq!(e.v, 0.0, "to a standstill, not past it");
        for _ in 0..20 {
            let a = speed_control(e.v, -1.0);
            e.integrate(&p, a, 0.0, 0.1, Gear::Reverse);
        }
        assert!(
            (e.v + 1.0).abs() < 0.05,
            "backs at the commanded pace: {}",
            e.v
        );
        assert!(e.rear.x < -0.5, "and moves backwards: {}", e.rear.x);
        // A forward command brakes the backward roll, then drives forward.
        e.integrate(&p, 2.5, 0.0, 0.1, Gear::Forward);
        assert!(e.v < 0.0 && e.v > -1.0, "braking the roll: {}", e.v);
        e.integrate(&p, 2.5, 0.0, 0.1, Gear::Forward);
        assert_eq!(e.v, 0.0);
        e.integrate(&p, 2.5, 0.0, 0.1, Gear::Forward);
        assert!(e.v > 0.0);
    }

    #[test]
    fn reverse_pursuit_backs_onto_the_path() {
        let p = CarParams::default();
        let segs = [Segment::line(pt(0.0, 0.0), pt(40.0, 0.0))];
        let path = test_path(&segs);
        // 0.8 m left of the path and angled 10 degrees further left, backing up.
        let mut e = EgoState::at_centre(pt(30.0, 0.8), 0.17, &p);
        let mut s = 30.0;
        for _ in 0..150 {
            s = path.project(e.centre(&p), s, 5.0).0;
            let steer = reverse_pursuit(&e, &p, &path, s);
            let a = speed_control(e.v, -1.0);
            e.integrate(&p, a, steer, 0.1, Gear::Reverse);
        }
        let (s_end, lat) = path.project(e.centre(&p), s, 5.0);
        assert!(s_end < 18.0, "backed up along the path: {s_end}");
        assert!(lat.abs() < 0.2, "onto it: {lat}");
        assert!(e.heading.abs() < 0.05, "and aligned: {}", e.heading);
    }
}
