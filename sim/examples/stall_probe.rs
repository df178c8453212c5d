//! Stall probe: a forward policy that drives for K steps and then stands still until its
//! episode times out (as a policy that has learned to wait does), after which the
//! rule-based agent drives on to the goal — the way back of `ours` and `ours-wo-curr`.
//! Per task and K: how the forward phase ended, and how often the drive to the goal
//! collided or ran out of its step budget (a manual reset in training). Traffic queued
//! around a car stopped in a junction must not lock itself or that car up.
//!
//! `cargo run --release -p sim --example stall_probe -- 80` (episodes per task and K)
use sim::eval::{Outcome, drive_phase};
use sim::{Action, Env, EnvConfig, Events, Task};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let episodes: u64 = match std::env::args().nth(1) {
        Some(s) => s.parse()?,
        None => 80,
    };
    println!("task        go-steps  fwd: collided goal timeout | to goal: collided stuck ok");
    for task in Task::ALL {
        for k in [0u32, 40, 60, 80] {
            let cfg = EnvConfig {
                max_steps: Some(600),
                ..EnvConfig::default()
            };
            let mut env = Env::new(task, cfg);
            let n = env.num_initial_states();
            let (mut f_coll, mut f_goal, mut f_to) = (0, 0, 0);
            let (mut r_coll, mut r_stuck, mut r_ok) = (0, 0, 0);
            for ep in 0..episodes {
                env.reset(ep as usize % n, ep)?;
                let timed_out = loop {
                    let a = if env.steps_in_phase() < k {
                        Action::Go
                    } else {
                        Action::Stop
                    };
                    let r = env.step(a);
                    if r.events.contains(Events::COLLISION) {
                        f_coll += 1;
                        break false;
                    }
                    if r.events.contains(Events::GOAL) {
                        f_goal += 1;
                        break false;
                    }
                    if r.truncated {
                        f_to += 1;
                        break true;
                    }
                };
                if !timed_out {
                    continue;
                }
                env.continue_to_goal();
                match drive_phase(&mut env, &mut 0) {
                    Outcome::Done => r_ok += 1,
                    Outcome::Collision => r_coll += 1,
                    Outcome::Timeout => r_stuck += 1,
                }
            }
            println!(
                "{:<11} {k:>8}  {f_coll:>13} {f_goal:>4} {f_to:>7} | {r_coll:>17} {r_stuck:>5} {r_ok:>2}",
                task.name()
            );
        }
    }
    Ok(())
}
