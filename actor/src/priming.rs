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

/// The BEV masks of the priming drives.
#[derive(Debug, Clone, Default)]
pub struct PrimingDrives {
    /// Every `STRIDE`th state of `drives` rule-based drives from each initial state of the
    /// task to the goal, drive by drive (all initial states for drive 0, then drive 1, …).
    pub states: Vec<u8>,
    /// The first state of each of those drives: each initial state as the rule-based agent
    /// hands it over, in the same order.
    pub starts: Vec<u8>,
    /// The initial state of each state in `states`, in the same order.
    pub state_starts: Vec<u16>,
}

/// Drives the rule-based agent `drives` times from each initial state of `task` to the goal
/// and keeps their BEV masks ([`PrimingDrives`]).
pub fn priming_drives(
    task: Task,
    env_cfg: &EnvConfig,
    drives: usize,
    seed: u64,
) -> Result<PrimingDrives, ActorError> {
    let mut env = Env::new(task, env_cfg.clone());
    let mut rule_based = sim::RuleBasedAgent::new(&env);
    let mut bev = vec![0u8; BEV_LEN];
    let mut out = PrimingDrives::default();
    for d in 0..drives {
        for i in 0..env.num_initial_states() {
            env.reset(i, drive_seed(seed, d, i))?;
            env.write_bev(&mut bev)?;
            out.starts.extend_from_slice(&bev);
            for t in 0.. {
                if t % STRIDE == 0 {
                    env.write_bev(&mut bev)?;
                    out.states.extend_from_slice(&bev);
                    out.state_starts.push(i as u16);
                }
                let a = rule_based.act(&env);
                let r = env.step(a);
                if r.done || r.truncated {
                    break;
                }
            }
        }
    }
    Ok(out)
}

fn drive_seed(seed: u64, drive: usize, initial_state: usize) -> u64 {
    mix_seed(&[seed, 0x9817, drive as u64, initial_state as u64])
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
/// the priming drives, the novelty unit measured with `train`'s batch size, and the
/// predictor taught the initial states (`rnd.start-updates`; [`Rnd::learn_states`]) — or,
/// restored from a checkpoint (`unit`), only the normaliser. Returns what was measured.
pub fn prime(
    rnd: &mut Rnd,
    task: Task,
    env_cfg: &EnvConfig,
    train: &TrainConfig,
    seed: u64,
    unit: Unit<'_>,
) -> Result<Option<Primed>, ActorError> {
    let cfg = rnd.config().clone();
    let drives = priming_drives(task, env_cfg, cfg.prime_drives, seed)?;
    rnd.prime_normaliser(&drives.states)?;
    let Unit::Measure(stop) = unit else {
        return Ok(None);
    };
    let unit = rnd
        .calibrate_unit(
            &drives.states,
            &drives.state_starts,
            train,
            cfg.unit_updates,
            mix_seed(&[seed, 0x9818]),
            stop,
        )?
        .ok_or(ActorError::Stopped)?;
    let (start_updates, start_novelty) = if cfg.start_updates > 0 {
        rnd.learn_states(
            &drives.starts,
            train,
            cfg.start_updates,
            START_NOVELTY,
            mix_seed(&[seed, 0x9819]),
            stop,
        )?
        .ok_or(ActorError::Stopped)?
    } else {
        (0, f32::NAN)
    };
    Ok(Some(Primed {
        unit,
        start_updates,
        start_novelty,
    }))
}

/// The calibrated novelty the initial states are taught down to: 1.0, the unit's "a state of
/// a kind the predictor knows well".
pub const START_NOVELTY: f32 = 1.0;

/// What [`prime`] measured.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Primed {
    /// The novelty unit (raw novelty of calibrated 1.0).
    pub unit: f32,
    /// Updates the predictor took on the initial states.
    pub start_updates: u64,
    /// The largest calibrated novelty of an initial state after them (NaN when none taken
    /// by configuration).
    pub start_novelty: f32,
}
