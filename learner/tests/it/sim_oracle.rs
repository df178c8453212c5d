//! SAC with external resets (the paper's "Oracle" setting), in process, on the simulator:
//! the evaluation success rate must rise well above the random agent's.
//!
//! Settings chosen to make this reliable within about a minute in a debug build: the THREE-WAY
//! task without traffic and with a 250-step time limit (the random agent, which averages ~330
//! steps to the goal, almost always times out), a 256-wide network, batch 64, γ 0.95, τ 0.01,
//! one gradient step per two environment steps, and a temperature of 0.05 scaled to the task's
//! rewards. Set `LEARNER_SIM_TRACE=1` to print the success rate every 2000 steps.

use learner::{InferencePolicy, Rng, Trainer, TrainerConfig, Transition};
use sim::{Action, Env, EnvConfig, Events, POLICY_OBS_LEN, Task};

const TASK: Task = Task::ThreeWay;
const MAX_STEPS: u32 = 250;
const HIDDEN: usize = 256;
/// No surrounding traffic: with it, the policy's success rate after this short a run
/// swings between 0.1 and 0.7 from one evaluation to the next (measured), too unstable for a
/// test; the learning signal checked here is "drive to the goal instead of dawdling".
const TRAFFIC: f32 = 0.0;

fn env_config() -> EnvConfig {
    EnvConfig {
        max_steps: Some(MAX_STEPS),
        traffic: sim::traffic::TrafficConfig {
            scale: TRAFFIC,
            ..Default::default()
        },
        ..EnvConfig::default()
    }
}

/// Success rate over `episodes` evaluation episodes (fixed seeds, initial states in turn).
fn success_rate(env: &mut Env, episodes: usize, mut act: impl FnMut(&[f32]) -> usize) -> f64 {
    let mut obs = vec![0.0f32; POLICY_OBS_LEN];
    let mut ok = 0;
    for ep in 0..episodes {
        let i = ep % env.num_initial_states();
        if env.reset(i, 1_000_000 + ep as u64).is_err() {
            continue;
        }
        loop {
            if env.write_policy_obs(&mut obs).is_err() {
                break;
            }
            let a = Action::from_index(act(&obs)).unwrap_or(Action::Stop);
            let r = env.step(a);
            if r.done || r.truncated {
                if r.events.contains(Events::GOAL) && !r.events.contains(Events::COLLISION) {
                    ok += 1;
                }
                break;
            }
        }
    }
    ok as f64 / episodes as f64
}

/// Guards the learner end to end on the real task: replay, termination vs truncation from the
/// simulator's flags, updates and policy export must together produce a policy that drives.
#[test]
fn oracle_sac_beats_random_on_the_simulator() -> Result<(), Box<dyn std::error::Error>> {
    let mut env = Env::new(TASK, env_config());
    let mut rng = Rng::new(99);
    let random_sr = success_rate(&mut env, 40, |_| rng.below(3) as usize);

    let mut cfg = TrainerConfig::default();
    cfg.sac.net.obs_dim = POLICY_OBS_LEN;
    cfg.sac.net.hidden = HIDDEN;
    cfg.sac.batch_size = 64;
    cfg.sac.gamma = 0.95;
    cfg.sac.tau = 0.01;
    cfg.sac.threads = 1;
    cfg.sac.init_seed = 3;
    // The task's rewards are ~0.1 per step; Table I's α = 0.4 would make the entropy bonus
    // (α ln 3 ≈ 0.44 per step) dominate them and keep the policy near uniform.
    cfg.sac.alpha = 0.05;
    cfg.replay.capacity = 50_000;
    cfg.warmup = 1000;
    cfg.updates_per_insert = 0.5;
    let mut trainer = Trainer::new(cfg)?;
    let mut policy = InferencePolicy::new(POLICY_OBS_LEN, HIDDEN);
    let mut blob = Vec::new();

    let (mut obs, mut next) = (vec![0.0f32; POLICY_OBS_LEN], vec![0.0f32; POLICY_OBS_LEN]);
    let env_steps = 8_000;
    let mut episode = 0u64;
    let mut start = |env: &mut Env, rng: &mut Rng, obs: &mut [f32]| -> Result<(), sim::SimError> {
        episode += 1;
        env.reset(rng.below(env.num_initial_states() as u64) as usize, episode)?;
        env.write_policy_obs(obs)
    };
    start(&mut env, &mut rng, &mut obs)?;
    for step in 0..env_steps {
        if step % 500 == 0 {
            trainer.export_policy(step, &mut blob);
            policy.load_blob(&blob)?;
            if std::env::var_os("LEARNER_SIM_TRACE").is_some() && step % 2000 == 0 {
                let mut eval_env = Env::new(TASK, env_config());
                let sr = success_rate(&mut eval_env, 20, |o| policy.clone().greedy(o).unwrap_or(2));
                eprintln!("step {step}: SR {sr:.2}, {:?}", trainer.last_stats());
            }
        }
        let a = policy.sample(&obs, rng.next_f32())?;
        let r = env.step(Action::from_index(a).unwrap_or(Action::Stop));
        env.write_policy_obs(&mut next)?;
        trainer.insert(&Transition {
            obs: &obs,
            bev: &[],
            action: a,
            reward: r.reward,
            next_obs: &next,
            done: r.done,
            truncated: r.truncated,
        })?;
        trainer.train_pending()?;
        if r.done || r.truncated {
            start(&mut env, &mut rng, &mut obs)?;
        } else {
            std::mem::swap(&mut obs, &mut next);
        }
    }
    trainer.export_policy(env_steps, &mut blob);
    policy.load_blob(&blob)?;
    let mut failed = None;
    let learned_sr = success_rate(&mut env, 40, |o| match policy.greedy(o) {
        Ok(a) => a,
        Err(e) => {
            failed = Some(e.to_string());
            2
        }
    });
    assert_eq!(failed, None);
    let stats = trainer.last_stats();
    eprintln!(
        "random SR {random_sr:.3}, learned SR {learned_sr:.3} after {env_steps} env steps, {} updates, {episode} episodes; last {stats:?}",
        trainer.agent().updates()
    );
    assert!(
        learned_sr >= random_sr + 0.3,
        "learned SR {learned_sr} vs random {random_sr}"
    );
    Ok(())
}
