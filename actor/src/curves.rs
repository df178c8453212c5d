//! What a training run records over time, for the learning-curve figures (the records are
//! `proto`'s [`proto::Curves`]): when to evaluate, and the probe behind the novelty maps — the
//! calibrated novelty of the states the rule-based agent passes from every initial state to
//! the goal, with their positions.

pub use proto::{CurriculumPoint, Curves, EpisodePoint, EvalPoint, NoveltyMap, NoveltyState};
use serde::{Deserialize, Serialize};
use sim::math::mix_seed;
use sim::{BEV_LEN, Env, EnvConfig, Events, Task};

use crate::error::ActorError;

/// When to evaluate and probe (part of [`crate::LocalConfig`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields, rename_all = "kebab-case")]
pub struct CurveConfig {
    /// Evaluate every this many training episodes (0: only at the end).
    pub eval_every: u64,
    /// Evaluation episodes per periodic evaluation.
    pub eval_episodes: usize,
    /// Training episodes after which to record a novelty map (RND methods only).
    pub novelty_maps_at: Vec<u64>,
    /// Record every this many steps of each probe drive.
    pub novelty_map_stride: usize,
    /// Record the curriculum (every initial state's `e_i`, buffer size, membership of the
    /// informative set) every this many training episodes (0: never; RND methods only).
    pub curriculum_every: u64,
    /// Check every abort's hand-over state for whether some driver could still reach the
    /// goal from it (`sim::eval::escapable`, on clones of the simulator: training is
    /// unchanged, so the setting is no part of a run's settings digest).
    pub check_handovers: bool,
}

impl Default for CurveConfig {
    fn default() -> Self {
        Self {
            eval_every: 50,
            eval_episodes: 10,
            novelty_maps_at: vec![1, 100, 300, 600],
            novelty_map_stride: 4,
            curriculum_every: 10,
            check_handovers: true,
        }
    }
}

/// Drives the rule-based agent from every initial state to the goal (no traffic randomness
/// beyond `seed`) and returns `(x, y, novelty(s))` every `stride` steps.
pub fn novelty_map(
    task: Task,
    cfg: &EnvConfig,
    seed: u64,
    stride: usize,
    novelty: &mut dyn FnMut(&[u8]) -> Result<f32, ActorError>,
) -> Result<Vec<(f32, f32, f32)>, ActorError> {
    let mut env = Env::new(task, cfg.clone());
    let mut rule_based = sim::RuleBasedAgent::new(&env);
    let mut bev = vec![0u8; BEV_LEN];
    let mut out = Vec::new();
    for i in 0..env.num_initial_states() {
        env.reset(i, mix_seed(&[seed, 0x9a9, i as u64]))?;
        for step in 0.. {
            if step % stride.max(1) == 0 {
                env.write_bev(&mut bev)?;
                let (p, _) = env.ego_pose();
                out.push((p.x, p.y, novelty(&bev)?));
            }
            let a = rule_based.act(&env);
            let r = env.step(a);
            if r.done || r.truncated || r.events.contains(Events::COLLISION) {
                break;
            }
        }
    }
    Ok(out)
}
