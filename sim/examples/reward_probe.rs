//! Reward probe: per task and fixed agent (rule-based, random, always go / stop / crawl),
//! outcome rates, unsafe-distance and centre-line steps per episode, and the mean return
//! and discounted return (γ from `GAMMA`, default 0.99, Table I's) under reward weights given as
//! `W=goal,centre-line,collision,survive,speed[,unsafe-distance]` (default: `RewardConfig`'s,
//! speed term in DETOUR too; without the sixth weight a close pass costs as much as a
//! collision, eq. (4)'s single λc). A reward under which the rule-based agent does not
//! clearly beat standing still and always-go cannot teach SAC to drive safely.
//!
//! `W=10,0.1,50,0.05,0.2,1 TASK=detour cargo run --release -p sim --example reward_probe -- 600`
use sim::math::{Rng, mix_seed};
use sim::{Action, Env, EnvConfig, Events, RewardConfig, Task};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let max_steps: u32 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(600);
    let eps = 200;
    let d = RewardConfig::default();
    let w: Vec<f64> = match std::env::var("W") {
        Ok(s) => s
            .split(',')
            .map(|x| x.parse::<f64>())
            .collect::<Result<_, _>>()?,
        Err(_) => [
            d.goal,
            d.centre_line,
            d.collision,
            d.survive,
            d.speed,
            d.unsafe_distance,
        ]
        .iter()
        .map(|&x| x as f64)
        .collect(),
    };
    let (wg, wp, wc, ws, wv, wu) = match w[..] {
        [g, p, c, s, v] => (g, p, c, s, v, c),
        [g, p, c, s, v, u] => (g, p, c, s, v, u),
        _ => return Err("W needs five or six comma-separated weights".into()),
    };
    let only: Option<String> = std::env::var("TASK").ok();
    let gamma: f64 = match std::env::var("GAMMA") {
        Ok(s) => s.parse()?,
        Err(_) => 0.99,
    };
    for task in Task::ALL {
        if let Some(o) = &only
            && o != task.name()
        {
            continue;
        }
        let wg = if task.is_detour() { wg } else { 0.0 };
        let wp = if task.is_detour() { wp } else { 0.0 };
        let cfg = EnvConfig {
            max_steps: Some(max_steps),
            ..EnvConfig::default()
        };
        for agent in ["rule", "random", "go", "stop", "crawl"] {
            let mut env = Env::new(task, cfg.clone());
            let mut rule_based = sim::RuleBasedAgent::new(&env);
            let mut rng = Rng::new(mix_seed(&[1, 0xa9e7]));
            let (mut succ, mut coll, mut to, mut steps, mut unsafe_, mut cl) =
                (0, 0, 0, 0u64, 0u64, 0u64);
            let (mut ret, mut dret) = (0.0f64, 0.0f64);
            let mut okst: Vec<u32> = Vec::new();
            for ep in 0..eps {
                let i = ep % env.num_initial_states();
                env.reset(i, mix_seed(&[1, ep as u64]))?;
                let mut g = 1.0f64;
                loop {
                    let a = match agent {
                        "rule" => rule_based.act(&env),
                        "random" => Action::ALL[rng.below(Action::COUNT)].into(),
                        "go" => Action::Go.into(),
                        "crawl" => Action::Crawl.into(),
                        _ => Action::Stop.into(),
                    };
                    let r = env.step(a);
                    steps += 1;
                    let ev = r.events;
                    let c = if ev.contains(Events::COLLISION) {
                        wc
                    } else if ev.contains(Events::UNSAFE_DISTANCE) {
                        wu
                    } else {
                        0.0
                    };
                    let surv = if r.done { 0.0 } else { 1.0 };
                    let gl = if ev.contains(Events::GOAL) { 1.0 } else { 0.0 };
                    let p = if ev.contains(Events::CENTRE_LINE) {
                        1.0
                    } else {
                        0.0
                    };
                    let vv = env.ego_speed() as f64 / env.spec().v_limit as f64;
                    let rew = wg * gl - wp * p - c - ws * surv + wv * vv;
                    ret += rew;
                    dret += g * rew;
                    g *= gamma;
                    if r.events.contains(Events::UNSAFE_DISTANCE) {
                        unsafe_ += 1;
                    }
                    if r.events.contains(Events::CENTRE_LINE) {
                        cl += 1;
                    }
                    if r.done || r.truncated {
                        if r.events.contains(Events::GOAL) {
                            okst.push(env.steps_in_phase());
                        }
                        if r.events.contains(Events::COLLISION) {
                            coll += 1
                        } else if r.events.contains(Events::GOAL) {
                            succ += 1
                        } else {
                            to += 1
                        }
                        break;
                    }
                }
            }
            let n = eps as f64;
            okst.sort();
            let pc = |q: f64| {
                okst.get(((okst.len() as f64 - 1.0) * q) as usize)
                    .copied()
                    .unwrap_or(0)
            };
            println!(
                "{:10} {:6} SR {:.2} coll {:.2} to {:.2} steps {:6.1} ret {:7.2} dret {:7.2} unsafe/ep {:5.1} cl/ep {:5.1} succ-steps p50 {} p90 {} max {}",
                task.name(),
                agent,
                succ as f64 / n,
                coll as f64 / n,
                to as f64 / n,
                steps as f64 / n,
                ret / n,
                dret / n,
                unsafe_ as f64 / n,
                cl as f64 / n,
                pc(0.5),
                pc(0.9),
                pc(1.0)
            );
        }
    }
    Ok(())
}
