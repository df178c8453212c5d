//! Abort probe: a forward policy drives random high-level actions for K steps and is then
//! aborted — the rule-based agent takes over at once and drives on to the goal, the way
//! back of `ours` after a novelty abort. Per task and K: how often that drive collided
//! within 10 steps (the abort came too late), collided later, ran out of its step budget
//! (stuck: a manual reset in training), or arrived.
//!
//! `cargo run --release -p sim --example abort_probe -- 80` (episodes per task and K)
use sim::eval::{Outcome, drive_phase};
use sim::{Action, Env, EnvConfig, Events, Task};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let episodes: u64 = match std::env::args().nth(1) {
        Some(s) => s.parse()?,
        None => 80,
    };
    println!("task        abort-at  fwd ended | agent: collided<=10 collided stuck ok");
    for task in Task::ALL {
        for k in [30u32, 60, 100, 150, 200] {
            let cfg = EnvConfig {
                max_steps: Some(600),
                ..EnvConfig::default()
            };
            let mut env = Env::new(task, cfg);
            let n = env.num_initial_states();
            let (mut ended, mut early, mut late, mut stuck, mut ok) = (0, 0, 0, 0, 0);
            for ep in 0..episodes {
                env.reset(ep as usize % n, ep)?;
                let mut x = ep.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
                let mut finished = false;
                while env.steps_in_phase() < k {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    let a = Action::ALL[(x % 3) as usize];
                    let r = env.step(a);
                    if r.events.contains(Events::COLLISION)
                        || r.events.contains(Events::GOAL)
                        || r.truncated
                    {
                        finished = true;
                        break;
                    }
                }
                if finished {
                    ended += 1;
                    continue;
                }
                env.continue_to_goal();
                let mut steps = 0;
                match drive_phase(&mut env, &mut steps) {
                    Outcome::Done => ok += 1,
                    Outcome::Collision if steps <= 10 => early += 1,
                    Outcome::Collision => late += 1,
                    Outcome::Timeout => stuck += 1,
                }
            }
            println!(
                "{:<11} {k:>8}  {ended:>9} | {early:>19} {late:>8} {stuck:>5} {ok:>3}",
                task.name()
            );
        }
    }
    Ok(())
}
