//! Abort probe: a forward policy drives random high-level actions for K steps and is then
//! aborted — the rule-based agent takes over at once and drives on to the goal, the way
//! back of `ours` after a novelty abort. Per task and K: how often that drive collided
//! within 10 steps (the abort came too late), collided later, ran out of its step budget
//! (a standoff or a wait too long: a manual reset in training), or arrived.
//!
//! Every failure is also checked for whether any driver could have avoided it from the
//! hand-over state (`sim::eval::escapable`): it is *doomed* when none of 12 alternatives —
//! `go`, `crawl` or `stop` held for 5, 10, 20 or 40 steps, then the rule-based agent —
//! reaches the goal without a collision. The rest are the agent's own failures.
//!
//! `cargo run --release -p sim --example abort_probe -- 400` (episodes per task and K).
//! `FORWARD=rush` draws the forward actions from `go` and `crawl` only (a policy that has
//! learned to make progress but not to wait: the hand-overs a learned policy gives the
//! agent); `TASKS=detour,four-way` limits the tasks; `BACK_UP=1` lets the agent back out of
//! head-on standoffs (`EnvConfig::agent_backs_up`, for the drive and the escape check alike).
use sim::eval::{Outcome, drive_phase, escapable};
use sim::{Action, Env, EnvConfig, Events, Task};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let episodes: u64 = match std::env::args().nth(1) {
        Some(s) => s.parse()?,
        None => 400,
    };
    let rush = match std::env::var("FORWARD").as_deref() {
        Ok("rush") => true,
        Ok("random") | Err(_) => false,
        Ok(other) => return Err(format!("FORWARD={other}: expected random or rush").into()),
    };
    let tasks: Vec<Task> = match std::env::var("TASKS") {
        Ok(list) => list
            .split(',')
            .map(|t| t.parse::<Task>().map_err(|e| format!("TASKS: {e}")))
            .collect::<Result<_, _>>()?,
        Err(_) => Task::ALL.to_vec(),
    };
    let backs_up = match std::env::var("BACK_UP").as_deref() {
        Ok("1") => true,
        Ok("0") | Err(_) => false,
        Ok(other) => return Err(format!("BACK_UP={other}: expected 0 or 1").into()),
    };
    let cfg = EnvConfig {
        agent_backs_up: backs_up,
        ..EnvConfig::default()
    };
    println!(
        "task        abort-at  handed | collided<=10 (doomed) collided (doomed) stuck (doomed)  ok"
    );
    for task in tasks {
        for k in [30u32, 60, 100, 150, 200] {
            let mut env = Env::new(task, cfg.clone());
            let n = env.num_initial_states();
            let mut handed = 0;
            let mut fails = [[0u32; 2]; 3];
            let mut ok = 0;
            for ep in 0..episodes {
                env.reset(ep as usize % n, ep)?;
                let mut x = ep.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
                let mut finished = false;
                while env.steps_in_phase() < k {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    let a = Action::ALL[(x % if rush { 2 } else { 3 }) as usize];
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
                    continue;
                }
                handed += 1;
                env.continue_to_goal();
                let at_handover = env.clone();
                let mut steps = 0;
                let kind = match drive_phase(&mut env, &mut steps) {
                    Outcome::Done => {
                        ok += 1;
                        continue;
                    }
                    Outcome::Collision if steps <= 10 => 0,
                    Outcome::Collision => 1,
                    Outcome::Timeout => 2,
                };
                fails[kind][usize::from(!escapable(&at_handover))] += 1;
            }
            let cell = |f: [u32; 2]| format!("{:>4} ({:>4})", f[0] + f[1], f[1]);
            println!(
                "{:<11} {k:>8}  {handed:>6} | {:>21} {:>17} {:>14} {ok:>4}",
                task.name(),
                cell(fails[0]),
                cell(fails[1]),
                cell(fails[2]),
            );
        }
    }
    Ok(())
}
