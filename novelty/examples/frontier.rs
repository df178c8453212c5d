//! How far the novelty frontier moves when the predictor has only seen the start of the
//! route: rule-based FOUR-WAY drives; the predictor trains on the states of the first
//! `K` steps of each drive (the states a policy aborted at step `K` contributes), and the
//! raw novelty of held-out drives is reported per 20-step bin of the drive, for several `K`.
//!
//! `cargo run --release -p novelty --example frontier -- [draws] [unit-updates]`

use novelty::{ForwardBuffer, Novelty, Rnd, RndConfig, SplitMix64, TrainConfig, Trainer};
use sim::math::mix_seed;
use sim::{BEV_CHANNELS, BEV_LEN, Task};

mod common;

/// Per drive: the BEVs of every step (the states the car acts in; not the final one).
fn drives(task: Task, seeds: std::ops::Range<u64>) -> anyhow::Result<Vec<Vec<u8>>> {
    let mut out = common::drives(
        task,
        seeds,
        |seed, i| mix_seed(&[seed, i as u64]),
        usize::MAX,
    )?;
    for d in &mut out {
        d.truncate(d.len() - BEV_LEN);
    }
    Ok(out)
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let draws: f64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(3.0);
    let unit_updates: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(400);
    let prime = drives(Task::FourWay, 50..52)?;
    let train = drives(Task::FourWay, 0..6)?;
    let test = drives(Task::FourWay, 100..102)?;
    let flat = |ds: &[Vec<u8>]| ds.iter().flatten().copied().collect::<Vec<u8>>();
    let primed = flat(&prime);
    for k in [20usize, 60, 100, 150, 1000] {
        let cfg = RndConfig {
            threads: 1,
            ..RndConfig::default()
        };
        let mut rnd = Rnd::new(cfg, BEV_CHANNELS)?;
        rnd.prime_normaliser(&primed)?;
        let tc = TrainConfig {
            batch_size: 64,
            ..TrainConfig::default()
        };
        // the unit as runs measure it
        let every4: Vec<u8> = primed
            .chunks(BEV_LEN)
            .step_by(4)
            .flatten()
            .copied()
            .collect();
        let unit = rnd
            .calibrate_unit(&every4, &[], &tc, unit_updates, 7, &|| false)?
            .unwrap_or(f32::NAN);
        let mut states = Vec::new();
        for d in &train {
            let n = (d.len() / BEV_LEN).min(k);
            states.extend_from_slice(&d[..n * BEV_LEN]);
        }
        let n = states.len() / BEV_LEN;
        let mut buf = ForwardBuffer::new(&rnd, n)?;
        buf.push_batch(&mut rnd, &states)?;
        let mut trainer = Trainer::new(&rnd, tc)?;
        let mut rng = SplitMix64::new(3);
        let updates = (draws * n as f64 / 64.0).ceil() as u64;
        for _ in 0..updates {
            trainer.step(&mut rnd, &mut buf, &mut rng)?;
        }
        let mut line = format!("K {k:4} ({n:5} states, {updates} updates, unit {unit:.2}):");
        for bin in 0..12 {
            let mut v = Vec::new();
            for d in &test {
                let m = d.len() / BEV_LEN;
                let (a, b) = (bin * 20, ((bin + 1) * 20).min(m));
                if a >= b {
                    continue;
                }
                let mut out = vec![Novelty::default(); b - a];
                rnd.novelty_batch(&d[a * BEV_LEN..b * BEV_LEN], &mut out)?;
                v.extend(out.iter().map(|x| x.raw / unit));
            }
            if v.is_empty() {
                break;
            }
            v.sort_by(f32::total_cmp);
            line.push_str(&format!(" {:.2}", v[v.len() / 2]));
        }
        println!("{line}");
    }
    Ok(())
}
