//! Checkpoint/resume exactness and refusal of bad checkpoints.

use std::fs;
use std::path::{Path, PathBuf};

use learner::{CheckpointError, Error, Rng, Trainer, TrainerConfig, Transition, latest_checkpoint};

fn scratch(name: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("learner-it-{name}-{}", std::process::id()));
    let _ = fs::remove_dir_all(&p);
    p
}

fn cfg(obs: usize, auto_alpha: bool) -> TrainerConfig {
    let mut c = TrainerConfig::default();
    c.sac.net.obs_dim = obs;
    c.sac.net.hidden = 32;
    c.sac.batch_size = 16;
    c.sac.threads = 1;
    c.sac.auto_alpha = auto_alpha;
    c.replay.capacity = 150;
    c.replay.bev_len = 4;
    c.warmup = 16;
    c.checkpoint_replay = true;
    c
}

/// Inserts `n` pseudo-random transitions (from `rng`) and runs the owed updates.
fn feed(t: &mut Trainer, rng: &mut Rng, n: usize) -> Result<(), Error> {
    let d = t.config().sac.net.obs_dim;
    for _ in 0..n {
        let o: Vec<f32> = (0..d).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let o2: Vec<f32> = (0..d).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let bev = [rng.below(256) as u8; 4];
        let action = rng.below(3) as usize;
        let done = rng.below(10) == 0;
        t.insert(&Transition {
            obs: &o,
            bev: &bev,
            action,
            reward: rng.uniform(-1.0, 1.0),
            next_obs: &o2,
            done,
            truncated: !done && rng.below(10) == 0,
        })?;
        t.train_pending()?;
    }
    Ok(())
}

fn weights(t: &Trainer) -> Vec<(String, Vec<u32>)> {
    t.agent()
        .named_parameters()
        .into_iter()
        .map(|n| (n.name, n.data.iter().map(|x| x.to_bits()).collect()))
        .collect()
}

/// Guards exact resume: a resumed trainer must continue bit for bit like the original
/// (weights, target weights, Adam moments and step, temperature, sampler RNG, replay ring,
/// update credit). The ring wraps (capacity 150 < 200 inserts) to cover the head position.
#[test]
fn resume_continues_bit_identically() -> Result<(), Error> {
    for auto_alpha in [false, true] {
        let root = scratch(&format!("resume-{auto_alpha}"));
        let mut a = Trainer::new(cfg(6, auto_alpha))?;
        let mut data = Rng::new(3);
        feed(&mut a, &mut data, 200)?;
        let dir = a.save_checkpoint(&root)?;
        let data_at_ckpt = data.clone();
        feed(&mut a, &mut data, 40)?;

        let mut b = Trainer::resume(&root)?;
        assert_eq!(latest_checkpoint(&root).ok(), Some(dir));
        let mut data_b = data_at_ckpt;
        feed(&mut b, &mut data_b, 40)?;
        assert_eq!(a.agent().updates(), b.agent().updates());
        assert_eq!(a.agent().alpha().to_bits(), b.agent().alpha().to_bits());
        assert!(
            weights(&a) == weights(&b),
            "weights differ after resume (auto-alpha {auto_alpha})"
        );
        if auto_alpha {
            assert_ne!(a.agent().alpha(), 0.4, "temperature was tuned");
        }
        let _ = fs::remove_dir_all(&root);
    }
    Ok(())
}

fn saved(name: &str, obs: usize) -> Result<(PathBuf, PathBuf), Error> {
    let root = scratch(name);
    let mut t = Trainer::new(cfg(obs, false))?;
    feed(&mut t, &mut Rng::new(1), 40)?;
    let dir = t.save_checkpoint(&root)?;
    Ok((root, dir))
}

/// Guards against loading weights into a network of another shape.
#[test]
fn checkpoint_of_another_shape_is_refused_naming_both() -> Result<(), Error> {
    let (root, dir) = saved("shape", 6)?;
    let mut other = Trainer::new(cfg(8, false))?;
    match other.load_checkpoint(&dir) {
        Err(Error::Checkpoint(e @ CheckpointError::LayoutMismatch { .. })) => {
            let msg = e.to_string();
            assert!(msg.contains("obs=6") && msg.contains("obs=8"), "{msg}");
        }
        r => panic!("expected a layout mismatch, got {r:?}"),
    }
    let _ = fs::remove_dir_all(&root);
    Ok(())
}

fn expect_refused(
    dir: &Path,
    what: &str,
    ok: impl Fn(&CheckpointError) -> bool,
) -> Result<(), Error> {
    let before = Trainer::new(cfg(6, false))?;
    let mut t = Trainer::new(cfg(6, false))?;
    match t.load_checkpoint(dir) {
        Err(Error::Checkpoint(e)) if ok(&e) => eprintln!("{what}: refused with: {e}"),
        r => panic!("{what}: expected refusal, got {r:?}"),
    }
    assert!(
        weights(&t) == weights(&before),
        "{what}: a refused checkpoint must change nothing"
    );
    Ok(())
}

/// Guards against half-written or damaged files being loaded.
#[test]
fn truncated_or_corrupt_files_are_refused() -> Result<(), Error> {
    let (root, dir) = saved("damage", 6)?;
    let net = dir.join("networks.safetensors");
    let good = fs::read(&net).map_err(|e| Error::Config(e.to_string()))?;
    let write = |bytes: &[u8]| fs::write(&net, bytes).map_err(|e| Error::Config(e.to_string()));

    write(&good[..good.len() / 2])?;
    expect_refused(&dir, "truncated networks", |e| {
        matches!(e, CheckpointError::Length { .. })
    })?;

    let mut flipped = good.clone();
    let k = flipped.len() - 10;
    flipped[k] ^= 0x40;
    write(&flipped)?;
    expect_refused(&dir, "flipped byte", |e| {
        matches!(e, CheckpointError::Checksum { .. })
    })?;

    write(&good)?;
    let manifest = dir.join("manifest.json");
    let text = fs::read_to_string(&manifest).map_err(|e| Error::Config(e.to_string()))?;
    fs::write(&manifest, &text[..text.len() / 3]).map_err(|e| Error::Config(e.to_string()))?;
    expect_refused(&dir, "truncated manifest", |e| {
        matches!(e, CheckpointError::Manifest { .. })
    })?;
    fs::write(&manifest, text).map_err(|e| Error::Config(e.to_string()))?;
    assert!(
        Trainer::resume(&root).is_ok(),
        "the repaired checkpoint loads again"
    );
    let _ = fs::remove_dir_all(&root);
    Ok(())
}

/// Guards the crash story: an interrupted write (a leftover temporary folder) is ignored, a
/// failed step halts training and refuses to checkpoint, and the last good one still loads.
#[test]
fn last_good_checkpoint_survives_crash_and_divergence() -> Result<(), Error> {
    let root = scratch("crash");
    let mut t = Trainer::new(cfg(6, false))?;
    feed(&mut t, &mut Rng::new(2), 30)?;
    let good = t.save_checkpoint(&root)?;
    // A crash in the middle of the next save leaves only a hidden temporary folder.
    let partial = root.join(".tmp-ckpt-999999999999-999999999999-1");
    fs::create_dir_all(&partial).map_err(|e| Error::Config(e.to_string()))?;
    fs::write(partial.join("networks.safetensors"), b"partial")
        .map_err(|e| Error::Config(e.to_string()))?;
    assert_eq!(latest_checkpoint(&root).ok(), Some(good.clone()));

    // A huge reward makes the critic loss overflow to infinity.
    let o = [0.5f32; 6];
    let huge = Transition {
        obs: &o,
        bev: &[0; 4],
        action: 0,
        reward: 3e38,
        next_obs: &o,
        done: true,
        truncated: false,
    };
    for _ in 0..150 {
        t.insert(&huge)?;
    }
    match t.train_step() {
        Err(Error::Train(learner::TrainError::NonFiniteLoss { loss, .. })) => {
            assert_eq!(loss, "critic")
        }
        r => panic!("expected a non-finite loss, got {r:?}"),
    }
    assert!(t.halted().is_some());
    assert!(matches!(
        t.save_checkpoint(&root),
        Err(Error::Checkpoint(CheckpointError::Halted(_)))
    ));
    assert_eq!(latest_checkpoint(&root).ok(), Some(good));
    assert!(Trainer::resume(&root).is_ok());
    let _ = fs::remove_dir_all(&root);
    Ok(())
}

/// Guards the retention rule: only `keep-checkpoints` complete checkpoints remain.
#[test]
fn old_checkpoints_are_pruned() -> Result<(), Error> {
    let root = scratch("prune");
    let mut t = Trainer::new(TrainerConfig {
        checkpoint_replay: false,
        ..cfg(6, false)
    })?;
    let mut rng = Rng::new(4);
    for _ in 0..4 {
        feed(&mut t, &mut rng, 20)?;
        t.save_checkpoint(&root)?;
    }
    t.save_checkpoint(&root)?; // same counters twice: replaced, not duplicated
    let n = fs::read_dir(&root)
        .map_err(|e| Error::Config(e.to_string()))?
        .count();
    assert_eq!(n, 2);
    let r = Trainer::resume(&root)?;
    assert_eq!(r.replay().len(), 0, "replay not saved");
    assert_eq!(r.agent().updates(), t.agent().updates());
    let _ = fs::remove_dir_all(&root);
    Ok(())
}

/// Guards the restart of a learner killed before any data arrived: a checkpoint of a fresh
/// trainer (empty replay, no updates) resumes, and the resumed trainer then trains normally.
#[test]
fn a_checkpoint_before_any_data_resumes() -> Result<(), Error> {
    let root = scratch("empty");
    let a = Trainer::new(cfg(6, true))?;
    a.save_checkpoint(&root)?;
    let mut b = Trainer::resume(&root)?;
    assert_eq!(b.agent().updates(), 0);
    feed(&mut b, &mut Rng::new(5), 40)?;
    assert!(b.agent().updates() > 0);
    let _ = fs::remove_dir_all(&root);
    Ok(())
}

/// Guards the fallback of resume: the newest checkpoint corrupted after its manifest was
/// written (a flipped byte) is skipped with its cause, the older intact one loads — bit for
/// bit the state saved then — and a trainer of another width refuses every checkpoint with
/// both layouts named instead of loading one it cannot run.
#[test]
fn resume_falls_back_to_the_older_intact_checkpoint_and_checks_the_width() -> Result<(), Error> {
    let root = scratch("fallback");
    let mut t = Trainer::new(cfg(6, false))?;
    feed(&mut t, &mut Rng::new(3), 40)?;
    let older = t.save_checkpoint(&root)?;
    let at_older = weights(&t);
    feed(&mut t, &mut Rng::new(4), 20)?;
    let newer = t.save_checkpoint(&root)?;
    assert_ne!(older, newer);
    let net = newer.join("networks.safetensors");
    let mut bytes = fs::read(&net).map_err(|e| Error::Config(e.to_string()))?;
    let k = bytes.len() - 9;
    bytes[k] ^= 0x40;
    fs::write(&net, &bytes).map_err(|e| Error::Config(e.to_string()))?;

    let mut fresh = Trainer::new(cfg(6, false))?;
    let r = fresh.load_latest(&root)?;
    assert_eq!(r.dir, older);
    assert_eq!(r.skipped.len(), 1);
    assert_eq!(r.skipped[0].0, newer);
    assert!(r.skipped[0].1.contains("checksum"), "{}", r.skipped[0].1);
    assert_eq!(weights(&fresh), at_older);
    assert_eq!(weights(&Trainer::resume(&root)?), at_older);

    let mut wide_cfg = cfg(6, false);
    wide_cfg.sac.net.hidden = 64;
    let mut wide = Trainer::new(wide_cfg)?;
    match wide.load_latest(&root) {
        Err(Error::Checkpoint(CheckpointError::NoneIntact { why, .. })) => {
            assert!(why.contains("layout mismatch"), "{why}")
        }
        r => panic!("expected every checkpoint refused, got {r:?}"),
    }
    let empty = scratch("fallback-empty");
    fs::create_dir_all(&empty).map_err(|e| Error::Config(e.to_string()))?;
    assert!(matches!(
        Trainer::new(cfg(6, false))?.load_latest(&empty),
        Err(Error::Checkpoint(CheckpointError::NotFound(_)))
    ));
    let _ = fs::remove_dir_all(&root);
    let _ = fs::remove_dir_all(&empty);
    Ok(())
}
