use sim::eval::{AgentKind};
use sim::{Env, EnvConfig, Events, Task};
fn main() {
    let task: Task = std::env::args().nth(1).unwrap().parse().unwrap();
    let n: usize = std::env::args().nth(2).and_then(|s| s.parse().ok()).unwrap_or(100);
    let _ = AgentKind::RuleBased;
    let mut env = Env::new(task, EnvConfig::default());
    let mut steps = 0u64;
    for ep in 0..n {
        let i = ep % env.num_initial_states();
        env.reset(i, sim::math::mix_seed(&[1, ep as u64])).unwrap();
        loop {
            let a = env.rule_based_action();
            let r = env.step(a);
            steps += 1;
            if r.done || r.truncated {
                if !r.events.contains(Events::GOAL) { for v in env.traffic() { if (v.centre - env.ego_pose().0).norm() < 80.0 { println!("   npc {:?}", v); } } }
                if !r.events.contains(Events::GOAL) { println!("ep {ep} init {i} {:?} t {} s {:?} v {:.2} pos {:?}", r.events, env.steps_in_phase(), env.ego_progress(), env.ego_speed(), env.ego_pose().0); }
                break;
            }
        }
    }
    println!("avg steps {}", steps / n as u64);
}
