//! The runtime as its users see it: `spawn-actors` with real child processes over shared
//! memory. Every test has its own run folder (hence its own service prefix), a timeout on
//! every process it starts, and kills what it started if it fails.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

mod common;

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::{CONFIG, EXE, Run, kill9, lines, pid_of, poll, read_json, scratch};
use serde_json::Value;

#[test]
fn a_killed_actor_is_restarted_and_every_count_adds_up() {
    let mut run = Run::start(
        "sigkill",
        &[
            "-n",
            "3",
            "--task",
            "three-way",
            "--method",
            "oracle",
            "--episodes",
            "90",
            "--seed",
            "3",
        ],
    );
    let log = run.dir.join("episodes").join("actor-1.jsonl");
    poll(Duration::from_secs(120), "actor 1's third episode", || {
        (lines(&log).len() >= 3).then_some(())
    });
    let (pid, inc) = pid_of(&run.dir, "actor-1").unwrap();
    assert_eq!(inc, 1);
    kill9(pid);
    let t_kill = Instant::now();
    let (new_pid, new_inc) = poll(Duration::from_secs(10), "the restarted actor", || {
        pid_of(&run.dir, "actor-1").filter(|&(_, i)| i == 2)
    });
    let restart = t_kill.elapsed();
    assert_ne!(new_pid, pid);
    assert_eq!(new_inc, 2);
    assert!(restart < Duration::from_secs(2), "restart took {restart:?}");

    run.wait_success(Duration::from_secs(300));
    let s = run.summary();
    assert_eq!(s["episodes"], 90, "{s}");
    assert_eq!(s["mr_lost"], 1, "the killed episode counts once, as lost");
    assert_eq!(
        s["manual_resets"], 90,
        "oracle: every episode ends in a reset"
    );
    assert_eq!(s["actor_restarts"], 1);
    assert_eq!(s["learner_restarts"], 0);
    let log = lines(&log);
    let lost: Vec<_> = log.iter().filter(|l| l["manual_reset"] == "lost").collect();
    assert_eq!(lost.len(), 1);
    assert_eq!(lost[0]["incarnation"], 1);
    assert!(
        log.iter().any(|l| l["incarnation"] == 2),
        "the restart ran episodes"
    );
    assert_eq!(log.len(), 30, "actor 1's quota, lost episode included");

    // Books: every cleanly ended actor process balances; the killed one's count died with
    // it, but the learner saw some of its transitions.
    let acc = s["accounting"].as_array().unwrap();
    assert_eq!(acc.len(), 4, "{acc:?}");
    for a in acc {
        if a["actor"] == 1 && a["incarnation"] == 1 {
            assert!(a["published"].is_null());
            assert!(a["received"].as_u64().unwrap() > 0);
        } else {
            assert_eq!(a["balanced"], true, "{a}");
            assert_eq!(a["dropped"], 0, "lossless mode drops nothing");
            assert!(a["published"].as_u64().unwrap() > 0);
        }
    }
    let received: u64 = acc.iter().map(|a| a["received"].as_u64().unwrap()).sum();
    assert_eq!(s["transitions_received"].as_u64().unwrap(), received);
    assert!(s["updates"].as_u64().unwrap() > 0);
    assert!(s["success_rate"].is_number());
}

#[test]
fn a_killed_learner_resumes_from_its_checkpoint() {
    let episodes = 1000;
    let mut run = Run::start(
        "learner",
        &[
            "-n",
            "2",
            "--task",
            "three-way",
            "--method",
            "oracle",
            "--episodes",
            &episodes.to_string(),
            "--seed",
            "4",
        ],
    );
    // A periodic checkpoint (written even while batches keep arriving), then the kill.
    let ckpt = run.dir.join("checkpoints");
    poll(Duration::from_secs(120), "a learner checkpoint", || {
        let n = std::fs::read_dir(&ckpt)
            .ok()?
            .flatten()
            .filter(|e| e.file_name().to_string_lossy().starts_with("ckpt-"))
            .count();
        (n > 0).then_some(())
    });
    let (pid, _) = pid_of(&run.dir, "learner").unwrap();
    kill9(pid);
    run.wait_success(Duration::from_secs(300));
    let s = run.summary();
    assert_eq!(s["episodes"], episodes, "{s}");
    assert_eq!(s["learner_restarts"], 1);
    // The books balance across the restart: what the dead learner had acknowledged is
    // received by an earlier learner, what it had not is lost, counted once.
    assert_eq!(s["balanced"], true, "{s}");
    for a in s["accounting"].as_array().unwrap() {
        let n = |k: &str| a[k].as_u64().unwrap();
        assert_eq!(
            n("published"),
            n("received") + n("received_earlier") + n("lost") + n("dropped"),
            "{a}"
        );
    }
    assert!(
        s["transitions_received_by_earlier_learners"]
            .as_u64()
            .unwrap()
            > 0,
        "the first learner acknowledged something before it was killed: {s}"
    );
    let learner = read_json(&run.dir.join("learner.json"));
    assert_eq!(learner["resumed"], true);
    // From a checkpoint of this run (built from the run's configuration, the newest intact).
    let from = learner["resumed_from"].as_str().unwrap();
    assert!(from.starts_with(ckpt.to_str().unwrap()), "{learner}");
    // Replay checkpoints are off by default: the summary says the restart lost the replay.
    assert_eq!(s["replay_checkpointed"], false, "{s}");
    assert_eq!(learner["replay_restored"], 0, "{learner}");
    assert!(learner["updates"].as_u64().unwrap() > 0);
    assert!(run.dir.join("policy.blob").is_file());
    assert!(s["success_rate"].is_number());
    // The learner died mid-run: the actors went on with the restarted one.
    let during = lines(&run.dir.join("metrics.jsonl"))
        .iter()
        .any(|l| l["restarts"] == 1 && l["episodes"].as_u64().unwrap() < episodes);
    assert!(during, "the kill landed before the last episode");
}

/// Ctrl-C as soon as the children are started ends every process cleanly: exit 130, the
/// learner's own report written (the learner of this `ours` run is typically still measuring
/// its novelty unit when the request comes), and no child left running. (The children start
/// with the stop signals blocked, so a request that beats their handlers is pending, not
/// fatal.)
#[test]
fn an_immediate_ctrl_c_stops_every_process_cleanly() {
    let mut run = Run::start(
        "early-stop",
        &[
            "-n",
            "2",
            "--task",
            "four-way",
            "--method",
            "ours",
            "--episodes",
            "50",
            "--seed",
            "6",
        ],
    );
    poll(Duration::from_secs(60), "the children", || {
        pid_of(&run.dir, "learner")
    });
    let read_pids = |dir: &Path| -> Vec<Value> {
        serde_json::from_str(&std::fs::read_to_string(dir.join("pids.json")).unwrap()).unwrap()
    };
    let pids = read_pids(&run.dir);
    let pid = run.child.as_ref().unwrap().id() as i32;
    // SAFETY: a plain syscall on the supervisor this test started.
    assert_eq!(unsafe { libc::kill(pid, libc::SIGINT) }, 0);
    let status = run.wait(Duration::from_secs(120));
    assert_eq!(
        status.code(),
        Some(130),
        "interrupted runs exit 130; stderr:\n{}",
        run.stderr()
    );
    assert_eq!(run.summary()["interrupted"], true);
    assert!(
        run.dir.join("learner.json").is_file(),
        "the learner stopped by itself and wrote its report"
    );
    // Every child the supervisor started is gone, and pids.json lists none.
    assert!(read_pids(&run.dir).is_empty());
    assert!(!pids.is_empty());
    for p in &pids {
        let pid = p["pid"].as_i64().unwrap() as i32;
        // SAFETY: signal 0 only asks whether the process exists.
        let alive = unsafe { libc::kill(pid, 0) } == 0;
        assert!(!alive, "{} (pid {pid}) still runs", p["role"]);
    }
}

/// Both ingest benchmarks (random driving; the policy's inference and the novelty check in
/// the loop) deliver every step, and the inference one does more work per step.
#[test]
fn ingest_only_reports_throughput_without_drops() {
    let ingest = |extra: &[&str]| -> Value {
        let out = Command::new(EXE)
            .args(["--ingest-only", "-n", "2", "--task", "four-way"])
            .args(["--steps", "3000", "--json"])
            .args(extra)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let (plain, inference) = (ingest(&[]), ingest(&["--inference"]));
    for v in [&plain, &inference] {
        assert_eq!(v["n"], 2);
        assert_eq!(v["env_steps"], 3000);
        assert_eq!(v["received"], 3000);
        assert_eq!(v["dropped_samples"], 0);
        assert!(v["env_steps_per_s"].as_f64().unwrap() > 0.0);
    }
    let rate = |v: &Value| v["env_steps_per_s"].as_f64().unwrap();
    assert!(
        rate(&inference) < rate(&plain),
        "a novelty check (~0.3 ms) per step costs: {} vs {}",
        rate(&inference),
        rate(&plain)
    );
    // --inference belongs to the ingest benchmark.
    let alone = bad(&["--inference", "--task", "four-way", "--method", "oracle"]);
    assert_eq!(alone.status.code(), Some(2));
}

fn bad(args: &[&str]) -> Output {
    let mut cmd = Command::new(EXE);
    cmd.args(args);
    let mut child = cmd
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if t0.elapsed() > Duration::from_secs(30) {
            let _ = child.kill();
            panic!("{args:?} did not exit");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    child.wait_with_output().unwrap()
}

fn assert_refused(out: &Output, needle: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "stderr: {err}");
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    assert!(err.contains(needle), "{needle:?} not in {err:?}");
}

/// A command-line error is clap's message in full, naming the argument (a missing `--task`
/// included, which the message's first line alone does not name).
fn assert_refused_by_clap(out: &Output, needle: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "stderr: {err}");
    assert!(err.starts_with("error:"), "{err:?}");
    assert!(err.contains(needle), "{needle:?} not in {err:?}");
}

#[test]
fn bad_input_is_one_line_and_exit_2_with_nothing_started() {
    let root = scratch("bad");
    let dir = root.join("never");
    let d = dir.to_str().unwrap();
    let base = ["--task", "four-way", "--episodes", "5", "--out", d];
    let with = |extra: &[&str]| -> Vec<String> {
        base.iter().chain(extra).map(|s| s.to_string()).collect()
    };
    let run = |args: Vec<String>| bad(&args.iter().map(String::as_str).collect::<Vec<_>>());

    assert_refused_by_clap(&run(with(&["--method", "bogus"])), "bogus");
    assert_refused_by_clap(&bad(&["--method", "oracle", "--out", d]), "--task");
    assert_refused(&run(with(&["--method", "lnt"])), "lnt");
    assert_refused(&run(with(&["--method", "oracle", "-n", "0"])), "-n");
    assert_refused(&run(with(&["--method", "oracle", "-n", "65"])), "-n");
    let unknown = root.join("unknown.toml");
    std::fs::write(&unknown, "no-such-key = 1\n").unwrap();
    assert_refused(
        &run(with(&[
            "--method",
            "oracle",
            "--config",
            unknown.to_str().unwrap(),
        ])),
        "no-such-key",
    );
    let wrong = root.join("wrong.toml");
    std::fs::write(&wrong, "sync-every = \"often\"\n").unwrap();
    assert_refused(
        &run(with(&[
            "--method",
            "oracle",
            "--config",
            wrong.to_str().unwrap(),
        ])),
        "wrong.toml",
    );
    // Out-of-range values are refused up front, naming the key (they used to surface as a
    // learner failing 11 times, or an allocation failure with a backtrace).
    for (name, text, key) in [
        (
            "hidden.toml",
            "[learner.sac.net]\nhidden = 0\n",
            "learner.sac.net.hidden",
        ),
        ("lr.toml", "[learner.sac]\nlr = nan\n", "learner.sac.lr"),
        ("neg.toml", "[learner.sac]\nlr = -1.0\n", "learner.sac.lr"),
        (
            "order.toml",
            "[curriculum]\nlambda1 = 2.0\nlambda2 = 1.0\n",
            "lambda1 <= lambda2",
        ),
        (
            "huge.toml",
            "[learner.replay]\ncapacity = 1000000000000\n",
            "learner.replay.capacity",
        ),
    ] {
        let f = root.join(name);
        std::fs::write(&f, text).unwrap();
        assert_refused(
            &run(with(&[
                "--method",
                "oracle",
                "--config",
                f.to_str().unwrap(),
            ])),
            key,
        );
    }
    // A setting only the in-process brain implements is refused for the method it affects.
    let f = root.join("hold-back.toml");
    std::fs::write(&f, "[learner.predictor]\nhold-back = 20\n").unwrap();
    assert_refused(
        &run(with(&["--method", "ours", "--config", f.to_str().unwrap()])),
        "learner.predictor.hold-back",
    );
    assert!(!dir.exists(), "nothing may be created for refused input");
    assert_refused(
        &bad(&[
            "--task",
            "four-way",
            "--method",
            "oracle",
            "--out",
            "/dev/null/run",
        ]),
        "/dev/null/run",
    );

    // An existing run is never overwritten.
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("manifest.json"), "{\"precious\": true}").unwrap();
    assert_refused(&run(with(&["--method", "oracle"])), "--resume");
    assert_eq!(
        std::fs::read_to_string(dir.join("manifest.json")).unwrap(),
        "{\"precious\": true}"
    );
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn ctrl_c_stops_cleanly_and_resume_finishes_the_budget() {
    let mut run = Run::start(
        "resume",
        &[
            "-n",
            "2",
            "--task",
            "three-way",
            "--method",
            "ours-wo-curr",
            "--episodes",
            "600",
            "--seed",
            "5",
        ],
    );
    let log = run.dir.join("episodes").join("actor-0.jsonl");
    poll(Duration::from_secs(120), "two episodes", || {
        (lines(&log).len() >= 2).then_some(())
    });
    // The live run holds its folder: a resume of it now is refused, naming the holder.
    let pid = run.child.as_ref().unwrap().id() as i32;
    let out = bad(&["--resume", "--out", run.dir.to_str().unwrap()]);
    assert_refused(&out, &format!("in use by another spawn-actors (pid {pid})"));
    // SAFETY: a plain syscall on the supervisor this test started.
    assert_eq!(unsafe { libc::kill(pid, libc::SIGINT) }, 0);
    let status = run.wait(Duration::from_secs(120));
    assert_eq!(status.code(), Some(130), "interrupted runs exit 130");
    let s = run.summary();
    assert_eq!(s["interrupted"], true);
    let done = s["episodes"].as_u64().unwrap();
    assert!(done < 600, "stopped early: {s}");
    let published_before = s["transitions_published"].as_u64().unwrap();
    assert!(published_before > 0, "{s}");
    assert!(
        s["success_rate"].is_null(),
        "no evaluation of an interrupted run"
    );
    assert!(
        run.dir.join("policy.blob").is_file(),
        "final checkpoint and policy"
    );

    // Resume a copy: everything it writes goes into the copy, the source stays as it was.
    let source = run.dir.clone();
    let copy = run.root.join("copy");
    let copied = Command::new("cp")
        .arg("-a")
        .arg(&source)
        .arg(&copy)
        .status()
        .unwrap();
    assert!(copied.success());
    let source_log = std::fs::read(source.join("episodes").join("actor-0.jsonl")).unwrap();
    run.dir = copy;
    let log = run.dir.join("episodes").join("actor-0.jsonl");
    let out = Command::new(EXE)
        .args(["--resume", "--json", "--out"])
        .arg(&run.dir)
        .stdout(std::fs::File::create(run.root.join("stdout")).unwrap())
        .stderr(std::fs::File::create(run.root.join("stderr")).unwrap())
        .spawn()
        .unwrap();
    run.child = Some(out);
    run.wait_success(Duration::from_secs(300));
    let s = run.summary();
    assert_eq!(s["episodes"], 600, "{s}");
    assert_eq!(s["interrupted"], false);
    assert!(s["success_rate"].is_number());
    // One set of books over both segments, and each segment's own.
    let segments = s["segments"].as_array().unwrap();
    assert_eq!(segments.len(), 2, "{s}");
    assert_eq!(segments[0]["interrupted"], true);
    assert_eq!(segments[0]["transitions_published"], published_before);
    let n = |k: &str| s[k].as_u64().unwrap();
    assert_eq!(
        n("transitions_published"),
        published_before + segments[1]["transitions_published"].as_u64().unwrap()
    );
    assert_eq!(
        n("transitions_published"),
        n("transitions_received")
            + n("transitions_received_by_earlier_learners")
            + n("transitions_lost")
            + n("dropped_samples"),
        "{s}"
    );
    assert_eq!(s["balanced"], true, "{s}");
    assert_eq!(read_json(&run.dir.join("learner.json"))["resumed"], true);
    let incarnations: Vec<u64> = lines(&log)
        .iter()
        .map(|l| l["incarnation"].as_u64().unwrap())
        .collect();
    assert!(
        incarnations.contains(&1) && incarnations.contains(&2),
        "{incarnations:?}"
    );
    // A finished run has nothing to resume; a flag that would change a run is refused.
    let d = run.dir.to_str().unwrap();
    assert_refused(
        &bad(&["--resume", "--out", d]),
        "already finished its budget of 600 episodes",
    );
    assert_refused(
        &bad(&["--resume", "--out", d, "-n", "5", "--task", "detour"]),
        "--task, -n would change it",
    );
    // The folder the run was copied from: not written by the resume.
    assert_eq!(
        std::fs::read(source.join("episodes").join("actor-0.jsonl")).unwrap(),
        source_log
    );
    assert_eq!(read_json(&source.join("summary.json"))["interrupted"], true);
    let m = read_json(&run.dir.join("manifest.json"));
    assert_eq!(
        Path::new(m["config"]["out-dir"].as_str().unwrap()),
        std::path::absolute(&run.dir).unwrap()
    );
}

/// More actors than episodes: the actors without a share run none, and the run ends with
/// exactly its budget.
#[test]
fn more_actors_than_episodes_run_exactly_the_budget() {
    let mut run = Run::start(
        "tiny-budget",
        &[
            "-n",
            "3",
            "--task",
            "four-way",
            "--method",
            "random",
            "--episodes",
            "2",
            "--seed",
            "2",
        ],
    );
    run.wait_success(Duration::from_secs(180));
    let s = run.summary();
    assert_eq!(s["episodes"], 2, "{s}");
    assert!(lines(&run.dir.join("episodes").join("actor-2.jsonl")).is_empty());
}

/// The rule-based drive's transitions SAC learns from under the probe settings travel to the
/// learner on the forward stream as reset-to-goal records. `learn-from-reset-drive`: the
/// learner receives every forward transition plus at least one and at most `reset_steps`
/// more per timed-out episode — and no more than the forward transitions under the paper's
/// setting. `bootstrap-aborts` and `hand-over-failure-reward` on `ours`: besides each
/// aborted state, exactly one hand-over transition per abort, and three (one per action)
/// per abort whose hand-over ended in a manual reset.
#[test]
fn the_rule_based_drives_sac_learns_from_reach_the_learner() {
    let args = |method: &'static str| {
        [
            "-n",
            "2",
            "--task",
            "four-way",
            "--method",
            method,
            "--episodes",
            "8",
            "--seed",
            "4",
        ]
    };
    let max_steps = 300; // CONFIG's step limit
    let received_beyond_forward = |config: &str, name: &str, method: &'static str| {
        let mut run = Run::start_with(name, &args(method), config);
        run.wait_success(Duration::from_secs(300));
        let s = run.summary();
        assert_eq!(s["episodes"], 8, "{s}");
        for a in s["accounting"].as_array().unwrap() {
            assert_eq!(a["balanced"], true, "{a}");
        }
        let episodes: Vec<Value> = (0..2)
            .flat_map(|k| lines(&run.dir.join("episodes").join(format!("actor-{k}.jsonl"))))
            .collect();
        assert_eq!(episodes.len(), 8);
        let forward: u64 = episodes
            .iter()
            .map(|e| e["forward_steps"].as_u64().unwrap())
            .sum();
        let timed_out: Vec<u64> = episodes
            .iter()
            .filter(|e| e["reached_goal"] == false && e["forward_steps"] == max_steps)
            .map(|e| e["reset_steps"].as_u64().unwrap())
            .collect();
        let aborted = |failed: bool| {
            episodes
                .iter()
                .filter(|e| e["aborted"] == true && (!failed || !e["manual_reset"].is_null()))
                .count() as u64
        };
        let received = s["transitions_received"].as_u64().unwrap();
        assert!(received >= forward, "{received} < {forward}");
        (received - forward, timed_out, aborted(false), aborted(true))
    };
    let (beyond, timed_out, ..) = received_beyond_forward(
        &format!("learn-from-reset-drive = \"time-outs\"\n{CONFIG}"),
        "reset-drive",
        "ours-wo-curr",
    );
    assert!(!timed_out.is_empty(), "no forward time-out: nothing tested");
    let most: u64 = timed_out.iter().sum();
    assert!(
        beyond >= timed_out.len() as u64 && beyond <= most,
        "{beyond} reset-drive transitions for {} time-outs of {most} reset steps",
        timed_out.len()
    );
    let (beyond, ..) = received_beyond_forward(CONFIG, "reset-drive-off", "ours-wo-curr");
    assert_eq!(
        beyond, 0,
        "the paper's setting sends forward transitions only"
    );
    // The aborted state itself is one record per abort under every setting.
    let (beyond, _, aborts, failed) = received_beyond_forward(
        &format!("bootstrap-aborts = true\nhand-over-failure-reward = -50.0\n{CONFIG}"),
        "hand-overs",
        "ours",
    );
    assert!(aborts > 0, "no abort: nothing tested");
    assert_eq!(
        beyond,
        2 * aborts + 3 * failed,
        "{aborts} aborts, {failed} failed"
    );
}

/// The chaos test: one `ours` run (learner, curriculum daemon and three actors) while actors
/// are SIGKILLed 10 times, the learner twice and the curriculum daemon once, each kill
/// landing on a live process after the previous victim was restarted. The run still ends
/// with exit 0 and exactly its episode budget, every restart counted, and every actor
/// process that reported has balanced books (published = received + received by earlier
/// learners + lost + dropped).
#[test]
fn chaos_kills_leave_an_exact_budget_and_balanced_books() {
    let config =
        format!("{CONFIG}[rnd]\nthreads = 1\nunit-updates = 40\n[rnd-train]\nbatch-size = 16\n");
    let episodes = 120;
    let mut run = Run::start_with(
        "chaos",
        &[
            "-n",
            "3",
            "--task",
            "three-way",
            "--method",
            "ours",
            "--episodes",
            &episodes.to_string(),
            "--seed",
            "8",
        ],
        &config,
    );
    poll(
        Duration::from_secs(180),
        "every actor's first episode",
        || {
            (0..3)
                .all(|id| {
                    !lines(&run.dir.join("episodes").join(format!("actor-{id}.jsonl"))).is_empty()
                })
                .then_some(())
        },
    );
    // Actors 0, 1, 2 in turn (a = actor kill), the learner (L) and the daemon (C) between.
    let schedule = [
        "a", "a", "L", "a", "a", "a", "C", "a", "a", "L", "a", "a", "a",
    ];
    let mut next_actor = 0;
    for what in schedule {
        let role = match what {
            "L" => "learner".to_string(),
            "C" => "curriculum".to_string(),
            _ => {
                next_actor = (next_actor + 1) % 3;
                format!("actor-{next_actor}")
            }
        };
        // The pid on record may have just exited (an actor at the end of its quota, say):
        // then the next one on record is the target. A process that died on its own is
        // caught by the restart counts below.
        let (pid, inc) = poll(Duration::from_secs(60), &format!("{role} killed"), || {
            let (pid, inc) = pid_of(&run.dir, &role)?;
            // SAFETY: a plain syscall on a pid our run started.
            (unsafe { libc::kill(pid, libc::SIGKILL) } == 0).then_some((pid, inc))
        });
        poll(
            Duration::from_secs(60),
            &format!("{role} restarted"),
            || pid_of(&run.dir, &role).filter(|&(p, i)| p != pid && i > inc),
        );
        // Let the restarted process get going (a learner reloads its checkpoint).
        std::thread::sleep(Duration::from_millis(200));
    }
    let done_during = lines(&run.dir.join("metrics.jsonl"))
        .last()
        .map_or(0, |l| l["episodes"].as_u64().unwrap());
    assert!(
        done_during < episodes,
        "every kill landed before the budget was done"
    );
    run.wait_success(Duration::from_secs(900));
    let s = run.summary();
    assert_eq!(s["episodes"], episodes, "{s}");
    assert_eq!(s["actor_restarts"], 10, "{s}");
    assert_eq!(s["learner_restarts"], 2, "{s}");
    assert_eq!(s["curriculum_restarts"], 1, "{s}");
    assert_eq!(s["balanced"], true, "{s}");
    let acc = s["accounting"].as_array().unwrap();
    assert_eq!(acc.len(), 13, "3 first processes and 10 restarts: {acc:?}");
    let reported = acc.iter().filter(|a| !a["published"].is_null()).count();
    assert_eq!(
        reported, 3,
        "the killed processes' counts died with them: {acc:?}"
    );
    for a in acc.iter().filter(|a| !a["published"].is_null()) {
        let n = |k: &str| a[k].as_u64().unwrap();
        assert_eq!(
            n("published"),
            n("received") + n("received_earlier") + n("lost") + n("dropped"),
            "{a}"
        );
    }
    assert!(s["success_rate"].is_number());
}
