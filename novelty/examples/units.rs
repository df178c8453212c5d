//! What raw RND novelty looks like on simulator states, to choose fixed units for λ₀, λ₁, λ₂.
//!
//! The normaliser is primed with rule-based drives through FOUR-WAY and frozen; the predictor
//! is trained on other rule-based FOUR-WAY drives (the familiar states). At several points of
//! training it reports raw `‖f̂ − f‖` quantiles of: the training states, new FOUR-WAY drives
//! (unseen states of the familiar kind), FIVE-WAY and ROUNDABOUT drives (unseen tasks) and
//! FOUR-WAY BEVs with shuffled pixels (the ablation's non-informative input), for both
//! initialisations.
//!
//! `cargo run --release -p novelty --example units -- [batch] [updates]`

use novelty::{ForwardBuffer, Init, Rnd, RndConfig, SplitMix64, TrainConfig, Trainer};
use sim::math::{Rng, mix_seed};
use sim::{BEV_CHANNELS, BEV_LEN, Task};

mod common;

/// BEVs every `every` steps of rule-based drives from each initial state of `task`.
fn collect(task: Task, seeds: std::ops::Range<u64>, every: usize) -> anyhow::Result<Vec<u8>> {
    let drives = common::drives(
        task,
        seeds,
        |seed, i| mix_seed(&[seed, i as u64]),
        usize::MAX,
    )?;
    Ok(common::every(&drives, every))
}

fn shuffled(states: &[u8]) -> Vec<u8> {
    let mut out = states.to_vec();
    let mut rng = Rng::new(9);
    for s in out.chunks_mut(BEV_LEN) {
        let px = BEV_LEN / BEV_CHANNELS;
        for i in (1..px).rev() {
            let j = rng.below(i + 1);
            for c in 0..BEV_CHANNELS {
                s.swap(i * BEV_CHANNELS + c, j * BEV_CHANNELS + c);
            }
        }
    }
    out
}

fn quantiles(rnd: &Rnd, states: &[u8]) -> anyhow::Result<String> {
    let (raw, mean) = common::sorted_raw(rnd, states)?;
    let n = raw.len();
    let q = |p: f64| raw[((n - 1) as f64 * p).round() as usize];
    Ok(format!(
        "p10 {:7.3} p50 {:7.3} p90 {:7.3} mean {:7.3}",
        q(0.1),
        q(0.5),
        q(0.9),
        mean
    ))
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let batch: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(64);
    let updates: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(600);
    let prime = collect(Task::FourWay, 50..52, 1)?;
    let train = collect(Task::FourWay, 0..6, 2)?;
    let sets = [
        ("train  ", train.clone()),
        ("4w new ", collect(Task::FourWay, 100..102, 5)?),
        ("5w     ", collect(Task::FiveWay, 0..2, 5)?),
        ("round  ", collect(Task::Roundabout, 0..2, 5)?),
        ("shuffle", shuffled(&collect(Task::FourWay, 100..101, 10)?)),
    ];
    for init in [Init::Orthogonal, Init::Uniform] {
        let cfg = RndConfig {
            init,
            threads: 1,
            ..RndConfig::default()
        };
        let mut rnd = Rnd::new(cfg, BEV_CHANNELS)?;
        rnd.prime_normaliser(&prime)?;
        let n_train = train.len() / BEV_LEN;
        let mut buf = ForwardBuffer::new(&rnd, n_train)?;
        buf.push_batch(&mut rnd, &train)?;
        let tc = TrainConfig {
            batch_size: batch,
            ..TrainConfig::default()
        };
        let mut trainer = Trainer::new(&rnd, tc)?;
        let mut rng = SplitMix64::new(3);
        println!(
            "== init {init:?}, batch {batch}, {n_train} training states, normaliser primed with {}",
            prime.len() / BEV_LEN
        );
        let marks = [0, 10, 50, 200, updates / 2, updates];
        let mut done = 0;
        for &m in &marks {
            while done < m {
                trainer.step(&mut rnd, &mut buf, &mut rng)?;
                done += 1;
            }
            println!(
                "-- after {done} updates ({:.1} draws per state)",
                (done as usize * batch) as f64 / n_train as f64
            );
            for (name, s) in &sets {
                println!("   {name} {}", quantiles(&rnd, s)?);
            }
        }
    }
    Ok(())
}
