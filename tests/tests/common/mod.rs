//! What the cross-process tests share: the runtime under test, a small fast configuration,
//! scratch folders, a supervised run that is killed if its test fails, and readers of the
//! run folder's files.

#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)] // each test file uses a part

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus};
use std::time::{Duration, Instant};

use serde_json::Value;

pub(crate) const EXE: &str = env!("CARGO_BIN_EXE_spawn-actors-under-test");

/// A small, fast training configuration.
pub(crate) const CONFIG: &str = r#"
sync-every = 20
eval-episodes = 4
[env]
max-steps = 300
[learner]
updates-per-insert = 0.05
warmup = 64
[learner.sac]
batch-size = 32
threads = 1
[learner.sac.net]
hidden = 32
[runtime]
checkpoint-every-s = 1.0
progress-every-s = 0.2
"#;

pub(crate) fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("av-runtime-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A running `spawn-actors`: killed (and its children with it) if the test fails.
pub(crate) struct Run {
    pub(crate) child: Option<Child>,
    pub(crate) dir: PathBuf,
    pub(crate) root: PathBuf,
}

impl Run {
    pub(crate) fn start(name: &str, args: &[&str]) -> Run {
        Run::start_with(name, args, CONFIG)
    }

    /// [`Run::start`] with another configuration file.
    pub(crate) fn start_with(name: &str, args: &[&str], config: &str) -> Run {
        let root = scratch(name);
        let cfg = root.join("config.toml");
        std::fs::write(&cfg, config).unwrap();
        let dir = root.join("run");
        // Files, not pipes: a pipe nobody reads would block a chatty child.
        let stdout = std::fs::File::create(root.join("stdout")).unwrap();
        let stderr = std::fs::File::create(root.join("stderr")).unwrap();
        let child = Command::new(EXE)
            .args(args)
            .arg("--config")
            .arg(&cfg)
            .arg("--out")
            .arg(&dir)
            .arg("--json")
            .stdout(stdout)
            .stderr(stderr)
            .spawn()
            .unwrap();
        Run {
            child: Some(child),
            dir,
            root,
        }
    }

    /// Waits for the run to end (at most `limit`) and asserts that it succeeded; a failure
    /// names the status and quotes the run's stderr.
    pub(crate) fn wait_success(&mut self, limit: Duration) {
        let status = self.wait(limit);
        assert!(
            status.success(),
            "spawn-actors failed: {status}; stderr:\n{}",
            self.stderr()
        );
    }

    /// What the run has written to stderr so far.
    pub(crate) fn stderr(&self) -> String {
        std::fs::read_to_string(self.root.join("stderr")).unwrap_or_default()
    }

    /// Waits for the run to end (at most `limit`), returning its status.
    pub(crate) fn wait(&mut self, limit: Duration) -> ExitStatus {
        let mut child = self.child.take().unwrap();
        wait_child(&mut child, limit, || {
            format!(
                "spawn-actors did not finish within {limit:?}; logs in {}; stderr:\n{}",
                self.dir.display(),
                self.stderr()
            )
        })
    }

    pub(crate) fn summary(&self) -> Value {
        read_json(&self.dir.join("summary.json"))
    }
}

impl Drop for Run {
    fn drop(&mut self) {
        if let Some(c) = self.child.as_mut() {
            // The children get SIGTERM when their supervisor dies (PR_SET_PDEATHSIG).
            let _ = c.kill();
            let _ = c.wait();
        }
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.root);
        }
    }
}

/// Waits for `child` to end (at most `limit`; then panics with `why()`), returning its
/// status. On a panic the caller's guard kills it.
pub(crate) fn wait_child(
    child: &mut Child,
    limit: Duration,
    why: impl FnOnce() -> String,
) -> ExitStatus {
    let t0 = Instant::now();
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return s;
        }
        if t0.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{}", why());
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

pub(crate) fn read_json(p: &Path) -> Value {
    let text = std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    serde_json::from_str(&text).unwrap()
}

pub(crate) fn lines(p: &Path) -> Vec<Value> {
    std::fs::read_to_string(p)
        .unwrap_or_default()
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// Polls `f` every 10 ms until it returns `Some`, at most `limit`.
pub(crate) fn poll<T>(limit: Duration, what: &str, mut f: impl FnMut() -> Option<T>) -> T {
    let t0 = Instant::now();
    loop {
        if let Some(v) = f() {
            return v;
        }
        assert!(
            t0.elapsed() < limit,
            "timed out after {limit:?} waiting for {what}"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

pub(crate) fn pid_of(dir: &Path, role: &str) -> Option<(i32, u64)> {
    let v: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("pids.json")).ok()?).ok()?;
    v.as_array()?.iter().find(|e| e["role"] == role).map(|e| {
        (
            e["pid"].as_i64().unwrap() as i32,
            e["incarnation"].as_u64().unwrap(),
        )
    })
}

pub(crate) fn kill9(pid: i32) {
    // SAFETY: a plain syscall on a pid our run started.
    assert_eq!(unsafe { libc::kill(pid, libc::SIGKILL) }, 0);
}
