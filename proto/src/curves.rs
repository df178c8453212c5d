//! What a training run records over time, for the learning-curve figures: one point per
//! episode (initial state, forward and rule-based steps, abort, manual reset), the periodic
//! evaluations, and novelty maps (the calibrated novelty of probe states with their
//! positions) at chosen episodes.

use serde::{Deserialize, Serialize};

use crate::episode_summary::EpisodeOutcome;
use crate::evaluation::Evaluation;

/// One training episode.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EpisodePoint {
    /// Initial state.
    pub i: u16,
    /// Forward-policy steps.
    pub fwd: u32,
    /// Rule-based steps.
    pub rst: u32,
    /// Aborted by novelty.
    pub abort: bool,
    /// Ended in a manual reset (a plain teleport of the baselines included).
    pub mr: bool,
    /// The forward policy reached the goal.
    pub goal: bool,
    /// RND methods: the novelty calibration scale after the episode (0 while unknown).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub scale: f32,
    /// RND methods: whether that scale is anchored to reset states (else it follows the
    /// training batches).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub anchored: bool,
    /// Informative curriculum: size of the set the next initial state was drawn from.
    #[serde(default, skip_serializing_if = "is_zero_u16")]
    pub set: u16,
    /// Aborted episodes whose hand-over was checked: whether some driver could have reached
    /// the goal from it ([`EpisodeOutcome::handover_escapable`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub escapable: Option<bool>,
    /// Those hand-overs' speed (m/s; [`EpisodeOutcome::handover_speed`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub v: Option<f32>,
    /// The abort preview fired the abort ([`EpisodeOutcome::preview_abort`]).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub preview: bool,
    /// The rule-based drive's crash: the bearing of what the car hit (degrees;
    /// [`EpisodeOutcome::reset_crash_bearing`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hit: Option<f32>,
}

fn is_zero(x: &f32) -> bool {
    *x == 0.0
}

fn is_zero_u16(x: &u16) -> bool {
    *x == 0
}

/// The novelty state a training episode ends with (see [`EpisodePoint`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NoveltyState {
    /// Calibration scale (0 while unknown).
    pub scale: f32,
    /// Anchored to reset states.
    pub anchored: bool,
    /// Informative-set size (0 without an informative curriculum).
    pub set: u16,
}

/// One periodic evaluation (or the final one, last).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EvalPoint {
    /// Training episodes done.
    pub episode: u64,
    /// Success rate.
    pub success_rate: f64,
    /// Average steps.
    pub avg_steps: f64,
    /// Evaluation episodes behind it (0 in run files written before it was recorded).
    #[serde(default)]
    pub episodes: u32,
}

impl EvalPoint {
    /// The point of evaluation `e` after `episode` training episodes.
    pub fn new(episode: u64, e: &Evaluation) -> Self {
        Self {
            episode,
            success_rate: e.success_rate(),
            avg_steps: e.avg_steps,
            episodes: e.episodes,
        }
    }
}

/// Novelty of probe states at one point in training.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct NoveltyMap {
    /// Training episodes done.
    pub episode: u64,
    /// `(x, y, calibrated novelty)` of the probe states.
    pub points: Vec<(f32, f32, f32)>,
}

/// The curriculum's view of every initial state after one training episode.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CurriculumPoint {
    /// Training episodes done.
    pub episode: u64,
    /// Per initial state: `e_i` in raw units (`None`: empty reset buffer).
    pub e_raw: Vec<Option<f32>>,
    /// Per initial state: `e_i` in the units λ₁, λ₂ are compared in.
    pub e: Vec<Option<f32>>,
    /// Per initial state: reset states in its buffer.
    pub len: Vec<u32>,
    /// The informative set the next initial state was drawn from.
    pub set: Vec<u16>,
}

/// Everything recorded over a run.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Curves {
    /// Per training episode.
    pub episodes: Vec<EpisodePoint>,
    /// Periodic evaluations.
    pub evals: Vec<EvalPoint>,
    /// Novelty maps.
    pub novelty_maps: Vec<NoveltyMap>,
    /// The curriculum over training (RND methods).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub curriculum: Vec<CurriculumPoint>,
}

impl Curves {
    /// Records a finished episode and the novelty state it left.
    pub fn episode(&mut self, o: &EpisodeOutcome, n: NoveltyState) {
        self.episodes.push(EpisodePoint {
            i: o.initial_state as u16,
            fwd: o.forward_steps,
            rst: o.reset_steps,
            abort: o.aborted,
            mr: o.manual_reset.is_some(),
            goal: o.reached_goal,
            scale: n.scale,
            anchored: n.anchored,
            set: n.set,
            escapable: o.handover_escapable,
            v: o.handover_speed,
            preview: o.preview_abort,
            hit: o.reset_crash_bearing,
        });
    }
}
