//! Profiles read from files: `extends` chains, and what they refuse.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use actor::{ConfigFileError, LocalConfig};
use std::path::PathBuf;

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("av-config-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn extends_lays_the_variant_over_its_base_table_by_table() {
    let d = dir("overlay");
    std::fs::write(
        d.join("base.toml"),
        "sync-every = 7\neval-episodes = 30\n[learner.sac]\nalpha = 0.2\nbatch-size = 32\n",
    )
    .unwrap();
    std::fs::write(
        d.join("mid.toml"),
        "extends = \"base.toml\"\n[learner.sac]\nalpha = 0.05\n",
    )
    .unwrap();
    std::fs::write(
        d.join("top.toml"),
        "extends = \"mid.toml\"\neval-episodes = 5\n",
    )
    .unwrap();
    let c = LocalConfig::from_file(&d.join("top.toml")).unwrap();
    assert_eq!(c.sync_every, 7, "from the base");
    assert_eq!(c.eval_episodes, 5, "the variant wins");
    assert_eq!(
        c.learner.sac.alpha, 0.05,
        "the middle layer wins over the base"
    );
    assert_eq!(c.learner.sac.batch_size, 32, "a table merges key by key");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn extends_refuses_cycles_wrong_types_missing_bases_and_unknown_keys() {
    let d = dir("refuse");
    std::fs::write(d.join("a.toml"), "extends = \"b.toml\"\n").unwrap();
    std::fs::write(d.join("b.toml"), "extends = \"a.toml\"\n").unwrap();
    let e = LocalConfig::from_file(&d.join("a.toml")).unwrap_err();
    assert!(matches!(e, ConfigFileError::Extends { .. }), "{e}");
    std::fs::write(d.join("n.toml"), "extends = 3\n").unwrap();
    let e = LocalConfig::from_file(&d.join("n.toml")).unwrap_err();
    assert!(e.to_string().contains("must be a file name"), "{e}");
    std::fs::write(d.join("m.toml"), "extends = \"missing.toml\"\n").unwrap();
    let e = LocalConfig::from_file(&d.join("m.toml")).unwrap_err();
    assert!(matches!(e, ConfigFileError::Read { ref path, .. } if path.ends_with("missing.toml")));
    std::fs::write(d.join("base.toml"), "sync-every = 7\n").unwrap();
    std::fs::write(d.join("u.toml"), "extends = \"base.toml\"\nsync-evry = 3\n").unwrap();
    let e = LocalConfig::from_file(&d.join("u.toml")).unwrap_err();
    assert!(matches!(e, ConfigFileError::Parse { .. }), "{e}");
    std::fs::remove_dir_all(&d).unwrap();
}

/// The benchmarks' named shapes are the profiles' (so `learner-bench` and `novelty-bench`
/// time what training runs): `table1` is the paper profile, `cpu` the cpu profile.
#[test]
fn benchmark_shapes_are_the_profiles_shapes() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../deploy");
    for s in learner::bench::SHAPES {
        let file = match s.profile {
            "table1" => "profile-paper.toml",
            "cpu" => "profile-cpu.toml",
            other => panic!("unknown profile {other}"),
        };
        let c = LocalConfig::from_file(&dir.join(file)).unwrap();
        let sac = &c.learner.sac;
        assert_eq!(
            (s.hidden, s.batch, s.threads),
            (sac.net.hidden, sac.batch_size, sac.threads),
            "{file}"
        );
        assert_eq!(
            (s.rnd.profile, s.rnd.batch, s.rnd.threads),
            (s.profile, c.rnd_train.batch_size, c.rnd.threads),
            "{file}"
        );
    }
    assert_eq!(
        learner::bench::SHAPES.map(|s| s.rnd),
        novelty::bench::SHAPES
    );
}

#[test]
fn the_cpu_profile_learns_every_hand_over_drive_and_prices_the_failed_ones() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../deploy/profile-cpu.toml");
    let cpu = LocalConfig::from_file(&path).unwrap();
    let h = cpu.hand_over_learning(true);
    assert!(h.learns_from_reset_drive(true) && h.learns_from_reset_drive(false));
    assert_eq!(h.failure_reward(), Some(-50.0));
    assert_eq!(h.abort_bootstrap(), None);
    // A run that trains no forward policy (random driving, the ingest benchmarks) learns
    // none of it, and the defaults are the paper's Algorithm 1.
    assert_eq!(
        cpu.hand_over_learning(false),
        actor::HandOverLearning::default()
    );
    assert_eq!(
        LocalConfig::default().hand_over_learning(true),
        actor::HandOverLearning::default()
    );
}
