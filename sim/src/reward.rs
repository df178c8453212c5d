//! Rewards: the paper's equations (3) (DETOUR) and (4) (the junctions), with the documented
//! deviations in [`RewardConfig`]'s weights.

use crate::events::Events;
use crate::math::Real;
use serde::{Deserialize, Serialize};

/// Reward weights of the paper's equations (3) (detour) and (4) (the other tasks).
///
/// Eq. (3): `r = λg·1g − λp·1p − λc·1c − λs·1s`; eq. (4): `r = λv·v/vmax − λc·1c − λs·1s`,
/// where `1g` = reached the goal, `1p` = crossed the centre line, `1c` = collided or failed
/// to keep a safe distance, `1s` = survived the step (a time penalty).
///
/// Deviation (on by default, `detour-speed`): DETOUR also gets eq. (4)'s speed term
/// `λv·v/vmax`. With eq. (3) alone the rule-based agent's discounted return (γ 0.99) is
/// −4.6, standing still until the time limit −5.0: passing is barely worth more than
/// waiting, and SAC learns to stop. With the speed term: +1.8 against −5.0 (random −8.0
/// with λc 10 for both parts of `1c`), the same margin eq. (4) gives the intersections.
///
/// Deviation: `1c`'s two parts have their own weights, `collision` 50 (terminal) and
/// `unsafe-distance` 1 per step, instead of one λc 10. With λc 10 a crash at a conflict costs
/// about as much as waiting 50 steps for a gap, and SAC learns to rush (four-way oracle SR
/// ≈ random); one λc of 30 or more makes the rule-based agent's own occasional close passes
/// (0.4–0.9 a FOUR-/THREE-WAY episode) cost it its margin over standing still.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields, rename_all = "kebab-case")]
pub struct RewardConfig {
    /// λg: reaching the goal (detour).
    pub goal: Real,
    /// λp: per step with the ego over the centre line (detour).
    pub centre_line: Real,
    /// λc for a collision (the terminal step). A documented deviation: eq. (4)'s single λc
    /// (10) for collisions and unsafe distance made a crash cheaper than waiting for a gap.
    pub collision: Real,
    /// λc for a step closer than the safe distance without touching (eq. (4)'s `1c` counts
    /// both with one weight; split so that a crash can cost more than a close pass, which the
    /// rule-based agent itself makes now and then).
    pub unsafe_distance: Real,
    /// λs: per surviving step.
    pub survive: Real,
    /// λv: speed term (intersections, roundabout; DETOUR too when `detour_speed`).
    pub speed: Real,
    /// Add the speed term to DETOUR's eq. (3) (false: eq. (3) verbatim).
    pub detour_speed: bool,
}

impl Default for RewardConfig {
    fn default() -> Self {
        Self {
            goal: 10.0,
            centre_line: 0.1,
            collision: 50.0,
            unsafe_distance: 1.0,
            survive: 0.05,
            speed: 0.2,
            detour_speed: true,
        }
    }
}

/// λc·1c of both equations, with separate weights for touching and for a close pass.
#[inline]
fn contact(r: &RewardConfig, ev: Events) -> Real {
    if ev.contains(Events::COLLISION) {
        r.collision
    } else if ev.contains(Events::UNSAFE_DISTANCE) {
        r.unsafe_distance
    } else {
        0.0
    }
}

/// Eq. (3), DETOUR: `λg·1g − λp·1p − λc·1c − λs·1s` (+ eq. (4)'s `λv·v/vmax` when
/// `detour_speed`). `done`: the step ended the episode (no survival penalty); `speed`:
/// `v / vmax`.
pub fn detour(r: &RewardConfig, ev: Events, done: bool, speed: Real) -> Real {
    let g = if ev.contains(Events::GOAL) { 1.0 } else { 0.0 };
    let p = if ev.contains(Events::CENTRE_LINE) {
        1.0
    } else {
        0.0
    };
    let v = if r.detour_speed { r.speed * speed } else { 0.0 };
    r.goal * g - r.centre_line * p - contact(r, ev) - r.survive * survival(done) + v
}

/// Eq. (4), the junctions: `λv·v/vmax − λc·1c − λs·1s`.
pub fn intersection(r: &RewardConfig, ev: Events, done: bool, speed: Real) -> Real {
    r.speed * speed - contact(r, ev) - r.survive * survival(done)
}

/// `1s`: the step survived (the episode goes on).
#[inline]
fn survival(done: bool) -> Real {
    if done { 0.0 } else { 1.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    const W: RewardConfig = RewardConfig {
        goal: 10.0,
        centre_line: 0.1,
        collision: 50.0,
        unsafe_distance: 1.0,
        survive: 0.05,
        speed: 0.2,
        detour_speed: false,
    };

    fn close(a: Real, b: Real) -> bool {
        (a - b).abs() < 1e-6
    }

    #[test]
    fn eq3_detour_terms() {
        let e = Events::empty;
        // A surviving step: −λs.
        assert!(close(detour(&W, e(), false, 0.5), -0.05));
        // Over the centre line: −λp as well.
        assert!(close(detour(&W, Events::CENTRE_LINE, false, 0.5), -0.15));
        // Reaching the goal ends the episode: +λg, no survival term.
        assert!(close(detour(&W, Events::GOAL, true, 0.5), 10.0));
        // A collision (terminal), and an unsafe-distance step.
        assert!(close(detour(&W, Events::COLLISION, true, 0.5), -50.0));
        assert!(close(
            detour(&W, Events::UNSAFE_DISTANCE, false, 0.5),
            -1.05
        ));
        // The deviation: eq. (4)'s speed term on top.
        let with_speed = RewardConfig {
            detour_speed: true,
            ..W
        };
        assert!(close(detour(&with_speed, e(), false, 0.5), -0.05 + 0.1));
    }

    #[test]
    fn eq4_intersection_terms() {
        assert!(close(
            intersection(&W, Events::empty(), false, 1.0),
            0.2 - 0.05
        ));
        assert!(close(intersection(&W, Events::empty(), false, 0.0), -0.05));
        // The goal itself carries no bonus in eq. (4); it only ends the episode.
        assert!(close(intersection(&W, Events::GOAL, true, 0.5), 0.1));
        assert!(close(intersection(&W, Events::COLLISION, true, 0.0), -50.0));
        assert!(close(
            intersection(&W, Events::UNSAFE_DISTANCE, false, 0.5),
            0.1 - 1.0 - 0.05
        ));
        // Centre-line crossings are not part of eq. (4).
        assert!(close(
            intersection(&W, Events::CENTRE_LINE, false, 0.0),
            -0.05
        ));
    }
}
