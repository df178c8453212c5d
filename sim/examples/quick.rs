use sim::eval::{AgentKind, drive, roundtrip};
use sim::{EnvConfig, Task};
fn main() {
    let n: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(40);
    for t in Task::ALL {
        for a in [AgentKind::RuleBased, AgentKind::AlwaysGo] {
            let r = drive(t, a, n, 1, EnvConfig::default()).unwrap();
            println!("{t:11} {a:11} succ {:3} coll {:3} to {:3} avg {:.0}", r.successes, r.collisions, r.timeouts, r.steps as f64 / n as f64);
        }
        let r = roundtrip(t, n / 2, 1, EnvConfig::default()).unwrap();
        println!("{t:11} roundtrip trips {} goal {} ret {} coll {}", r.trips, r.reached_goal, r.returned, r.collisions);
    }
}
