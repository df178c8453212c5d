//! The rule-based agent backing out of a head-on standoff (`EnvConfig::agent_backs_up`).
//!
//! The hand-overs are those of `sim/examples/abort_probe.rs`: random high-level actions for
//! 100 steps on DETOUR, then the agent drives on to the goal. From these three the car stood
//! with its nose in the oncoming lane and a driver stopped in front of it; the agent alone
//! waits there until the step budget runs out.

use sim::eval::{Outcome, drive_phase};
use sim::{Action, Command, Env, EnvConfig, Events, RuleBasedAgent, SimError, Task};

/// DETOUR after episode `ep`'s 100 random forward steps (the probe's draws), handed over.
fn handed_over(ep: u64, backs_up: bool) -> Result<Env, SimError> {
    let env = handed_over_on(Task::Detour, ep, backs_up)?;
    Ok(env.unwrap_or_else(|| panic!("episode {ep}: the forward drive ended early")))
}

/// `task` after episode `ep`'s 100 random forward steps, handed over; `None` if the forward
/// drive ended before.
fn handed_over_on(task: Task, ep: u64, backs_up: bool) -> Result<Option<Env>, SimError> {
    let cfg = EnvConfig {
        agent_backs_up: backs_up,
        ..EnvConfig::default()
    };
    let mut env = Env::new(task, cfg);
    env.reset(ep as usize % env.num_initial_states(), ep)?;
    let mut x = ep.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    while env.steps_in_phase() < 100 {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        let r = env.step(Action::ALL[(x % 3) as usize]);
        if r.events.contains(Events::COLLISION) || r.done || r.truncated {
            return Ok(None);
        }
    }
    env.continue_to_goal();
    Ok(Some(env))
}

const STANDOFFS: [u64; 3] = [16, 104, 193];

#[test]
fn without_backing_up_a_head_on_standoff_lasts_until_the_budget_runs_out() {
    for ep in STANDOFFS {
        let mut env = handed_over(ep, false).unwrap();
        let mut steps = 0;
        assert_eq!(
            drive_phase(&mut env, &mut steps),
            Outcome::Timeout,
            "episode {ep}"
        );
    }
}

#[test]
fn the_agent_backs_out_of_a_head_on_standoff_and_reaches_the_goal() {
    for ep in STANDOFFS {
        let mut env = handed_over(ep, true).unwrap();
        let mut agent = RuleBasedAgent::new(&env);
        let (mut backing, mut backed, mut min_v) = (0, 0.0f32, 0.0f32);
        let outcome = loop {
            let c = agent.act(&env);
            let s0 = env.ego_progress().0;
            let r = env.step(c);
            if c == Command::BackUp {
                backing += 1;
                backed += s0 - env.ego_progress().0;
            }
            min_v = min_v.min(env.ego_speed());
            if r.events.contains(Events::COLLISION) {
                break Outcome::Collision;
            }
            if r.done {
                break Outcome::Done;
            }
            if r.truncated {
                break Outcome::Timeout;
            }
        };
        assert_eq!(outcome, Outcome::Done, "episode {ep}");
        assert!(backing > 0, "episode {ep}: it backed up");
        assert!(
            (-1.01..-0.5).contains(&min_v),
            "episode {ep}: reversing at a walking pace ({min_v} m/s)"
        );
        assert!(
            backed > 0.5 && backed < 15.0,
            "episode {ep}: backed up {backed} m along its route"
        );
    }
}

#[test]
fn the_agent_backs_up_only_when_configured_to() {
    // The same standoff, driven to its end by the agent without the option: never a
    // backing-up command.
    let mut env = handed_over(STANDOFFS[0], false).unwrap();
    let mut agent = RuleBasedAgent::new(&env);
    for _ in 0..1500 {
        let c = agent.act(&env);
        assert!(c.action().is_some(), "{c:?}");
        let r = env.step(c);
        if r.done || r.truncated {
            break;
        }
    }
    assert!(env.ego_speed() >= 0.0);
}

#[test]
fn command_codes_round_trip() {
    for c in Action::ALL
        .into_iter()
        .map(Command::from)
        .chain([Command::BackUp])
    {
        assert_eq!(Command::from_code(c.code()), Some(c));
    }
    assert_eq!(Command::BackUp.code(), 3);
    assert_eq!(Command::from_code(4), None);
    assert_eq!(Command::BackUp.action(), None);
}

#[test]
fn backing_up_changes_nothing_on_a_task_without_an_oncoming_zone() {
    // What lets `reproduce` keep such a task's runs whatever `agent-backs-up` says.
    for task in Task::ALL {
        let env = Env::new(task, EnvConfig::default());
        assert_eq!(
            env.has_oncoming_zones(),
            matches!(task, Task::Detour | Task::FiveWay),
            "{task}"
        );
        if env.has_oncoming_zones() {
            continue;
        }
        for ep in 0..6 {
            let (Some(mut a), Some(mut b)) = (
                handed_over_on(task, ep, false).unwrap(),
                handed_over_on(task, ep, true).unwrap(),
            ) else {
                continue;
            };
            let (mut sa, mut sb) = (0, 0);
            let oa = drive_phase(&mut a, &mut sa);
            let ob = drive_phase(&mut b, &mut sb);
            assert_eq!((oa, sa), (ob, sb), "{task} episode {ep}");
            assert_eq!(a.state_digest(), b.state_digest(), "{task} episode {ep}");
        }
    }
}
