//! A deterministic 2-D urban driving simulator for the paper's five tasks.
//!
//! Lanes are centre lines of straight and arc segments joined in a lane graph; the ego is a
//! kinematic bicycle driven by a high-level action (go, crawl, stop) through pure pursuit
//! and a speed controller; surrounding vehicles follow their routes with IDM, ignore right
//! of way at conflict points but keep a junction's box clear, and do not expect the ego:
//! they see it with a reaction time and yield to it only when they could still stop
//! comfortably; collisions are parry2d footprint intersections. Each task has its own
//! forward step limit. The
//! policy reads a fixed-length vector, RND reads a bird's-eye-view mask; both are written
//! into caller buffers. No wall clock, no global randomness: seed in, same trajectory out.
//!
//! ```
//! use sim::{Action, Env, EnvConfig, RuleBasedAgent, Task, POLICY_OBS_LEN};
//! let mut env = Env::new(Task::FourWay, EnvConfig::default());
//! env.reset(0, 42).unwrap();
//! let mut agent = RuleBasedAgent::new(&env);
//! let mut obs = [0.0f32; POLICY_OBS_LEN];
//! loop {
//!     let action = agent.act(&env);
//!     let r = env.step(action);
//!     env.write_policy_obs(&mut obs).unwrap();
//!     if r.done || r.truncated { break; }
//! }
//! ```

/// The rule-based driving agent.
pub mod agent;
/// Environment configuration and reward weights.
pub mod config;
/// Conflict zones between pairs of paths.
pub mod conflict;
/// A trajectory digest anyone can recompute (FNV-1a over documented bytes).
pub mod digest;
/// The environment: reset, step, phases.
pub mod env;
/// Simulator errors.
pub mod error;
/// Episode loops behind the `sim` commands.
pub mod eval;
/// Events, step results and actions.
pub mod events;
/// Math aliases and the deterministic RNG.
pub mod math;
/// Observations: policy vector and BEV mask.
pub mod obs;
/// Drawing a task to an RGB image.
pub mod render;
/// Rewards: the paper's equations (3) and (4).
pub mod reward;
/// Road networks and paths.
pub mod road;
/// Head-on standoffs, and the rule-based agent backing out of them.
mod standoff;
/// The five tasks.
pub mod tasks;
/// Surrounding traffic.
pub mod traffic;
/// The ego vehicle and its controllers.
pub mod vehicle;

/// Version of the simulated dynamics (traffic and rule-based agent behaviour, rewards'
/// meaning): raised whenever a change makes the same seed and actions give another
/// trajectory, so that stored training results made under older dynamics are recognised
/// as stale. 2: surrounding vehicles keep the box clear, the agent knows who waits for it.
/// 3: drivers react to the ego after 0.5–1 s and yield only when they can stop comfortably
/// (otherwise brake hard only when a crash is otherwise certain), per-task step limits,
/// a denser DETOUR stream, one vehicle fewer per junction scenario, and the agent counts on
/// drivers who will see it in time and judges each zone by its own times.
pub const DYNAMICS_VERSION: u32 = 3;

pub use agent::{AgentParams, RuleBasedAgent};
pub use config::{EnvConfig, RewardConfig};
pub use env::{Env, Phase, VehicleView};
pub use error::SimError;
pub use events::{Action, Command, Events, StepResult};
pub use obs::{BEV_CHANNELS, BEV_LEN, BEV_SIZE, K_NEAREST, POLICY_OBS_LEN};
pub use tasks::{Task, UnknownTask};
