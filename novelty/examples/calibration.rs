//! Measures the novelty distribution of familiar and unseen simulator states, raw and
//! calibrated, to check what the paper's λ₀ = 1.4, λ₁ = 1.0, λ₂ = 1.7 mean in each unit.
//!
//! Trains the predictor on BEV states the rule-based agent passes through on the four-way
//! intersection, then reports quantiles for: the training states, new four-way episodes
//! (other seeds: familiar distribution, unseen states), and the five-way intersection and
//! roundabout (unseen tasks). Run: `cargo run --release -p novelty --example calibration`.

use novelty::{ForwardBuffer, Rnd, RndConfig, SplitMix64, TrainConfig, Trainer};
use sim::{BEV_CHANNELS, BEV_LEN, Task};

mod common;

/// BEVs every `every` steps of rule-based episodes from each initial state of `task`.
fn collect(
    task: Task,
    seeds: std::ops::Range<u64>,
    every: usize,
    max_steps: usize,
) -> anyhow::Result<Vec<u8>> {
    let drives = common::drives(task, seeds, |seed, i| seed * 131 + i as u64, max_steps)?;
    Ok(common::every(&drives, every))
}

/// One line of statistics for `states`: raw quantiles, then, for each way of expressing
/// novelty (raw; divided by the training states' mean; divided by the crate's calibration
/// scale), the mean (what `e_i` of a buffer of these states would be) and the share of
/// states at or above λ₀ = 1.4.
fn report(rnd: &Rnd, states: &[u8], mean_scale: f32) -> anyhow::Result<(f32, String)> {
    let (raw, mean) = common::sorted_raw(rnd, states)?;
    let n = raw.len();
    let q = |p: f64| raw[((n - 1) as f64 * p).round() as usize];
    let share = |scale: f32| raw.iter().filter(|&&x| x / scale >= 1.4).count() as f64 / n as f64;
    let cal = rnd.calibration_scale();
    let line = format!(
        "n {n:5} | raw p10 {:.3} p50 {:.3} p90 {:.3} mean {mean:.3} (>=1.4: {:.2}) | \
         /mean-scale: mean {:.2} (>=1.4: {:.2}) | /p90-scale (crate): mean {:.2} (>=1.4: {:.2})",
        q(0.1),
        q(0.5),
        q(0.9),
        share(1.0),
        mean / mean_scale,
        share(mean_scale),
        mean / cal,
        share(cal),
    );
    Ok((mean, line))
}

fn main() -> anyhow::Result<()> {
    let train = collect(Task::FourWay, 0..6, 2, 600)?;
    let four_new = collect(Task::FourWay, 100..102, 5, 600)?;
    let five = collect(Task::FiveWay, 0..2, 5, 600)?;
    let round = collect(Task::Roundabout, 0..2, 5, 600)?;
    let mut rnd = Rnd::new(RndConfig::default(), BEV_CHANNELS)?;
    let n_train = train.len() / BEV_LEN;
    let mut buf = ForwardBuffer::new(&rnd, n_train)?;
    buf.push_batch(&mut rnd, &train)?;
    let mut trainer = Trainer::new(&rnd, TrainConfig::default())?;
    let mut rng = SplitMix64::new(3);
    let (untrained, _) = report(&rnd, &round, 1.0)?;
    println!("untrained network: mean raw novelty of roundabout states {untrained:.3}");
    let updates = 600;
    let t0 = std::time::Instant::now();
    for k in 0..updates {
        let r = trainer.step(&mut rnd, &mut buf, &mut rng)?;
        if k % 100 == 0 || k + 1 == updates {
            println!(
                "update {k:4}: loss {:.6}, batch mean novelty {:.4}, p90 {:.4}, scale {:.4}",
                r.loss,
                r.mean_novelty,
                r.novelty_quantile,
                rnd.calibration_scale()
            );
        }
    }
    println!(
        "{n_train} four-way training states, {updates} updates of 256 in {:.1} s",
        t0.elapsed().as_secs_f64()
    );
    let (train_mean, _) = report(&rnd, &train, 1.0)?;
    println!(
        "scales: training-state mean {train_mean:.4}, crate calibration (p90 EMA) {:.4}",
        rnd.calibration_scale()
    );
    for (name, states) in [
        ("four-way, training states", &train),
        ("four-way, new episodes   ", &four_new),
        ("five-way (unseen task)   ", &five),
        ("roundabout (unseen task) ", &round),
    ] {
        let (_, line) = report(&rnd, states, train_mean)?;
        println!("{name} {line}");
    }
    Ok(())
}
