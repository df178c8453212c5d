//! Configuration of an environment (serde, every field defaulted, unknown keys refused).

use crate::math::Real;
pub use crate::reward::RewardConfig;
use crate::traffic::TrafficConfig;
use crate::vehicle::CarParams;
use serde::{Deserialize, Serialize};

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
    /// Footprint separation below which the ego "fails to keep a safe distance" (m).
    pub safe_distance: Real,
    /// BEV resolution (metres per pixel).
    pub bev_resolution: Real,
    /// Draws the ego's stopping distance at this deceleration (m/s²) along its route ahead
    /// in the BEV's ego channel, so that the mask, and the novelty of it, tells a car that
    /// can still stop short of a place from one that cannot. `0` (the default) draws the
    /// car alone, as the paper's mask does.
    pub bev_stopping_decel: Real,
    /// The rule-based agent backs out of a head-on standoff (its nose in the oncoming lane,
    /// a driver standing in front of it waiting for it to leave): it reverses along its route
    /// until it has left the oncoming zone, so that the driver can pass (`standoff`). `false`
    /// (the default) leaves it waiting, as every run before the option did: a standoff then
    /// lasts until the step budget runs out, a manual reset in training.
    pub agent_backs_up: bool,
    /// Reward weights.
    pub reward: RewardConfig,
    /// The ego car.
    pub car: CarParams,
    /// Surrounding traffic: density, drivers' reaction times and braking, car-following.
    pub traffic: TrafficConfig,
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
            safe_distance: 1.0,
            bev_resolution: 0.5,
            bev_stopping_decel: 0.0,
            agent_backs_up: false,
            reward: RewardConfig::default(),
            car: CarParams::default(),
            traffic: TrafficConfig::default(),
            non_informative: Vec::new(),
        }
    }
}
