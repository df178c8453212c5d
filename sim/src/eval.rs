//! Episode loops behind the `sim` commands: driving many episodes with a fixed agent, and
//! round trips of the rule-based agent without teleports.

use crate::agent::RuleBasedAgent;
use crate::config::EnvConfig;
use crate::digest::TrajectoryDigest;
use crate::env::Env;
use crate::error::SimError;
use crate::events::{Action, Events};
use crate::math::{Rng, mix_seed};
use crate::obs::POLICY_OBS_LEN;
use crate::tasks::Task;
use serde::Serialize;
use std::fmt;
use std::str::FromStr;

/// A fixed driving agent for `sim drive`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AgentKind {
    /// The rule-based driving agent.
    RuleBased,
    /// Always `go`.
    AlwaysGo,
    /// Always `stop`.
    AlwaysStop,
    /// Uniformly random actions.
    Random,
}

impl AgentKind {
    /// Command-line name.
    pub fn name(self) -> &'static str {
        match self {
            AgentKind::RuleBased => "rule-based",
            AgentKind::AlwaysGo => "always-go",
            AgentKind::AlwaysStop => "always-stop",
            AgentKind::Random => "random",
        }
    }
}

impl fmt::Display for AgentKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Error for an unknown agent name.
#[derive(Debug, thiserror::Error)]
#[error("unknown agent '{0}' (expected one of: rule-based, always-go, always-stop, random)")]
pub struct UnknownAgent(pub String);

impl FromStr for AgentKind {
    type Err = UnknownAgent;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        [
            AgentKind::RuleBased,
            AgentKind::AlwaysGo,
            AgentKind::AlwaysStop,
            AgentKind::Random,
        ]
        .into_iter()
        .find(|a| a.name() == s)
        .ok_or_else(|| UnknownAgent(s.to_owned()))
    }
}

/// Outcome counts of `sim drive` (wall-clock rates are the caller's).
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct DriveReport {
    /// Task name.
    pub task: String,
    /// Agent name.
    pub agent: String,
    /// Episodes driven.
    pub episodes: usize,
    /// The forward step limit the episodes ran under ([`Env::step_limit`]).
    pub step_limit: u32,
    /// Episodes that reached the goal.
    pub successes: usize,
    /// Episodes that ended in a collision.
    pub collisions: usize,
    /// Episodes that hit the step limit.
    pub timeouts: usize,
    /// Total steps.
    pub steps: u64,
    /// [`TrajectoryDigest`] of every step of every episode (action, reward, events, end
    /// flags, policy vector), for comparing a binding's trajectory with this loop's.
    pub digest: u64,
}

/// Drives `episodes` episodes, initial states in turn, each reset with its own seed:
/// episode `k` starts from initial state `k % n` with seed `mix_seed(&[seed, k])`.
pub fn drive(
    task: Task,
    agent: AgentKind,
    episodes: usize,
    seed: u64,
    cfg: EnvConfig,
) -> Result<DriveReport, SimError> {
    let mut env = Env::new(task, cfg);
    let mut rng = Rng::new(mix_seed(&[seed, 0xa9e7]));
    let mut rep = DriveReport {
        task: task.name().into(),
        agent: agent.name().into(),
        episodes,
        step_limit: env.step_limit(),
        ..Default::default()
    };
    let mut digest = TrajectoryDigest::new();
    let mut obs = [0.0f32; POLICY_OBS_LEN];
    let mut rule_based = RuleBasedAgent::new(&env);
    for ep in 0..episodes {
        let i = ep % env.num_initial_states();
        env.reset(i, mix_seed(&[seed, ep as u64]))?;
        loop {
            let a = match agent {
                AgentKind::RuleBased => rule_based.act(&env),
                AgentKind::AlwaysGo => Action::Go.into(),
                AgentKind::AlwaysStop => Action::Stop.into(),
                AgentKind::Random => Action::ALL[rng.below(Action::COUNT)].into(),
            };
            let r = env.step(a);
            rep.steps += 1;
            env.write_policy_obs(&mut obs)?;
            digest.push(a, &r, &obs);
            if r.done || r.truncated {
                if r.events.contains(Events::COLLISION) {
                    rep.collisions += 1;
                } else if r.events.is_success() {
                    rep.successes += 1;
                } else {
                    rep.timeouts += 1;
                }
                break;
            }
        }
    }
    rep.digest = digest.value();
    Ok(rep)
}

/// Outcome counts of `sim roundtrip`.
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct RoundtripReport {
    /// Task name.
    pub task: String,
    /// Round trips attempted.
    pub trips: usize,
    /// Trips that reached the goal.
    pub reached_goal: usize,
    /// Trips that then arrived at the drawn initial state.
    pub returned: usize,
    /// Collisions (each followed by a teleport to a drawn initial state).
    pub collisions: usize,
    /// Total steps.
    pub steps: u64,
}

/// The rule-based agent drives initial state → goal → a uniformly drawn next initial
/// state, `trips` times, teleporting only after a failure.
pub fn roundtrip(
    task: Task,
    trips: usize,
    seed: u64,
    cfg: EnvConfig,
) -> Result<RoundtripReport, SimError> {
    let mut env = Env::new(task, cfg);
    let mut rng = Rng::new(mix_seed(&[seed, 0x7e7]));
    let n = env.num_initial_states();
    let mut rep = RoundtripReport {
        task: task.name().into(),
        trips,
        ..Default::default()
    };
    let mut i = rng.below(n);
    env.reset(i, mix_seed(&[seed, 0]))?;
    for trip in 0..trips {
        let ep_seed = mix_seed(&[seed, trip as u64 + 1]);
        if trip > 0 {
            env.begin_episode(i, ep_seed)?;
        }
        let goal = drive_phase(&mut env, &mut rep.steps);
        let next = rng.below(n);
        if goal != Outcome::Done {
            if goal == Outcome::Collision {
                rep.collisions += 1;
            }
            env.reset(next, ep_seed)?;
            i = next;
            continue;
        }
        rep.reached_goal += 1;
        env.begin_return(next)?;
        match drive_phase(&mut env, &mut rep.steps) {
            Outcome::Done => rep.returned += 1,
            Outcome::Collision => {
                rep.collisions += 1;
                env.reset(next, ep_seed)?;
            }
            Outcome::Timeout => env.reset(next, ep_seed)?,
        }
        i = next;
    }
    Ok(rep)
}

/// How a phase driven by the rule-based agent ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// It reached the phase's target (the goal, or the initial state of a return drive).
    Done,
    /// It collided.
    Collision,
    /// The phase's step budget ran out.
    Timeout,
}

/// Lets a rule-based agent (a fresh one: it has committed to nothing yet) drive the current
/// phase to its end; adds the steps to `steps`.
pub fn drive_phase(env: &mut Env, steps: &mut u64) -> Outcome {
    let mut agent = RuleBasedAgent::new(env);
    loop {
        let a = agent.act(env);
        let r = env.step(a);
        *steps += 1;
        if r.events.contains(Events::COLLISION) {
            return Outcome::Collision;
        }
        if r.done {
            return Outcome::Done;
        }
        if r.truncated {
            return Outcome::Timeout;
        }
    }
}

/// Whether some driver gets from `env`'s state to the end of its phase without a collision:
/// one of `go`, `crawl` or `stop`, held for 5, 10, 20 or 40 steps, then the rule-based
/// agent. A hand-over state from which none of these twelve drivers arrives is *doomed*:
/// the abort came too late for any driver we can name, not just for the rule-based agent.
/// Works on clones; `env` is left as it is.
pub fn escapable(env: &Env) -> bool {
    Action::ALL.iter().any(|&a| {
        [5, 10, 20, 40].iter().any(|&hold| {
            let mut e = env.clone();
            for _ in 0..hold {
                let r = e.step(a);
                if r.events.contains(Events::COLLISION) {
                    return false;
                }
                if r.done {
                    return true;
                }
                if r.truncated {
                    return false;
                }
            }
            let mut steps = 0;
            drive_phase(&mut e, &mut steps) == Outcome::Done
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fresh_start_is_escapable_and_the_step_before_a_crash_at_speed_often_is_not() {
        let (mut doomed, mut crashes, mut early_escapes) = (0, 0, 0);
        for seed in 0..40u64 {
            let mut env = Env::new(Task::FourWay, EnvConfig::default());
            env.reset(seed as usize % env.num_initial_states(), seed)
                .unwrap();
            let start = env.clone();
            let mut e = env.clone();
            let mut steps = 0;
            if drive_phase(&mut e, &mut steps) == Outcome::Done {
                assert!(
                    escapable(&start),
                    "seed {seed}: the rule-based agent arrives"
                );
            }
            // Always `go`: the state one step before the collision, at speed.
            let mut history = Vec::new();
            for _ in 0..2_000 {
                let before = env.clone();
                history.push(before.clone());
                let r = env.step(Action::Go);
                if r.events.contains(Events::COLLISION) {
                    crashes += 1;
                    // Three seconds before, stopping was still an option.
                    if let Some(early) = history.len().checked_sub(31).map(|k| &history[k]) {
                        early_escapes += usize::from(escapable(early));
                    }
                    let pose = before.ego_pose();
                    doomed += usize::from(!escapable(&before));
                    // `escapable` drives clones: the state it judged is untouched.
                    assert_eq!(format!("{pose:?}"), format!("{:?}", before.ego_pose()));
                    break;
                }
                if r.done || r.truncated {
                    break;
                }
            }
        }
        eprintln!("{doomed} of {crashes} doomed; {early_escapes} escapable 3 s before");
        assert!(crashes >= 5, "{crashes} crashes of always-go");
        assert!(
            doomed * 10 >= crashes * 9,
            "{doomed} of {crashes} states one step before a crash doomed"
        );
        assert!(
            early_escapes * 2 >= crashes,
            "{early_escapes} of {crashes} states 3 s before a crash escapable"
        );
    }
}
