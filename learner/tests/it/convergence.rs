//! SAC converges to the known soft-optimal policy of a small MDP built here.
//!
//! A five-state road: 0, 1, 2, 3, goal 4 (one-hot observations). `go` advances one state
//! (cost 0.1) except in state 2, where it crashes (terminal, −5); `crawl` advances one state
//! safely but slowly (cost 0.5); `stop` stays (cost 0.3). Entering the goal pays +5 and ends the
//! episode. Episodes are cut after 12 steps (truncation: bootstrapped, not terminal). The
//! optimum is go, go, crawl, go; with the entropy bonus the soft-optimal policy is
//! `softmax(Q*/α)` of the soft Q-function, which value iteration gives exactly.

use learner::{InferencePolicy, Rng, Trainer, TrainerConfig, Transition};

const N: usize = 5;
const GOAL: usize = 4;

/// (next state, reward, terminal)
fn step(s: usize, a: usize) -> (usize, f32, bool) {
    let (next, cost) = match a {
        0 if s == 2 => return (s, -5.0, true),
        0 => (s + 1, -0.1),
        1 => (s + 1, -0.5),
        _ => (s, -0.3),
    };
    if next == GOAL {
        (next, cost + 5.0, true)
    } else {
        (next, cost, false)
    }
}

fn one_hot(s: usize) -> [f32; N] {
    let mut o = [0.0; N];
    o[s] = 1.0;
    o
}

/// Soft Q-values of state `s` under soft values `v`.
fn soft_q(s: usize, v: &[f64; N], gamma: f64) -> [f64; 3] {
    [0, 1, 2].map(|a| {
        let (n, r, d) = step(s, a);
        f64::from(r) + if d { 0.0 } else { gamma * v[n] }
    })
}

/// Soft value iteration: the soft-optimal policy `softmax(Q*/α)` for temperature `alpha`.
fn soft_optimal(alpha: f64, gamma: f64) -> [[f64; 3]; GOAL] {
    let mut v = [0.0f64; N];
    for _ in 0..2000 {
        let mut nv = [0.0f64; N];
        for (s, x) in nv.iter_mut().enumerate().take(GOAL) {
            let q = soft_q(s, &v, gamma);
            let m = q.iter().copied().fold(f64::MIN, f64::max);
            *x = m + alpha * q.iter().map(|x| ((x - m) / alpha).exp()).sum::<f64>().ln();
        }
        v = nv;
    }
    std::array::from_fn(|s| {
        let q = soft_q(s, &v, gamma);
        let m = q.iter().copied().fold(f64::MIN, f64::max);
        let e = q.map(|x| ((x - m) / alpha).exp());
        let z: f64 = e.iter().sum();
        e.map(|x| x / z)
    })
}

/// Guards the whole update (targets, termination vs truncation, actor loss, Adam, Polyak):
/// anything wrong there moves the learned policy away from the exact soft optimum.
#[test]
fn sac_learns_the_soft_optimal_policy_of_a_small_mdp() -> Result<(), learner::Error> {
    let mut cfg = TrainerConfig::default();
    cfg.sac.net.obs_dim = N;
    cfg.sac.net.hidden = 64;
    cfg.sac.batch_size = 64;
    cfg.sac.gamma = 0.9;
    cfg.sac.threads = 1;
    cfg.sac.init_seed = 5;
    cfg.replay.capacity = 10_000;
    cfg.warmup = 256;
    let (alpha, gamma) = (f64::from(cfg.sac.alpha), f64::from(cfg.sac.gamma));
    let mut trainer = Trainer::new(cfg)?;

    // Uniform behaviour policy from uniform start states: off-policy data covering everything.
    let mut rng = Rng::new(17);
    let (mut s, mut t) = (rng.below(GOAL as u64) as usize, 0);
    for _ in 0..6000 {
        let a = rng.below(3) as usize;
        let (n, r, done) = step(s, a);
        t += 1;
        let truncated = !done && t >= 12;
        let (o, o2) = (one_hot(s), one_hot(n));
        trainer.insert(&Transition {
            obs: &o,
            bev: &[],
            action: a,
            reward: r,
            next_obs: &o2,
            done,
            truncated,
        })?;
        trainer.train_pending()?;
        if done || truncated {
            s = rng.below(GOAL as u64) as usize;
            t = 0;
        } else {
            s = n;
        }
    }

    let want = soft_optimal(alpha, gamma);
    let mut blob = Vec::new();
    trainer.export_policy(1, &mut blob);
    let mut policy = InferencePolicy::from_blob(N, 64, &blob)?;
    let mut worst = 0.0f64;
    for (s, w) in want.iter().enumerate() {
        let got = policy.probs(&one_hot(s))?;
        for a in 0..3 {
            worst = worst.max((f64::from(got[a]) - w[a]).abs());
        }
        eprintln!("state {s}: learned {got:?}, soft-optimal {w:?}");
        let best = (0..3).max_by(|&i, &j| w[i].total_cmp(&w[j])).unwrap_or(0);
        assert_eq!(policy.greedy(&one_hot(s))?, best, "state {s}");
    }
    assert!(worst < 0.03, "largest probability error {worst}");
    Ok(())
}
