//! Priming in fixed units through the public API: the unit measured on a throwaway copy, the
//! initial states taught to the predictor.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

mod common;

use common::{crossing, ring};
use novelty::{Rnd, RndConfig, Rng64, SplitMix64, TrainConfig};

/// Priming in fixed units: the unit is measured on a throwaway copy (the predictor itself is
/// left as it was), then `learn_states` teaches the predictor a handful of start states down
/// to the asked novelty — and no further than it needs: a start already below is not
/// trained on, a cap is honoured, and a stop request leaves it early.
#[test]
fn priming_measures_the_unit_and_teaches_the_start_states() {
    let mut rng = SplitMix64::new(41);
    let route: Vec<u8> = (0..64).flat_map(|_| crossing(4, &mut rng)).collect();
    let starts: Vec<u8> = (0..4).flat_map(|_| ring(4, &mut rng)).collect();
    let cfg = RndConfig {
        threads: 1,
        seed: 9,
        ..RndConfig::default()
    };
    let train = TrainConfig {
        batch_size: 16,
        ..TrainConfig::default()
    };
    let mut rnd = Rnd::new(cfg, 4).unwrap();
    rnd.prime_normaliser(&route).unwrap();
    let len = rnd.bev_len();
    let raw_before = rnd.novelty(&route[..len]).unwrap().raw;
    let unit = rnd
        .calibrate_unit(&route, &[], &train, 60, 3, &|| false)
        .unwrap()
        .unwrap();
    assert!(unit > 0.0 && unit.is_finite());
    // Only the unit was set: the networks are as they were.
    assert_eq!(rnd.novelty(&route[..len]).unwrap().raw, raw_before);
    let worst_start = |rnd: &Rnd| {
        starts
            .chunks_exact(len)
            .map(|s| rnd.novelty(s).unwrap().calibrated)
            .fold(0.0, f32::max)
    };
    let untrained = worst_start(&rnd);
    assert!(
        untrained > 1.0,
        "unseen starts should be novel, got {untrained}"
    );

    // A stop request before the first update: nothing taken.
    let mut stopped = Rnd::new(rnd.config().clone(), 4).unwrap();
    stopped.prime_normaliser(&route).unwrap();
    stopped.fix_unit(unit).unwrap();
    assert_eq!(
        stopped
            .learn_states(&starts, &train, 200, 1.0, 5, &|| true)
            .unwrap(),
        None
    );
    assert_eq!(worst_start(&stopped), untrained);

    // A cap of 1 update is honoured.
    let (k, _) = stopped
        .learn_states(&starts, &train, 1, 0.0, 5, &|| false)
        .unwrap()
        .unwrap();
    assert_eq!(k, 1);

    let (k, worst) = rnd
        .learn_states(&starts, &train, 500, 1.0, 5, &|| false)
        .unwrap()
        .unwrap();
    assert!(k > 0 && k < 500, "took {k} updates");
    assert!(worst <= 1.0 && (worst - worst_start(&rnd)).abs() < 1e-6);
    // Already known: no further update.
    let (k, _) = rnd
        .learn_states(&starts, &train, 500, 1.0, 5, &|| false)
        .unwrap()
        .unwrap();
    assert_eq!(k, 0);
}

/// The unit of priming drives half of whose starts the predictor cannot learn (the
/// ablation's shuffled BEVs): pooled over every held-out state it rises to the noise's
/// level; per start it stays near the learnable starts' own.
#[test]
fn a_per_start_unit_ignores_starts_that_cannot_be_learned() {
    let mut rng = SplitMix64::new(43);
    let len = 4 * novelty::BEV_SIZE * novelty::BEV_SIZE;
    // Drive order as the priming drives: two rounds over four starts; starts 1 and 3 noise.
    let (mut states, mut starts) = (Vec::new(), Vec::new());
    for _round in 0..2 {
        for start in 0..4u16 {
            for _ in 0..24 {
                if start % 2 == 1 {
                    // A crossing with its pixels shuffled, as the ablation shuffles its BEVs.
                    let mut x = crossing(4, &mut rng);
                    for k in (1..x.len()).rev() {
                        x.swap(k, rng.below(k + 1));
                    }
                    states.extend(x);
                } else {
                    states.extend(crossing(4, &mut rng));
                }
                starts.push(start);
            }
        }
    }
    let train = TrainConfig {
        batch_size: 16,
        ..TrainConfig::default()
    };
    let unit = |pooling| {
        let cfg = RndConfig {
            threads: 1,
            seed: 9,
            unit_pooling: pooling,
            ..RndConfig::default()
        };
        let mut rnd = Rnd::new(cfg, 4).unwrap();
        rnd.prime_normaliser(&states).unwrap();
        rnd.calibrate_unit(&states, &starts, &train, 60, 3, &|| false)
            .unwrap()
            .unwrap()
    };
    let clean: Vec<u8> = states
        .chunks_exact(len)
        .zip(&starts)
        .filter(|&(_, &s)| s % 2 == 0)
        .flat_map(|(x, _)| x.iter().copied())
        .collect();
    let clean_starts: Vec<u16> = starts.iter().copied().filter(|s| s % 2 == 0).collect();
    let clean_unit = {
        let mut rnd = Rnd::new(
            RndConfig {
                threads: 1,
                seed: 9,
                ..RndConfig::default()
            },
            4,
        )
        .unwrap();
        rnd.prime_normaliser(&states).unwrap();
        rnd.calibrate_unit(&clean, &clean_starts, &train, 60, 3, &|| false)
            .unwrap()
            .unwrap()
    };
    let pooled = unit(novelty::UnitPooling::Pooled);
    let per_start = unit(novelty::UnitPooling::PerStart);
    eprintln!("pooled {pooled}, per start {per_start}, learnable starts alone {clean_unit}");
    assert!(
        pooled > 2.0 * per_start,
        "pooled {pooled} vs per start {per_start}"
    );
    // (The throwaway copy that measures it spent half its updates on the noise.)
    assert!(
        per_start < 1.5 * clean_unit,
        "per start {per_start} vs the learnable starts alone {clean_unit}"
    );
}

/// Asked for a per-start unit without the start of every state, the measurement refuses
/// instead of quietly pooling.
#[test]
fn a_per_start_unit_needs_every_states_start() {
    let mut rng = SplitMix64::new(47);
    let route: Vec<u8> = (0..8).flat_map(|_| crossing(4, &mut rng)).collect();
    let cfg = RndConfig {
        threads: 1,
        unit_pooling: novelty::UnitPooling::PerStart,
        ..RndConfig::default()
    };
    let mut rnd = Rnd::new(cfg, 4).unwrap();
    rnd.prime_normaliser(&route).unwrap();
    let train = TrainConfig {
        batch_size: 4,
        ..TrainConfig::default()
    };
    let e = rnd
        .calibrate_unit(&route, &[0, 1], &train, 2, 3, &|| false)
        .unwrap_err()
        .to_string();
    assert!(e.contains("per-start") && e.contains('8'), "{e}");
}
