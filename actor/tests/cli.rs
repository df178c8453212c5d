//! `actor local` as its users run it.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use std::process::Command;

const EXE: &str = env!("CARGO_BIN_EXE_actor");

/// A second `actor local` into the same folder is refused and leaves the first run's files
/// as they were.
#[test]
fn a_folder_that_holds_a_run_is_never_overwritten() {
    let dir = std::env::temp_dir().join(format!("av-actor-local-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let cfg = dir.with_extension("toml");
    std::fs::write(&cfg, "eval-episodes = 2\n").unwrap();
    let local = || {
        Command::new(EXE)
            .args(["local", "--task", "four-way", "--method", "random"])
            .args(["--episodes", "1", "--json", "--config"])
            .arg(&cfg)
            .arg("--out")
            .arg(&dir)
            .output()
            .unwrap()
    };
    let first = local();
    assert!(first.status.success(), "{first:?}");
    let summary = std::fs::read(dir.join("summary.json")).unwrap();
    let second = local();
    let err = String::from_utf8_lossy(&second.stderr);
    assert_eq!(second.status.code(), Some(2), "{err}");
    assert!(err.contains("already holds a run"), "{err}");
    assert_eq!(std::fs::read(dir.join("summary.json")).unwrap(), summary);
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_file(&cfg);
}

/// Out-of-range values are one line and exit 2 before anything is allocated or written: a
/// replay larger than the machine used to abort with an allocation failure and a backtrace.
#[test]
fn bad_values_are_refused_before_anything_starts() {
    let dir = std::env::temp_dir().join(format!("av-actor-bad-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for (name, text, key) in [
        (
            "huge",
            "[learner.replay]\ncapacity = 1000000000000\n",
            "learner.replay.capacity",
        ),
        ("lr", "[learner.sac]\nlr = -1.0\n", "learner.sac.lr"),
        (
            "batch",
            "[learner.sac]\nbatch-size = 0\n",
            "learner.sac.batch-size",
        ),
    ] {
        let cfg = dir.join(format!("{name}.toml"));
        std::fs::write(&cfg, text).unwrap();
        let out = Command::new(EXE)
            .args([
                "local", "--task", "four-way", "--method", "oracle", "--config",
            ])
            .arg(&cfg)
            .arg("--out")
            .arg(dir.join(name))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{name}: {err}");
        assert!(err.contains(key), "{name}: {err}");
        assert!(!dir.join(name).exists(), "{name}: nothing written");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A reader that closes the pipe early (`actor local … --json | head -c 100`) ends the
/// process quietly, by SIGPIPE as `cat` would end, with its run files written: printing
/// the summary used to panic with a backtrace.
#[cfg(unix)]
#[test]
fn a_closed_stdout_ends_the_run_without_a_panic() {
    use std::os::unix::process::ExitStatusExt;
    use std::process::Stdio;
    let dir = std::env::temp_dir().join(format!("av-actor-pipe-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let cfg = dir.with_extension("toml");
    std::fs::write(&cfg, "eval-episodes = 2\n").unwrap();
    let mut child = Command::new(EXE)
        .args(["local", "--task", "four-way", "--method", "random"])
        .args(["--episodes", "1", "--json", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take()); // the reader is gone before anything is printed
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(
        out.status.signal(),
        Some(libc::SIGPIPE),
        "{:?} {err}",
        out.status
    );
    assert!(dir.join("summary.json").exists());
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_file(&cfg);
}
