//! A full disk under a live run, on a real filesystem: a 560 KiB tmpfs mounted for the run
//! in a private mount namespace (`unshare --map-root-user --mount`, so no root is needed
//! where the kernel allows user namespaces). Where no such filesystem can be mounted, the
//! test says so on stderr and checks nothing.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

mod common;

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::{CONFIG, EXE, Run, read_json, scratch};

/// The tmpfs: room for the run's files (~250 KB with the supervisor's 64 KiB reserve) and one
/// checkpoint of the test network (~240 KB), not for a second one beside it.
const DISK: &str = "size=560k";

/// Runs `script` (with `args` as `$1`…) in a private mount namespace, at most `limit`.
fn in_namespace(script: &str, args: &[&Path], limit: Duration) -> Option<i32> {
    let mut child = Command::new("unshare")
        .args(["--map-root-user", "--mount", "sh", "-c", script, "sh"])
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .ok()?;
    let t0 = Instant::now();
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return s.code();
        }
        if t0.elapsed() > limit {
            // The run's children get SIGTERM when their supervisor dies (PR_SET_PDEATHSIG).
            let _ = child.kill();
            let _ = child.wait();
            panic!("the run on a small filesystem did not end within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

fn checkpoint_folders(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir.join("checkpoints"))
        .map(|d| {
            d.map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// ENOSPC on the learner's checkpoints: the failed periodic ones are retried (the learner is
/// not restarted), the final one ends the run with exit 1 and the cause on stderr, the
/// summary is still written, no temporary checkpoint is left, the last good checkpoint stays
/// intact; once there is room, `--resume` finishes the budget with balanced books.
#[test]
fn a_full_disk_ends_the_run_loudly_and_resume_finishes_it() {
    let root = scratch("full-disk");
    let probe = root.join("probe");
    std::fs::create_dir_all(&probe).unwrap();
    if in_namespace(
        "mount -t tmpfs -o size=64k none \"$1\"",
        &[&probe],
        Duration::from_secs(30),
    ) != Some(0)
    {
        eprintln!("skipped: no tmpfs can be mounted in a user namespace on this machine");
        std::fs::remove_dir_all(&root).unwrap();
        return;
    }
    let disk = root.join("disk");
    let copy = root.join("run");
    std::fs::create_dir_all(&disk).unwrap();
    let cfg = root.join("config.toml");
    // Periodic checkpoints every 0.2 s: on a fast machine the whole run takes ~2 s, and a
    // periodic checkpoint must meet the full disk (and be retried) before the final one.
    let config = CONFIG.replace("checkpoint-every-s = 1.0", "checkpoint-every-s = 0.2");
    assert_ne!(
        config, CONFIG,
        "the test config sets checkpoint-every-s = 1.0"
    );
    std::fs::write(&cfg, config).unwrap();
    let episodes = 600;
    // The run on the small disk; what it left is copied out before the namespace (and its
    // tmpfs) goes away.
    let script = format!(
        "mount -t tmpfs -o {DISK} none \"$1\" || exit 90
         \"$2\" -n 2 --task four-way --method oracle --episodes {episodes} --seed 3 \
           --config \"$3\" --out \"$1/run\" --json > \"$4/stdout\" 2> \"$4/stderr\"
         rc=$?
         cp -a \"$1/run\" \"$5\" || exit 91
         exit $rc"
    );
    let code = in_namespace(
        &script,
        &[&disk, Path::new(EXE), &cfg, &root, &copy],
        Duration::from_secs(300),
    );
    let stderr = std::fs::read_to_string(root.join("stderr")).unwrap_or_default();
    assert_eq!(code, Some(1), "stderr:\n{stderr}");
    assert!(
        stderr.contains("No space left on device"),
        "the cause is named: {stderr}"
    );
    let s = read_json(&copy.join("summary.json"));
    assert!(
        s["failed"]
            .as_str()
            .is_some_and(|f| f.contains("No space left on device")),
        "{s}"
    );
    assert!(
        s["success_rate"].is_null(),
        "no evaluation without a policy"
    );
    assert_eq!(s["learner_restarts"], 0, "{s}");
    let done = s["episodes"].as_u64().unwrap();
    assert_eq!(done, episodes, "the actors finished their budget: {s}");
    let ckpts = checkpoint_folders(&copy);
    assert!(
        ckpts.iter().all(|c| !c.starts_with(".tmp")),
        "temporary checkpoints removed: {ckpts:?}"
    );
    assert_eq!(ckpts.len(), 1, "one good checkpoint fitted: {ckpts:?}");
    let leftovers: Vec<String> = std::fs::read_dir(&copy)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp") || n == "summary.reserve")
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    let log = std::fs::read_to_string(copy.join("logs").join("learner.log")).unwrap();
    assert!(log.contains("checkpoint failed, retrying"), "{log}");
    assert_eq!(
        read_json(&copy.join("pids.json")),
        serde_json::json!([]),
        "no child is left running"
    );

    // On a disk with room: resume finishes the run from that checkpoint (a `Run`: killed,
    // with its children, if the test fails; the folder removed when it passes).
    let child = Command::new(EXE)
        .args(["--resume", "--json", "--out"])
        .arg(&copy)
        .stdout(std::fs::File::create(root.join("stdout")).unwrap())
        .stderr(std::fs::File::create(root.join("stderr")).unwrap())
        .spawn()
        .unwrap();
    let mut run = Run {
        child: Some(child),
        dir: copy.clone(),
        root: root.clone(),
    };
    run.wait_success(Duration::from_secs(300));
    let s = read_json(&copy.join("summary.json"));
    assert_eq!(s["episodes"], episodes, "{s}");
    assert!(s["failed"].is_null(), "{s}");
    assert!(s["success_rate"].is_number(), "{s}");
    assert_eq!(s["segments"].as_array().unwrap().len(), 2, "{s}");
    assert_eq!(s["balanced"], true, "{s}");
    let l = read_json(&copy.join("learner.json"));
    assert_eq!(l["resumed"], true);
    assert!(
        l["resumed_from"].as_str().unwrap().ends_with(&ckpts[0]),
        "{l}"
    );
}
