//! How sparse the first RND layer's input is on simulator states: the share of a BEV's values
//! that differ from the normaliser's base image (per pixel 255 where the pixel's mean over
//! the priming states is at least 127.5, else 0 — as `Normaliser` derives it), which is what
//! the sparse conv1's cost scales with (`src/rnd/sparse.rs`).
//!
//! Per task: the base image from two rule-based drives per initial state (as `rnd.prime-drives
//! = 2` primes the normaliser), the share measured on two other drives per initial state.
//!
//! `cargo run --release -p novelty --example differing`

use sim::math::mix_seed;
use sim::{BEV_LEN, Task};

mod common;

fn states(task: Task, seeds: std::ops::Range<u64>) -> anyhow::Result<Vec<u8>> {
    let drives = common::drives(task, seeds, |s, i| mix_seed(&[s, i as u64]), usize::MAX)?;
    Ok(drives.concat())
}

fn main() -> anyhow::Result<()> {
    println!("task        states  differing share (mean, min, max per state)");
    for task in Task::ALL {
        let prime = states(task, 0..2)?;
        let n = (prime.len() / BEV_LEN) as f64;
        let mut sum = vec![0.0f64; BEV_LEN];
        for s in prime.chunks_exact(BEV_LEN) {
            for (a, &x) in sum.iter_mut().zip(s) {
                *a += f64::from(x);
            }
        }
        let base: Vec<u8> = sum
            .iter()
            .map(|&a| if a / n >= 127.5 { 255 } else { 0 })
            .collect();
        let held = states(task, 2..4)?;
        let shares: Vec<f64> = held
            .chunks_exact(BEV_LEN)
            .map(|s| s.iter().zip(&base).filter(|(x, b)| x != b).count() as f64 / BEV_LEN as f64)
            .collect();
        let mean = shares.iter().sum::<f64>() / shares.len() as f64;
        let (lo, hi) = shares
            .iter()
            .fold((f64::MAX, 0.0f64), |(l, h), &v| (l.min(v), h.max(v)));
        println!(
            "{:<10} {:>7}  {mean:.4} ({lo:.4}, {hi:.4})",
            task.to_string(),
            shares.len()
        );
    }
    Ok(())
}
