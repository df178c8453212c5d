//! Integration tests of the `novelty` crate through its public API: RND separates trained from
//! unseen states, blobs and checkpoints round-trip bit for bit and refuse bad input, reset
//! buffers and the curriculum behave as documented.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use novelty::{
    BLOB_HEADER_LEN, BlobError, Error, ForwardBuffer, Informative, InitialStateSampler,
    InitialStateSet, Novelty, ResetBuffers, Rnd, RndConfig, Rng64, Source, SplitMix64, TrainConfig,
    Trainer, Uniform, Units,
};

mod common;
use common::{crossing, ring};

fn mean_novelty(rnd: &Rnd, states: &[Vec<u8>]) -> f32 {
    let sum: f32 = states
        .iter()
        .map(|s| rnd.novelty(s).map(|n| n.raw).unwrap_or(f32::NAN))
        .sum();
    sum / states.len() as f32
}

fn small_rnd(threads: usize, channels: usize, seed: u64) -> Rnd {
    let cfg = RndConfig {
        threads,
        seed,
        calibration_source: Source::ResetStates,
        ..RndConfig::default()
    };
    Rnd::new(cfg, channels).unwrap()
}

/// `small_rnd` with the calibration scale taken from the training batches.
fn training_scaled_rnd(threads: usize, channels: usize, seed: u64) -> Rnd {
    let cfg = RndConfig {
        threads,
        seed,
        calibration_source: Source::TrainingStates,
        ..RndConfig::default()
    };
    Rnd::new(cfg, channels).unwrap()
}

/// Trains on `train` states; returns the network (and how often it updated). Its calibration
/// follows the training batches: the units the properties below are stated in.
fn trained(channels: usize, train: &[Vec<u8>], updates: usize) -> Rnd {
    let mut rnd = training_scaled_rnd(2, channels, 1);
    let cfg = TrainConfig {
        batch_size: 32,
        ..TrainConfig::default()
    };
    let mut trainer = Trainer::new(&rnd, cfg).unwrap();
    let mut buf = ForwardBuffer::new(&rnd, train.len()).unwrap();
    for s in train {
        buf.push(&mut rnd, s).unwrap();
    }
    let mut rng = SplitMix64::new(5);
    for _ in 0..updates {
        trainer.step(&mut rnd, &mut buf, &mut rng).unwrap();
    }
    rnd
}

/// Guards the core RND property the abort rule relies on: after training on states of one
/// family, held-out states of a different family are clearly more novel. Margin asserted:
/// unseen-family novelty at least 2× the training states' novelty (and unseen instances of
/// the trained family stay below the unseen family).
#[test]
fn trained_states_are_much_less_novel_than_unseen_ones() {
    for channels in [1, 4] {
        let mut rng = SplitMix64::new(100 + channels as u64);
        let train: Vec<Vec<u8>> = (0..96).map(|_| crossing(channels, &mut rng)).collect();
        let same_family: Vec<Vec<u8>> = (0..32).map(|_| crossing(channels, &mut rng)).collect();
        let other_family: Vec<Vec<u8>> = (0..32).map(|_| ring(channels, &mut rng)).collect();
        let untrained = small_rnd(1, channels, 1);
        let before = mean_novelty(&untrained, &train);
        let rnd = trained(channels, &train, 150);
        let seen = mean_novelty(&rnd, &train);
        let similar = mean_novelty(&rnd, &same_family);
        let unseen = mean_novelty(&rnd, &other_family);
        eprintln!(
            "C={channels}: before {before:.3}, trained {seen:.3}, same family {similar:.3}, other {unseen:.3}"
        );
        assert!(
            seen < 0.5 * before,
            "training did not reduce novelty: {before} -> {seen}"
        );
        assert!(unseen > 2.0 * seen, "unseen {unseen} vs trained {seen}");
        assert!(unseen > similar, "unseen {unseen} vs same family {similar}");
        // calibrated units: trained states sit near 1 by construction
        let cal = rnd.calibrate(seen).calibrated;
        assert!(
            (0.5..1.5).contains(&cal),
            "calibrated novelty of training states {cal}"
        );
    }
}

#[test]
fn export_import_gives_bit_identical_novelty() {
    let mut rng = SplitMix64::new(8);
    let train: Vec<Vec<u8>> = (0..40).map(|_| crossing(4, &mut rng)).collect();
    let rnd = trained(4, &train, 5);
    let mut blob = Vec::new();
    rnd.export(&mut blob);
    assert_eq!(blob.len(), rnd.blob_len());
    // different seed, different thread count; the same calibration source (under
    // `reset-states` a blob's scale is not taken: reset_state_anchor_* below)
    let mut other = training_scaled_rnd(1, 4, 999);
    other.import(&blob).unwrap();
    assert_eq!(other.version(), rnd.version());
    let probe: Vec<Vec<u8>> = (0..5)
        .map(|_| ring(4, &mut rng))
        .chain(train.iter().take(5).cloned())
        .collect();
    for s in &probe {
        let (a, b) = (rnd.novelty(s).unwrap(), other.novelty(s).unwrap());
        assert_eq!(a.raw.to_bits(), b.raw.to_bits());
        assert_eq!(a.calibrated.to_bits(), b.calibrated.to_bits());
    }
    let mut again = Vec::new();
    other.export(&mut again);
    assert_eq!(again, blob, "re-export differs");
}

#[test]
fn bad_blobs_are_refused_with_typed_errors() {
    let rnd = small_rnd(1, 1, 3);
    let mut blob = Vec::new();
    rnd.export(&mut blob);
    let mut target = small_rnd(1, 1, 4);
    let before = target.novelty(&vec![255u8; target.bev_len()]).unwrap();

    use proto::BlobHeaderError as H;
    assert!(matches!(
        target.import(&blob[..10]),
        Err(BlobError::Header(H::TooShort { got: 10 }))
    ));
    let mut bad = blob.clone();
    bad[0] = b'X';
    assert!(matches!(
        target.import(&bad),
        Err(BlobError::Header(H::Magic { .. }))
    ));
    let mut bad = blob.clone();
    bad[4] = 9;
    assert_eq!(
        target.import(&bad),
        Err(BlobError::Header(H::FormatVersion {
            expected: 1,
            found: 9
        }))
    );
    let mut bad = blob.clone();
    bad.push(0);
    assert_eq!(
        target.import(&bad),
        Err(BlobError::Length {
            expected: blob.len(),
            found: blob.len() + 1
        })
    );
    assert!(matches!(
        target.import(&blob[..blob.len() - 4]),
        Err(BlobError::Length { .. })
    ));
    let mut bad = blob.clone();
    bad[BLOB_HEADER_LEN..BLOB_HEADER_LEN + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    assert_eq!(target.import(&bad), Err(BlobError::NonFinite { index: 0 }));

    // a blob for another channel count names both layout hashes
    let four = small_rnd(1, 4, 3);
    let mut blob4 = Vec::new();
    four.export(&mut blob4);
    match target.import(&blob4) {
        Err(e @ BlobError::LayoutHash { expected, found }) => {
            assert_eq!(expected, target.layout().hash());
            assert_eq!(found, four.layout().hash());
            let msg = e.to_string();
            assert!(
                msg.contains(&format!("{expected:#018x}"))
                    && msg.contains(&format!("{found:#018x}")),
                "{msg}"
            );
        }
        other => panic!("expected a layout hash mismatch, got {other:?}"),
    }
    // nothing changed on refusal
    let after = target.novelty(&vec![255u8; target.bev_len()]).unwrap();
    assert_eq!(before, after);
    // stale versions are refused by import_newer
    assert_eq!(
        target.import_newer(&blob),
        Err(BlobError::Stale {
            current: 0,
            found: 0
        })
    );
}

#[test]
fn checkpoint_round_trip_restores_networks_normaliser_and_adam() {
    let dir = std::env::temp_dir().join(format!("novelty-ckpt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("rnd.safetensors");
    let mut rng = SplitMix64::new(12);
    let states: Vec<Vec<u8>> = (0..24).map(|_| crossing(1, &mut rng)).collect();
    let mut rnd = small_rnd(1, 1, 2);
    let mut trainer = Trainer::new(
        &rnd,
        TrainConfig {
            batch_size: 8,
            ..TrainConfig::default()
        },
    )
    .unwrap();
    let mut buf = ForwardBuffer::new(&rnd, 24).unwrap();
    for s in &states {
        buf.push(&mut rnd, s).unwrap();
    }
    for _ in 0..3 {
        trainer.step(&mut rnd, &mut buf, &mut rng).unwrap();
    }
    rnd.save(&path, Some(&trainer)).unwrap();

    let mut back = small_rnd(1, 1, 77);
    let mut back_trainer = Trainer::new(
        &back,
        TrainConfig {
            batch_size: 8,
            ..TrainConfig::default()
        },
    )
    .unwrap();
    back.load(&path, Some(&mut back_trainer)).unwrap();
    assert_eq!(back.version(), 3);
    assert_eq!(back_trainer.updates(), 3);
    for s in states.iter().take(4) {
        assert_eq!(rnd.novelty(s).unwrap(), back.novelty(s).unwrap());
    }
    // the next update is the same on both
    let (mut r1, mut r2) = (SplitMix64::new(1), SplitMix64::new(1));
    let a = trainer.step(&mut rnd, &mut buf, &mut r1).unwrap();
    let b = back_trainer.step(&mut back, &mut buf, &mut r2).unwrap();
    assert_eq!(a, b);
    assert_eq!(
        rnd.novelty(&states[0]).unwrap(),
        back.novelty(&states[0]).unwrap()
    );

    // wrong layout and missing files are errors
    let mut four = small_rnd(1, 4, 2);
    assert!(matches!(
        four.load(&path, None),
        Err(Error::Checkpoint(
            novelty::CheckpointError::LayoutHash { .. }
        ))
    ));
    assert!(matches!(
        back.load(dir.join("missing.safetensors"), None),
        Err(Error::Checkpoint(_))
    ));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn wrong_bev_sizes_are_errors_not_panics() {
    let mut rnd = small_rnd(2, 4, 1);
    let short = vec![0u8; 100];
    assert!(matches!(
        rnd.novelty(&short),
        Err(Error::BevSize {
            expected: 28224,
            got: 100,
            channels: 4
        })
    ));
    let mut out = [Novelty::default(); 2];
    assert!(matches!(
        rnd.novelty_batch(&short, &mut out),
        Err(Error::BevSize { .. })
    ));
    let mut feats = vec![0.0; 256];
    assert!(rnd.target_features(&short, &mut feats).is_err());
    assert!(matches!(
        rnd.target_features(&vec![0; rnd.bev_len()], &mut feats[..10]),
        Err(Error::OutputSize { .. })
    ));
    let mut fwd = ForwardBuffer::new(&rnd, 4).unwrap();
    assert!(fwd.push(&mut rnd, &short).is_err());
    assert!(fwd.push_batch(&mut rnd, &short).is_err());
    let mut resets = ResetBuffers::new(&rnd, 2, 4).unwrap();
    assert!(resets.push(&rnd, 0, &short).is_err());
    assert!(matches!(
        resets.push(&rnd, 5, &vec![0; rnd.bev_len()]),
        Err(Error::InitialState { index: 5, count: 2 })
    ));
    assert!(matches!(
        Rnd::new(RndConfig::default(), 0),
        Err(Error::Channels(0))
    ));
    assert!(matches!(
        ResetBuffers::new(&rnd, 0, 4),
        Err(Error::NoInitialStates)
    ));
}

#[test]
fn batched_paths_agree_with_single_state_paths() {
    let mut rng = SplitMix64::new(21);
    let states: Vec<Vec<u8>> = (0..37).map(|_| crossing(4, &mut rng)).collect();
    let train = trained(4, &states[..20], 3);
    let flat: Vec<u8> = states.concat();
    let mut out = vec![Novelty::default(); states.len()];
    train.novelty_batch(&flat, &mut out).unwrap();
    for (s, b) in states.iter().zip(&out) {
        let a = train.novelty(s).unwrap();
        assert!(
            (a.raw - b.raw).abs() <= 1e-5 * a.raw.max(1e-3),
            "{a:?} vs {b:?}"
        );
    }
    // push_batch = repeated push (ring wrap-around included)
    let mut r1 = small_rnd(2, 4, 5);
    let mut r2 = small_rnd(2, 4, 5);
    let mut f1 = ForwardBuffer::new(&r1, 16).unwrap();
    let mut f2 = ForwardBuffer::new(&r2, 16).unwrap();
    for s in &states {
        f1.push(&mut r1, s).unwrap();
    }
    let len = r2.bev_len();
    f2.push_batch(&mut r2, &flat[..10 * len]).unwrap();
    f2.push_batch(&mut r2, &flat[10 * len..]).unwrap();
    assert_eq!((f1.len(), f1.total_inserted()), (16, 37));
    assert_eq!((f2.len(), f2.total_inserted()), (16, 37));
    assert_eq!(r1.normaliser_count(), r2.normaliser_count());
    let mut b1 = Vec::new();
    let mut b2 = Vec::new();
    r1.export(&mut b1);
    r2.export(&mut b2);
    assert_eq!(b1, b2, "normaliser differs between push and push_batch");
}

/// Guards the default calibration: before any reset state the scale is the learner's
/// training-state scale (from its blob); `e_i` is calibrated against the mean raw `e_i` of the
/// non-empty reset buffers (so they average 1), an `Rnd` given that anchor calibrates its
/// abort check on the same scale, a predictor blob no longer overwrites it, and under
/// `training-states` the anchor is ignored.
#[test]
fn reset_state_anchor_sets_the_scale_of_e_i_and_of_the_abort_check() {
    let mut rng = SplitMix64::new(33);
    let train: Vec<Vec<u8>> = (0..64).map(|_| crossing(1, &mut rng)).collect();
    let learner = trained(1, &train, 60);
    let mut blob = Vec::new();
    learner.export(&mut blob);
    let mut rnd = small_rnd(2, 1, 1);
    rnd.import(&blob).unwrap();
    assert_eq!(rnd.config().calibration_source, Source::ResetStates);
    assert_eq!(
        rnd.calibration_scale(),
        learner.calibration_scale(),
        "before reset states, the learner's training-state scale"
    );
    assert!(rnd.calibration_scale() > 0.0);
    assert!(!rnd.calibration_anchored());
    let mut resets = ResetBuffers::new(&rnd, 3, 16).unwrap();
    assert_eq!(resets.anchor(), None);
    for s in train.iter().take(16) {
        resets.push(&rnd, 0, s).unwrap();
        resets.push(&rnd, 1, &ring(1, &mut rng)).unwrap();
    }
    let e: Vec<Novelty> = resets.refresh(&rnd).unwrap()[..2]
        .iter()
        .map(|x| x.unwrap())
        .collect();
    let anchor = resets.anchor().unwrap();
    assert!((anchor - (e[0].raw + e[1].raw) / 2.0).abs() <= 1e-6 * anchor);
    assert!(
        (e[0].calibrated + e[1].calibrated - 2.0).abs() < 1e-4,
        "{e:?}"
    );
    assert!(e[0].calibrated < 1.0 && e[1].calibrated > 1.0, "{e:?}");
    rnd.set_reset_anchor(anchor);
    assert_eq!(rnd.calibration_scale(), anchor);
    let probe = resets.states(1).unwrap()[..rnd.bev_len()].to_vec();
    let n = rnd.novelty(&probe).unwrap();
    assert!((n.calibrated - n.raw / anchor).abs() <= 1e-6 * n.calibrated);
    rnd.import(&blob).unwrap();
    assert_eq!(rnd.calibration_scale(), anchor, "a blob keeps the anchor");
    rnd.set_reset_anchor(f32::NAN);
    rnd.set_reset_anchor(0.0);
    assert_eq!(rnd.calibration_scale(), anchor, "nonsense is ignored");
    // training-state units: the anchor is not theirs
    let mut old = trained(1, &train, 60);
    let scale = old.calibration_scale();
    assert!(scale > 0.0);
    old.set_reset_anchor(3.0 * scale);
    assert_eq!(old.calibration_scale(), scale);
}

/// e_i is the mean novelty over each reset buffer, recomputed in parallel; the informative
/// band then selects on it as the paper's eq. (1) says.
#[test]
fn informativeness_and_band_selection_on_constructed_buffers() {
    let mut rng = SplitMix64::new(31);
    let train: Vec<Vec<u8>> = (0..96).map(|_| crossing(1, &mut rng)).collect();
    let rnd = trained(1, &train, 120);
    let mut resets = ResetBuffers::new(&rnd, 4, 20).unwrap();
    for (k, s) in train.iter().take(20).enumerate() {
        resets.push(&rnd, 0, s).unwrap(); // familiar
        let other = ring(1, &mut rng);
        resets.push(&rnd, 1, &other).unwrap(); // unseen
        resets
            .push(&rnd, 2, if k % 2 == 0 { s } else { &other })
            .unwrap(); // half and half
    }
    assert_eq!(resets.len(0).unwrap(), 20);
    let e: Vec<Option<Novelty>> = resets.refresh(&rnd).unwrap().to_vec();
    assert!(e[3].is_none(), "empty buffer has no e_i");
    let e: Vec<Novelty> = e[..3].iter().map(|x| x.unwrap()).collect();
    // e_i equals the mean of single-state novelties
    for (i, ei) in e.iter().enumerate() {
        let states = resets.states(i).unwrap();
        let mean: f32 = states
            .chunks_exact(rnd.bev_len())
            .map(|s| rnd.novelty(s).unwrap().raw)
            .sum::<f32>()
            / 20.0;
        assert!(
            (ei.raw - mean).abs() <= 1e-4 * mean,
            "e_{i} {} vs {mean}",
            ei.raw
        );
    }
    assert!(
        e[0].calibrated < e[2].calibrated && e[2].calibrated < e[1].calibrated,
        "{e:?}"
    );
    let mut set = InitialStateSet::new();
    let all = resets.informativeness();
    // a band around buffer 2's e_i: buffer 2, plus the empty buffer 3
    let c = e[2].calibrated;
    let band = Informative {
        lambda1: 0.99 * c,
        lambda2: 1.01 * c,
        units: Units::Calibrated,
        ..Informative::default()
    };
    band.select(all, &mut set).unwrap();
    assert_eq!(set.members(), &[2, 3]);
    // the band in raw units
    let band = Informative {
        lambda1: 0.0,
        lambda2: 1.01 * e[0].raw,
        units: Units::Raw,
        ..Informative::default()
    };
    band.select(all, &mut set).unwrap();
    assert_eq!(set.members(), &[0, 3]);
    // without the empty buffer, a band above every e_i falls back to the nearest (buffer 1)
    let full = &all[..3];
    let above = Informative {
        lambda1: 10.0 * e[1].calibrated,
        lambda2: 20.0 * e[1].calibrated,
        units: Units::Calibrated,
        ..Informative::default()
    };
    above.select(full, &mut set).unwrap();
    assert_eq!(set.members(), &[1]);
    let below = Informative {
        lambda1: -2.0,
        lambda2: -1.0,
        units: Units::Calibrated,
        ..Informative::default()
    };
    below.select(full, &mut set).unwrap();
    assert_eq!(set.members(), &[0]);
    // the uniform sampler ignores e_i
    Uniform.select(all, &mut set).unwrap();
    assert_eq!(set.members(), &[0, 1, 2, 3]);
    // single-threaded refresh agrees with the parallel one
    let mut blob = Vec::new();
    rnd.export(&mut blob);
    let mut one = small_rnd(1, 1, 0);
    one.import(&blob).unwrap();
    let mut resets1 = ResetBuffers::new(&one, 4, 20).unwrap();
    for i in 0..3 {
        for s in resets.states(i).unwrap().chunks_exact(one.bev_len()) {
            resets1.push(&one, i, s).unwrap();
        }
    }
    let e1 = resets1.refresh(&one).unwrap();
    for i in 0..3 {
        let (a, b) = (e1[i].unwrap().raw, e[i].raw);
        assert!((a - b).abs() <= 1e-5 * b, "{a} vs {b}");
    }
}

#[test]
fn sampled_e_i_estimates_the_buffer_mean_and_keeps_the_order() {
    let mut rng = SplitMix64::new(41);
    let train: Vec<Vec<u8>> = (0..96).map(|_| crossing(1, &mut rng)).collect();
    let rnd = trained(1, &train, 120);
    let mut resets = ResetBuffers::new(&rnd, 3, 60).unwrap();
    for (k, s) in train.iter().take(60).enumerate() {
        let other = ring(1, &mut rng);
        resets.push(&rnd, 0, s).unwrap();
        resets.push(&rnd, 1, &other).unwrap();
        resets
            .push(&rnd, 2, if k % 2 == 0 { s } else { &other })
            .unwrap();
    }
    let exact: Vec<f32> = resets
        .refresh(&rnd)
        .unwrap()
        .iter()
        .map(|e| e.unwrap().raw)
        .collect();
    let mut draws = SplitMix64::new(7);
    let mut next = || draws.next_u64();
    let est: Vec<f32> = resets
        .refresh_sampled(&rnd, 40, &mut next)
        .unwrap()
        .iter()
        .map(|e| e.unwrap().raw)
        .collect();
    for i in 0..3 {
        assert!(
            (est[i] - exact[i]).abs() <= 0.2 * exact[i],
            "buffer {i}: sampled {} vs exact {}",
            est[i],
            exact[i]
        );
    }
    assert!(est[0] < est[1], "{est:?}");
    assert_ne!(
        est, exact,
        "40 of 60 states: an estimate, not the exact mean"
    );
    // 0 samples is the exact refresh
    let again = resets.refresh_sampled(&rnd, 0, &mut next).unwrap();
    assert_eq!(again[1].unwrap().raw, exact[1]);
}

#[test]
fn reset_buffers_are_rings_of_fixed_capacity() {
    let rnd = small_rnd(1, 1, 0);
    let mut resets = ResetBuffers::new(&rnd, 2, 3).unwrap();
    for k in 0..5u8 {
        let s = vec![k; rnd.bev_len()];
        resets.push(&rnd, 1, &s).unwrap();
    }
    assert_eq!(resets.len(1).unwrap(), 3);
    assert_eq!(resets.len(0).unwrap(), 0);
    let firsts: Vec<u8> = resets
        .states(1)
        .unwrap()
        .chunks_exact(rnd.bev_len())
        .map(|s| s[0])
        .collect();
    assert_eq!(firsts, vec![3, 4, 2]); // slots 0,1 overwritten by states 3,4
    resets.clear(1).unwrap();
    assert_eq!(resets.len(1).unwrap(), 0);
    assert!(resets.refresh(&rnd).unwrap().iter().all(Option::is_none));
}

#[test]
fn uncalibrated_network_never_aborts_and_keeps_every_initial_state() {
    let rnd = small_rnd(1, 1, 0);
    let mut rng = SplitMix64::new(2);
    let s = ring(1, &mut rng);
    assert_eq!(rnd.calibration_scale(), 0.0);
    assert!(rnd.novelty(&s).unwrap().raw > 0.0);
    assert!(!rnd.should_abort(&s).unwrap());
    let mut resets = ResetBuffers::new(&rnd, 3, 4).unwrap();
    for i in 0..3 {
        resets.push(&rnd, i, &s).unwrap();
    }
    let e = resets.refresh(&rnd).unwrap();
    let mut set = InitialStateSet::new();
    Informative::default().select(e, &mut set).unwrap();
    assert_eq!(set.members(), &[0, 1, 2]);
    let pick = Informative::default()
        .next_initial_state(e, &mut set, &mut || rng.next_u64())
        .unwrap();
    assert!(pick < 3);
}

/// BEVs every `every` steps of rule-based episodes from each initial state of `task`.
fn sim_states(
    task: sim::Task,
    seeds: std::ops::Range<u64>,
    every: usize,
    max_steps: usize,
) -> Vec<Vec<u8>> {
    let mut env = sim::Env::new(task, sim::EnvConfig::default());
    let mut rule_based = sim::RuleBasedAgent::new(&env);
    let mut out = Vec::new();
    for seed in seeds {
        for i in 0..env.num_initial_states() {
            env.reset(i, seed * 131 + i as u64).unwrap();
            for t in 0..max_steps {
                let a = rule_based.act(&env);
                let r = env.step(a);
                if t % every == 0 {
                    let mut bev = vec![0u8; sim::BEV_LEN];
                    env.write_bev(&mut bev).unwrap();
                    out.push(bev);
                }
                if r.done || r.truncated {
                    break;
                }
            }
        }
    }
    out
}

/// Guards the abort rule and the curriculum on real simulator masks: after training on
/// four-way states, new four-way episodes stay familiar while the unseen tasks are clearly
/// novel. Margins asserted: five-way and roundabout mean novelty at least 1.5× that of new
/// four-way episodes, which stay within 1.3× of the training states; in calibrated units
/// fewer than 10 % of new four-way states reach λ₀ = 1.4 while more than 30 % of roundabout
/// states do.
#[test]
fn simulator_states_of_unseen_tasks_are_more_novel_than_trained_ones() {
    assert_eq!(sim::BEV_SIZE, novelty::BEV_SIZE);
    let train = sim_states(sim::Task::FourWay, 0..2, 3, 400);
    let four_new = sim_states(sim::Task::FourWay, 50..51, 7, 400);
    let five = sim_states(sim::Task::FiveWay, 0..1, 7, 400);
    let round = sim_states(sim::Task::Roundabout, 0..1, 7, 400);
    let mut rnd = Rnd::new(
        RndConfig {
            threads: 2,
            // the abort shares below are in training-state units (the reset-state anchor
            // needs reset buffers: `reset_state_anchor_*` in the crate's unit tests)
            calibration_source: Source::TrainingStates,
            ..RndConfig::default()
        },
        sim::BEV_CHANNELS,
    )
    .unwrap();
    let mut trainer = Trainer::new(
        &rnd,
        TrainConfig {
            batch_size: 64,
            ..TrainConfig::default()
        },
    )
    .unwrap();
    let mut buf = ForwardBuffer::new(&rnd, train.len()).unwrap();
    for s in &train {
        buf.push(&mut rnd, s).unwrap();
    }
    let mut rng = SplitMix64::new(9);
    for _ in 0..200 {
        trainer.step(&mut rnd, &mut buf, &mut rng).unwrap();
    }
    let (t, f4, f5, r) = (
        mean_novelty(&rnd, &train),
        mean_novelty(&rnd, &four_new),
        mean_novelty(&rnd, &five),
        mean_novelty(&rnd, &round),
    );
    let share = |states: &[Vec<u8>]| {
        states
            .iter()
            .filter(|s| rnd.should_abort(s).unwrap())
            .count() as f32
            / states.len() as f32
    };
    let (a4, ar) = (share(&four_new), share(&round));
    eprintln!(
        "{} training states; mean raw novelty: trained {t:.4}, new four-way {f4:.4}, five-way {f5:.4}, \
         roundabout {r:.4}; share >= lambda0: new four-way {a4:.2}, roundabout {ar:.2}",
        train.len()
    );
    assert!(f4 < 1.3 * t, "new four-way {f4} vs trained {t}");
    assert!(f5 > 1.5 * f4, "five-way {f5} vs new four-way {f4}");
    assert!(r > 1.5 * f4, "roundabout {r} vs new four-way {f4}");
    assert!(a4 < 0.1, "{a4} of familiar states would abort");
    assert!(ar > 0.3, "only {ar} of roundabout states would abort");
}

/// Cached targets `f(s)` follow the input normaliser: states pushed into the reset buffers
/// (and the forward buffer) early, before the normaliser has settled, have the novelty a fresh
/// computation gives them now — exact `e_i`, sampled `e_i` and the predictor's training batch
/// alike. (With targets frozen at insertion, states kept from the first episodes looked far
/// more novel than they were and inflated the reset-state anchor.)
#[test]
fn cached_targets_are_recomputed_when_the_normaliser_moves() {
    let mut rng = SplitMix64::new(43);
    let early: Vec<Vec<u8>> = (0..8).map(|_| crossing(1, &mut rng)).collect();
    let later: Vec<Vec<u8>> = (0..200).map(|_| ring(1, &mut rng)).collect();
    let mut rnd = small_rnd(2, 1, 3);
    let mut fwd = ForwardBuffer::new(&rnd, 400).unwrap();
    for s in &early {
        fwd.push(&mut rnd, s).unwrap();
    }
    let mut resets = ResetBuffers::new(&rnd, 2, 16).unwrap();
    for s in &early {
        resets.push(&rnd, 0, s).unwrap();
    }
    for _ in 0..16 {
        resets.push(&rnd, 1, &early[0]).unwrap(); // one state 16 times: any sample is exact
    }
    let mut trainer = Trainer::new(
        &rnd,
        TrainConfig {
            batch_size: 16,
            ..TrainConfig::default()
        },
    )
    .unwrap();
    // The normaliser moves a long way: another family of states, 25 times as many.
    for s in &later {
        fwd.push(&mut rnd, s).unwrap();
    }
    let close = |a: f32, b: f32| (a - b).abs() <= 1e-4 * b.abs().max(1e-3);
    let fresh0 = mean_novelty(&rnd, &early);
    let fresh1 = rnd.novelty(&early[0]).unwrap().raw;
    let e = resets.refresh(&rnd).unwrap();
    let (e0, e1) = (e[0].unwrap().raw, e[1].unwrap().raw);
    assert!(close(e0, fresh0), "exact e_0 {e0} vs fresh {fresh0}");
    assert!(close(e1, fresh1), "exact e_1 {e1} vs fresh {fresh1}");
    // the sampled path, on buffers that are all stale again after more forward states
    for s in later.iter().take(50) {
        fwd.push(&mut rnd, s).unwrap();
    }
    let fresh1 = rnd.novelty(&early[0]).unwrap().raw;
    let mut draws = SplitMix64::new(9);
    let e = resets
        .refresh_sampled(&rnd, 4, &mut || draws.next_u64())
        .unwrap();
    let e1 = e[1].unwrap().raw;
    assert!(close(e1, fresh1), "sampled e_1 {e1} vs fresh {fresh1}");
    // Training: a batch's mean novelty (taken before the update) is the fresh one. The
    // buffer holds one state repeated, so whatever the batch draws its mean is known.
    let mut one = ForwardBuffer::new(&rnd, 8).unwrap();
    for _ in 0..8 {
        one.push(&mut rnd, &early[0]).unwrap();
    }
    for s in later.iter().take(50) {
        fwd.push(&mut rnd, s).unwrap(); // moves the normaliser after `one` cached its targets
    }
    let fresh = rnd.novelty(&early[0]).unwrap().raw;
    let report = trainer.step(&mut rnd, &mut one, &mut rng).unwrap();
    assert!(
        close(report.mean_novelty, fresh),
        "training batch novelty {} vs fresh {fresh}",
        report.mean_novelty
    );
}
