//! Configuration of an environment (serde, every field defaulted, unknown keys refused).

use crate::math::Real;
use crate::traffic::Idm;
use crate::vehicle::CarParams;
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

/// Everything configurable about an environment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields, rename_all = "kebab-case")]
pub struct EnvConfig {
    /// Simulation step (s).
    pub dt: Real,
    /// Step limit of a forward episode (then `TIMEOUT`): `None` (the default) is the task's
    /// own limit, [`crate::Task::step_limit`]; a value overrides it (a profile that does so
    /// says why).
    pub max_steps: Option<u32>,
    /// Step limit of driving on to the goal after an abort, and of a return drive.
    pub reset_max_steps: u32,
    /// Target speed of `go` (capped by the route's curve speed limits).
    pub v_go: Real,
    /// Target speed of `crawl`.
    pub v_crawl: Real,
    /// Multiplier on every scenario's number of surrounding vehicles.
    pub traffic_scale: Real,
    /// Footprint separation below which the ego "fails to keep a safe distance" (m).
    pub safe_distance: Real,
    /// BEV resolution (metres per pixel).
    pub bev_resolution: Real,
    /// Reward weights.
    pub reward: RewardConfig,
    /// The ego car.
    pub car: CarParams,
    /// Car-following model of surrounding vehicles.
    pub idm: Idm,
    /// Initial states made non-informative: no surrounding vehicles, shuffled BEV
    /// (the paper's FIVE-WAY ablation).
    pub non_informative: Vec<usize>,
}

impl Default for EnvConfig {
    fn default() -> Self {
        Self {
            dt: 0.1,
            max_steps: None,
            reset_max_steps: 1500,
            v_go: 9.0,
            v_crawl: 2.5,
            traffic_scale: 1.0,
            safe_distance: 1.0,
            bev_resolution: 0.5,
            reward: RewardConfig::default(),
            car: CarParams::default(),
            idm: Idm::default(),
            non_informative: Vec::new(),
        }
    }
}
