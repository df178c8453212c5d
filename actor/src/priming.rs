//! Before an RND run trains: drives of the rule-based agent from every initial state to the
//! goal, whose BEV masks prime the RND input normaliser (then frozen) and measure the fixed
//! novelty unit (`novelty::Source::Primed`). Burda et al. prime their normaliser with a
//! random agent's states; here the agent that later drives the way back covers the whole
//! route. The drives are seeded apart from training and evaluation, so every process of a
//! run computes the same states.

use crate::error::ActorError;
use novelty::{Rnd, TrainConfig};
use sim::math::mix_seed;
use sim::{BEV_LEN, Env, EnvConfig, Task};

/// Keep every this many steps of a priming drive (neighbouring steps are near copies).
const STRIDE: u32 = 4;

/// BEV masks of `drives` rule-based drives from each initial state of `task` to the goal,
/// every [`STRIDE`] steps, drive by drive (all initial states for drive 0, then drive 1, …).
pub fn priming_states(
    task: Task,
    env_cfg: &EnvConfig,
    drives: usize,
    seed: u64,
) -> Result<Vec<u8>, ActorError> {
    let mut env = Env::new(task, env_cfg.clone());
    let mut bev = vec![0u8; BEV_LEN];
    let mut out = Vec::new();
    for d in 0..drives {
        for i in 0..env.num_initial_states() {
            env.reset(i, mix_seed(&[seed, 0x9817, d as u64, i as u64]))?;
            for t in 0.. {
                if t % STRIDE == 0 {
                    env.write_bev(&mut bev)?;
                    out.extend_from_slice(&bev);
                }
                let a = env.rule_based_action();
                let r = env.step(a);
                if r.done || r.truncated {
                    break;
                }
            }
        }
    }
    Ok(out)
}

/// Where a primed predictor's novelty unit comes from.
#[derive(Clone, Copy)]
pub enum Unit<'a> {
    /// Measured now ([`Rnd::calibrate_unit`]); the measurement gives up with
    /// [`ActorError::Stopped`] as soon as the closure returns true.
    Measure(&'a dyn Fn() -> bool),
    /// Restored with the rest of the predictor from a checkpoint: only the normaliser is
    /// primed (and frozen) here, the measurement is not repeated.
    Restored,
}

impl std::fmt::Debug for Unit<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Unit::Measure(_) => "Measure",
            Unit::Restored => "Restored",
        })
    }
}

/// Primes `rnd` for a run of `task` under `primed` units: normaliser primed and frozen on
/// the priming drives, the novelty unit measured with `train`'s batch size (or left to a
/// checkpoint, `unit`). Returns the unit measured, if one was.
pub fn prime(
    rnd: &mut Rnd,
    task: Task,
    env_cfg: &EnvConfig,
    train: &TrainConfig,
    seed: u64,
    unit: Unit<'_>,
) -> Result<Option<f32>, ActorError> {
    let cfg = rnd.config().clone();
    let states = priming_states(task, env_cfg, cfg.prime_drives, seed)?;
    rnd.prime_normaliser(&states)?;
    let Unit::Measure(stop) = unit else {
        return Ok(None);
    };
    match rnd.calibrate_unit(
        &states,
        train,
        cfg.unit_updates,
        mix_seed(&[seed, 0x9818]),
        stop,
    )? {
        Some(u) => Ok(Some(u)),
        None => Err(ActorError::Stopped),
    }
}
