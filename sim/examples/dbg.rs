use sim::{Env, EnvConfig, Events, Task};
fn main() {
    let task: Task = std::env::args().nth(1).unwrap().parse().unwrap();
    let ep: usize = std::env::args().nth(2).and_then(|s| s.parse().ok()).unwrap_or(0);
    let ret: bool = std::env::args().nth(3).is_some();
    let mut env = Env::new(task, EnvConfig::default());
    let i = ep % env.num_initial_states();
    env.reset(i, sim::math::mix_seed(&[1, ep as u64])).unwrap();
    let mut phase_ret = false;
    for t in 0..2000 {
        let a = env.rule_based_action();
        let r = env.step(a);
        let (s, l) = env.ego_progress();
        if t % 20 == 0 || r.done || r.truncated {
            println!("t {t} s {s:.1}/{l:.1} v {:.2} a {a:?} ev {:?} pos {:?} npcs {:?}", env.ego_speed(), r.events, env.ego_pose().0, env.traffic().map(|v| (v.route, v.s as i32, (v.speed*10.0) as i32)).collect::<Vec<_>>());
        }
        if r.done && !phase_ret && ret && r.events.contains(Events::GOAL) {
            env.begin_return((i + 3) % env.num_initial_states()).unwrap();
            phase_ret = true;
            println!("--- return");
            continue;
        }
        if r.done || r.truncated { break; }
    }
}
