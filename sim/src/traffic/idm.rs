//! The Intelligent Driver Model (Treiber et al. 2000) for car-following.

use crate::math::Real;
use serde::{Deserialize, Serialize};

/// IDM parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields, rename_all = "kebab-case")]
pub struct Idm {
    /// Desired time headway (s).
    pub time_headway: Real,
    /// Maximum acceleration (m/s²).
    pub accel: Real,
    /// Comfortable deceleration (m/s²).
    pub decel: Real,
    /// Jam distance (m).
    pub min_gap: Real,
    /// Acceleration exponent.
    pub delta: Real,
    /// Hard braking limit (m/s²).
    pub max_brake: Real,
}

impl Default for Idm {
    fn default() -> Self {
        Self {
            time_headway: 1.2,
            accel: 2.0,
            decel: 3.0,
            min_gap: 2.0,
            delta: 4.0,
            max_brake: 8.0,
        }
    }
}

impl Idm {
    /// Acceleration at speed `v` towards desired speed `v0`, with a leader `gap` metres
    /// ahead (bumper to bumper) closing at `dv = v - v_leader` (`gap = ∞` for none).
    #[inline]
    pub fn accel(&self, v: Real, v0: Real, gap: Real, dv: Real) -> Real {
        let free = if v0 > 0.1 {
            1.0 - (v / v0).powf(self.delta)
        } else {
            -1.0
        };
        let a = if gap.is_finite() {
            let s_star = self.min_gap
                + (v * self.time_headway + v * dv / (2.0 * (self.accel * self.decel).sqrt()))
                    .max(0.0);
            let g = gap.max(0.1);
            self.accel * (free - (s_star / g) * (s_star / g))
        } else {
            self.accel * free
        };
        a.clamp(-self.max_brake, self.accel)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn free_road_accelerates_to_desired_speed() {
        let idm = Idm::default();
        assert!((idm.accel(0.0, 10.0, Real::INFINITY, 0.0) - idm.accel).abs() < 1e-6);
        assert!(idm.accel(10.0, 10.0, Real::INFINITY, 0.0).abs() < 1e-6);
        assert!(idm.accel(12.0, 10.0, Real::INFINITY, 0.0) < 0.0);
    }

    #[test]
    fn brakes_for_a_close_or_closing_leader() {
        let idm = Idm::default();
        let far = idm.accel(8.0, 10.0, 100.0, 0.0);
        let near = idm.accel(8.0, 10.0, 10.0, 0.0);
        let closing = idm.accel(8.0, 10.0, 20.0, 8.0);
        assert!(far > 0.0 && near < 0.0 && closing < -1.0);
        assert!(idm.accel(10.0, 10.0, 0.5, 10.0) >= -idm.max_brake);
    }

    #[test]
    fn car_following_settles_at_a_safe_gap_without_collision() {
        let idm = Idm::default();
        let (mut x, mut v) = (0.0f32, 10.0f32);
        let (mut xl, vl) = (30.0f32, 5.0f32);
        let mut min_gap = Real::INFINITY;
        for _ in 0..600 {
            let gap = xl - x - 4.5;
            min_gap = min_gap.min(gap);
            let a = idm.accel(v, 10.0, gap, v - vl);
            v = (v + a * 0.1).max(0.0);
            x += v * 0.1;
            xl += vl * 0.1;
        }
        assert!(min_gap > 2.0, "min gap {min_gap}");
        assert!((v - vl).abs() < 0.1);
    }
}
