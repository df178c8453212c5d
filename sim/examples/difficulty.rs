//! How hard each task is for a driver that does not know how to drive, against the
//! rule-based agent: per task, success / collision / time-out rates and the steps of the
//! successes (10th, 50th, 90th, 99th percentile and the longest) for random high-level actions and for the
//! rule-based agent, at the task's step limit or at an override.
//!
//! `cargo run --release -p sim --example difficulty -- [EPISODES] [SEED] [STEP_LIMIT]`

use sim::eval::AgentKind;
use sim::math::{Rng, mix_seed};
use sim::{Action, Env, EnvConfig, Events, Task};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let episodes: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(300);
    let seed: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1);
    let limit: Option<u32> = args.get(3).and_then(|s| s.parse().ok());
    println!(
        "{:<11} {:<10} {:>5} {:>6} {:>6} {:>6} {:>25}",
        "task", "agent", "limit", "SR", "coll", "t/o", "steps p10/50/90/99/max"
    );
    for task in Task::ALL {
        for agent in [AgentKind::Random, AgentKind::RuleBased] {
            let cfg = EnvConfig {
                max_steps: limit,
                ..EnvConfig::default()
            };
            let mut env = Env::new(task, cfg);
            let mut rule_based = sim::RuleBasedAgent::new(&env);
            let mut rng = Rng::new(mix_seed(&[seed, 0xa9e7]));
            let (mut ok, mut coll, mut to) = (0, 0, 0);
            let mut steps = Vec::new();
            for ep in 0..episodes {
                env.reset(ep % env.num_initial_states(), mix_seed(&[seed, ep as u64]))
                    .unwrap_or_default();
                let mut n = 0u32;
                loop {
                    let a = match agent {
                        AgentKind::Random => Action::ALL[rng.below(Action::COUNT)].into(),
                        _ => rule_based.act(&env),
                    };
                    let r = env.step(a);
                    n += 1;
                    if r.done || r.truncated {
                        if r.events.contains(Events::COLLISION) {
                            coll += 1;
                        } else if r.events.is_success() {
                            ok += 1;
                            steps.push(n);
                        } else {
                            to += 1;
                        }
                        break;
                    }
                }
            }
            steps.sort_unstable();
            let q = |p: f64| {
                steps
                    .get(((steps.len() as f64 - 1.0) * p).round() as usize)
                    .copied()
                    .unwrap_or(0)
            };
            let n = episodes as f64;
            println!(
                "{:<11} {:<10} {:>5} {:>6.3} {:>6.3} {:>6.3} {:>5}/{:>4}/{:>4}/{:>4}/{:>4}",
                task.name(),
                agent.name(),
                env.step_limit(),
                ok as f64 / n,
                coll as f64 / n,
                to as f64 / n,
                q(0.1),
                q(0.5),
                q(0.9),
                q(0.99),
                q(1.0)
            );
        }
    }
}
