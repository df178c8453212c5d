//! Rule-based drives shared by the examples: the BEV states of one drive per initial state.

use novelty::{Novelty, Rnd};
use sim::{BEV_LEN, Env, EnvConfig, Task};

/// Per drive (one per seed and initial state, in that order): the BEVs of the states
/// `s_0 ..= s_T` it passes through, concatenated; the drive ends at the episode's end or
/// after `max_steps` steps. `reset_seed(seed, initial_state)` is the episode seed.
pub fn drives(
    task: Task,
    seeds: std::ops::Range<u64>,
    reset_seed: impl Fn(u64, usize) -> u64,
    max_steps: usize,
) -> anyhow::Result<Vec<Vec<u8>>> {
    let mut env = Env::new(task, EnvConfig::default());
    let mut rule_based = sim::RuleBasedAgent::new(&env);
    let mut out = Vec::new();
    let mut bev = vec![0u8; BEV_LEN];
    for seed in seeds {
        for i in 0..env.num_initial_states() {
            env.reset(i, reset_seed(seed, i))?;
            let mut d = Vec::new();
            env.write_bev(&mut bev)?;
            d.extend_from_slice(&bev);
            for _ in 0..max_steps {
                let a = rule_based.act(&env);
                let r = env.step(a);
                env.write_bev(&mut bev)?;
                d.extend_from_slice(&bev);
                if r.done || r.truncated {
                    break;
                }
            }
            out.push(d);
        }
    }
    Ok(out)
}

/// The states `s_1, s_{1+every}, s_{1+2·every}, …` of every drive, concatenated.
#[allow(dead_code)] // not every example samples its drives
pub fn every(drives: &[Vec<u8>], every: usize) -> Vec<u8> {
    drives
        .iter()
        .flat_map(|d| d.chunks_exact(BEV_LEN).skip(1).step_by(every))
        .flatten()
        .copied()
        .collect()
}

/// The raw novelty of every state, sorted, and its mean.
#[allow(dead_code)] // not every example reports quantiles
pub fn sorted_raw(rnd: &Rnd, states: &[u8]) -> anyhow::Result<(Vec<f32>, f32)> {
    let n = states.len() / rnd.bev_len();
    let mut out = vec![Novelty::default(); n];
    rnd.novelty_batch(states, &mut out)?;
    let mut raw: Vec<f32> = out.iter().map(|x| x.raw).collect();
    let mean = raw.iter().sum::<f32>() / n as f32;
    raw.sort_by(f32::total_cmp);
    Ok((raw, mean))
}
