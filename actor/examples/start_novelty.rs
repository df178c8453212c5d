//! Novelty of the initial states before any training, per run seed: the state every
//! episode of an `ours` run starts from, scored by the run's primed predictor (normaliser
//! primed and frozen, unit measured) before it has trained on a single forward state.
//!
//! `cargo run --release -p actor --example start_novelty -- four-way 0,1,2 [config.toml]`
//!
//! Prints, per seed, the updates priming took on the initial states, the unit, and for each
//! initial state the calibrated novelty of its first state in training episodes (over 5
//! episode seeds: min - max, `!` where λ₀ aborts it at step 0). `rnd.start-updates = 0` in
//! the config shows the predictor as it was before the initial states were taught.

use actor::local::{LocalConfig, build_predictor};
use actor::priming::Unit;
use sim::math::mix_seed;
use sim::{BEV_LEN, Env, Task};

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let task: Task = args.get(1).map_or("four-way", String::as_str).parse()?;
    let seeds: Vec<u64> = args
        .get(2)
        .map_or("0,1,2", String::as_str)
        .split(',')
        .map(str::parse)
        .collect::<Result<_, _>>()?;
    let path = args
        .get(3)
        .map_or("deploy/profile-cpu.toml", String::as_str);
    let cfg = LocalConfig::from_file(std::path::Path::new(path))?;
    let lambda0 = cfg.rnd.lambda0;
    let never = || false;
    for &seed in &seeds {
        let (p, primed) = build_predictor(task, &cfg, seed, Unit::Measure(&never))?;
        let rnd = p.rnd();
        if let Some(m) = primed {
            print!(
                "{task} seed {seed} start updates {} (largest start novelty {:.2}); ",
                m.start_updates, m.start_novelty
            );
        }
        let mut env = Env::new(task, cfg.env.clone());
        let mut bev = vec![0u8; BEV_LEN];
        print!(
            "{task} seed {seed} unit {:.4}:",
            rnd.calibrate(1.0).calibrated.recip()
        );
        for i in 0..env.num_initial_states() {
            let (mut lo, mut hi) = (f32::INFINITY, 0f32);
            for e in 1..=5u64 {
                env.reset(i, mix_seed(&[seed, e]))?;
                env.write_bev(&mut bev)?;
                let n = rnd.novelty(&bev)?.calibrated;
                lo = lo.min(n);
                hi = hi.max(n);
            }
            let mark = if hi >= lambda0 { "!" } else { "" };
            print!(" [{i}] {lo:.2}-{hi:.2}{mark}");
        }
        println!();
    }
    Ok(())
}
