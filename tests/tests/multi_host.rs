//! Two hosts on one machine: the learner host in one network namespace, the actor host in
//! another, joined by a veth pair with their own addresses; the actor host also in its own
//! mount namespace with a private /dev/shm and /tmp/iceoryx2, so nothing crosses between
//! them but TCP over the veth. Needs root (CI runs as root): a test that cannot create the
//! namespaces fails and says so. Each test has its own namespaces, addresses and folders,
//! a timeout on every process, and removes its namespaces when it ends, failed or not.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use common::{CONFIG, EXE, kill9, lines, poll, read_json, scratch, wait_child};
use serde_json::Value;

/// Two network namespaces joined by a veth pair: `10.231.<k>.1` (learner) and `.2` (actors).
struct Hosts {
    learner_ns: String,
    actor_ns: String,
    k: u8,
}

fn ip(args: &[&str]) -> Result<(), String> {
    let out = Command::new("ip")
        .args(args)
        .output()
        .map_err(|e| format!("cannot run `ip` (iproute2): {e}"))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(format!(
            "`ip {}` failed: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr).trim()
        ))
    }
}

impl Hosts {
    fn new(k: u8) -> Hosts {
        let tag = format!("{}{k}", std::process::id() % 100_000);
        let h = Hosts {
            learner_ns: format!("avl{tag}"),
            actor_ns: format!("ava{tag}"),
            k,
        };
        let (va, vb) = (format!("avx{tag}"), format!("avy{tag}"));
        let la = format!("10.231.{k}.1/24");
        let lb = format!("10.231.{k}.2/24");
        let setup = || -> Result<(), String> {
            ip(&["netns", "add", &h.learner_ns])?;
            ip(&["netns", "add", &h.actor_ns])?;
            ip(&["link", "add", &va, "type", "veth", "peer", "name", &vb])?;
            ip(&["link", "set", &va, "netns", &h.learner_ns])?;
            ip(&["link", "set", &vb, "netns", &h.actor_ns])?;
            ip(&["-n", &h.learner_ns, "addr", "add", &la, "dev", &va])?;
            ip(&["-n", &h.actor_ns, "addr", "add", &lb, "dev", &vb])?;
            for (ns, dev) in [(&h.learner_ns, &va), (&h.actor_ns, &vb)] {
                ip(&["-n", ns, "link", "set", dev, "up"])?;
                ip(&["-n", ns, "link", "set", "lo", "up"])?;
            }
            Ok(())
        };
        if let Err(e) = setup() {
            panic!(
                "cannot create the two hosts' network namespaces ({e}); this test needs root \
                 and iproute2, as CI has"
            );
        }
        h
    }

    fn endpoint(&self) -> String {
        format!("tcp/10.231.{}.1:7447", self.k)
    }

    /// `exe args…` inside the learner host's namespace.
    fn learner(&self, args: &[String], root: &Path, name: &str) -> Child {
        let mut cmd = Command::new("ip");
        cmd.args(["netns", "exec", &self.learner_ns, EXE])
            .args(args);
        start(cmd, root, name)
    }

    /// `exe args…` inside the actor host's namespaces (network, and a mount namespace with
    /// its own /dev/shm and /tmp/iceoryx2).
    fn actors(&self, args: &[String], root: &Path, name: &str) -> Child {
        let quoted: Vec<String> = std::iter::once(EXE.to_owned())
            .chain(args.iter().cloned())
            .map(|a| format!("'{a}'"))
            .collect();
        let script = format!(
            "mount -t tmpfs none /dev/shm && mkdir -p /tmp/iceoryx2 && \
             mount -t tmpfs none /tmp/iceoryx2 && exec {}",
            quoted.join(" ")
        );
        let mut cmd = Command::new("ip");
        cmd.args(["netns", "exec", &self.actor_ns])
            .args(["unshare", "--mount", "--propagation", "private", "sh", "-c"])
            .arg(script);
        start(cmd, root, name)
    }
}

impl Hosts {
    /// Limits what the actor host sends to `mbit` Mbit/s (a token bucket on its end of the
    /// veth pair): a slow link.
    fn slow_actor_link(&self, mbit: u32) {
        let dev = format!("avy{}{}", std::process::id() % 100_000, self.k);
        ip(&[
            "netns",
            "exec",
            &self.actor_ns,
            "tc",
            "qdisc",
            "add",
            "dev",
            &dev,
            "root",
            "tbf",
            "rate",
            &format!("{mbit}mbit"),
            "burst",
            "64kbit",
            "latency",
            "500ms",
        ])
        .unwrap();
    }
}

impl Drop for Hosts {
    fn drop(&mut self) {
        // Deleting a namespace removes its end of the veth pair, and with it the pair.
        let _ = ip(&["netns", "del", &self.learner_ns]);
        let _ = ip(&["netns", "del", &self.actor_ns]);
    }
}

fn start(mut cmd: Command, root: &Path, name: &str) -> Child {
    let stdout = std::fs::File::create(root.join(format!("{name}.stdout"))).unwrap();
    let stderr = std::fs::File::create(root.join(format!("{name}.stderr"))).unwrap();
    cmd.stdout(stdout).stderr(stderr).stdin(Stdio::null());
    cmd.spawn().unwrap()
}

/// A process of the test, killed if the test fails.
struct Proc {
    child: Option<Child>,
    root: PathBuf,
    name: String,
}

impl Proc {
    fn new(child: Child, root: &Path, name: &str) -> Proc {
        Proc {
            child: Some(child),
            root: root.to_owned(),
            name: name.to_owned(),
        }
    }

    fn stderr(&self) -> String {
        std::fs::read_to_string(self.root.join(format!("{}.stderr", self.name))).unwrap_or_default()
    }

    fn stdout(&self) -> String {
        std::fs::read_to_string(self.root.join(format!("{}.stdout", self.name))).unwrap_or_default()
    }

    fn pid(&self) -> u32 {
        self.child.as_ref().unwrap().id()
    }

    fn wait(&mut self, limit: Duration) -> ExitStatus {
        let mut child = self.child.take().unwrap();
        wait_child(&mut child, limit, || {
            format!(
                "{} did not finish within {limit:?}; stderr:\n{}",
                self.name,
                self.stderr()
            )
        })
    }

    fn wait_success(&mut self, limit: Duration) {
        let s = self.wait(limit);
        assert!(
            s.success(),
            "{} failed: {s}; stderr:\n{}",
            self.name,
            self.stderr()
        );
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        if let Some(c) = self.child.as_mut() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// The two hosts' network settings, with a fresh password each test.
struct Remote {
    learner: PathBuf,
    actors: PathBuf,
    wrong: PathBuf,
}

fn remote_configs(root: &Path, grace_s: f64) -> Remote {
    let mut raw = [0u8; 16];
    std::io::Read::read_exact(&mut std::fs::File::open("/dev/urandom").unwrap(), &mut raw).unwrap();
    let secret: String = raw.iter().map(|b| format!("{b:02x}")).collect();
    std::fs::write(root.join("users.txt"), format!("actors:{secret}\n")).unwrap();
    std::fs::write(root.join("password.txt"), format!("{secret}\n")).unwrap();
    std::fs::write(root.join("wrong.txt"), "not-the-password\n").unwrap();
    let learner = root.join("learner.toml");
    std::fs::write(
        &learner,
        format!("users-file = \"users.txt\"\nlease-s = 2.0\nrejoin-grace-s = {grace_s}\n"),
    )
    .unwrap();
    let actors = root.join("actors.toml");
    std::fs::write(
        &actors,
        "user = \"actors\"\npassword-file = \"password.txt\"\nhost = \"hostb\"\nlease-s = 2.0\njoin-timeout-s = 20.0\n",
    )
    .unwrap();
    let wrong = root.join("wrong.toml");
    std::fs::write(
        &wrong,
        "user = \"actors\"\npassword-file = \"wrong.txt\"\nhost = \"intruder\"\njoin-timeout-s = 4.0\n",
    )
    .unwrap();
    Remote {
        learner,
        actors,
        wrong,
    }
}

fn s(v: &[&str]) -> Vec<String> {
    v.iter().map(|x| (*x).to_owned()).collect()
}

/// The learner host's command line: `-n 1` here, `--remote-actors 2` for the actor host.
fn learner_args(h: &Hosts, root: &Path, r: &Remote, episodes: u32) -> Vec<String> {
    let cfg = root.join("config.toml");
    std::fs::write(&cfg, CONFIG).unwrap();
    let mut a = s(&[
        "-n",
        "1",
        "--remote-actors",
        "2",
        "--task",
        "three-way",
        "--method",
        "oracle",
        "--seed",
        "5",
        "--json",
    ]);
    a.extend([
        "--episodes".into(),
        episodes.to_string(),
        "--listen".into(),
        h.endpoint(),
        "--remote-config".into(),
        r.learner.display().to_string(),
        "--config".into(),
        cfg.display().to_string(),
        "--out".into(),
        root.join("learner-run").display().to_string(),
    ]);
    a
}

fn actor_args(h: &Hosts, root: &Path, config: &Path, out: &str) -> Vec<String> {
    vec![
        "--connect".into(),
        h.endpoint(),
        "-n".into(),
        "2".into(),
        "--remote-config".into(),
        config.display().to_string(),
        "--out".into(),
        root.join(out).display().to_string(),
        "--json".into(),
    ]
}

/// The learner host of a test, for an `episodes` budget.
fn learner_proc(h: &Hosts, root: &Path, r: &Remote, episodes: u32) -> Proc {
    Proc::new(
        h.learner(&learner_args(h, root, r, episodes), root, "learner"),
        root,
        "learner",
    )
}

/// An actor host of a test with network settings `config`, its run folder `out`, its
/// output files named `name`.
fn actor_proc(h: &Hosts, root: &Path, config: &Path, out: &str, name: &str) -> Proc {
    Proc::new(
        h.actors(&actor_args(h, root, config, out), root, name),
        root,
        name,
    )
}

fn host<'a>(summary: &'a Value, name: &str) -> &'a Value {
    summary["hosts"]
        .as_array()
        .unwrap()
        .iter()
        .find(|h| h["host"] == name)
        .unwrap_or_else(|| panic!("no host {name} in {summary}"))
}

#[test]
fn an_actor_host_joins_over_the_network_and_the_books_are_exact() {
    let h = Hosts::new(1);
    let root = scratch("multi-host-books");
    let r = remote_configs(&root, 60.0);
    let mut learner = learner_proc(&h, &root, &r, 45);
    let mut actors = actor_proc(&h, &root, &r.actors, "actor-run", "actors");
    actors.wait_success(Duration::from_secs(300));
    learner.wait_success(Duration::from_secs(300));
    let s = read_json(&root.join("learner-run").join("summary.json"));
    assert_eq!(s["episodes"], 45, "{s}");
    assert_eq!(s["balanced"], true, "{s}");
    let b = host(&s, "hostb");
    assert_eq!(b["actors"], serde_json::json!([1, 2]));
    assert_eq!(b["finished"], true);
    assert_eq!(b["lost"], false);
    assert_eq!(b["balanced"], true, "{b}");
    assert!(b["published"].as_u64().unwrap() > 0, "{b}");
    assert_eq!(b["published"], b["received"], "lossless: {b}");
    let acc = s["accounting"].as_array().unwrap();
    for a in acc {
        assert_eq!(a["balanced"], true, "{a}");
        let remote = a["actor"] != 0;
        assert_eq!(a["host"].as_str() == Some("hostb"), remote, "{a}");
    }
    // The remote slots' episodes are in the learner host's logs, once each.
    for id in [1, 2] {
        let log = lines(
            &root
                .join("learner-run")
                .join("episodes")
                .join(format!("actor-{id}.jsonl")),
        );
        assert_eq!(log.len(), 15, "actor {id}");
        let eps: Vec<u64> = log.iter().map(|l| l["episode"].as_u64().unwrap()).collect();
        assert_eq!(eps, (0..15).collect::<Vec<_>>());
    }
    // The actor host ran only actors, on shared memory of its own.
    let a: Value = serde_json::from_str(actors.stdout().trim()).unwrap();
    assert_eq!(a["filed"], true, "{a}");
    assert_eq!(a["episodes"], 30, "{a}");
    assert_eq!(a["published"], a["forwarded"], "{a}");
    assert!(!root.join("actor-run").join("learner.json").exists());
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn a_killed_actor_host_is_detected_its_loss_counted_and_a_restarted_one_rejoins() {
    let h = Hosts::new(2);
    let root = scratch("multi-host-kill");
    let r = remote_configs(&root, 60.0);
    let mut learner = learner_proc(&h, &root, &r, 60);
    let mut first = actor_proc(&h, &root, &r.actors, "actor-run-1", "actors-1");
    let log = root
        .join("learner-run")
        .join("episodes")
        .join("actor-1.jsonl");
    poll(
        Duration::from_secs(120),
        "the actor host's third episode, filed on the learner host",
        || (lines(&log).len() >= 3).then_some(()),
    );
    kill9(first.pid() as i32);
    first.wait(Duration::from_secs(10));
    let t_kill = Instant::now();
    let bridge_log = root.join("learner-run").join("logs").join("bridge.log");
    poll(
        Duration::from_secs(10),
        "the learner host noticing the loss",
        || {
            std::fs::read_to_string(&bridge_log)
                .unwrap_or_default()
                .contains("hostb lost")
                .then_some(())
        },
    );
    let detected = t_kill.elapsed();
    assert!(detected < Duration::from_secs(5), "took {detected:?}");
    // The same host comes back (a fresh folder) and takes its slots again.
    let mut second = actor_proc(&h, &root, &r.actors, "actor-run-2", "actors-2");
    second.wait_success(Duration::from_secs(300));
    learner.wait_success(Duration::from_secs(300));
    let s = read_json(&root.join("learner-run").join("summary.json"));
    assert_eq!(s["episodes"], 60, "{s}");
    let lost = s["mr_lost"].as_u64().unwrap();
    assert!(
        (1..=2).contains(&lost),
        "one lost episode per slot in flight: {s}"
    );
    let b = host(&s, "hostb");
    assert_eq!(b["finished"], true, "{b}");
    let acc = s["accounting"].as_array().unwrap();
    // The killed host's processes: no report, their in-flight transitions counted as lost.
    let killed: Vec<&Value> = acc
        .iter()
        .filter(|a| a["actor"] != 0 && a["incarnation"] == 1)
        .collect();
    assert_eq!(killed.len(), 2, "{acc:?}");
    for a in &killed {
        assert!(a["balanced"].is_null(), "{a}");
        assert!(a["received"].as_u64().unwrap() > 0, "{a}");
        assert_eq!(
            a["published"].as_u64().unwrap(),
            a["received"].as_u64().unwrap()
                + a["lost"].as_u64().unwrap()
                + a["dropped"].as_u64().unwrap(),
            "{a}"
        );
    }
    // The rejoined host's processes balance exactly.
    for a in acc.iter().filter(|a| a["incarnation"] == 2) {
        assert_eq!(a["balanced"], true, "{a}");
        assert_eq!(a["host"], "hostb");
    }
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn wrong_credentials_are_refused_and_logged_and_the_run_goes_on_without_that_host() {
    let h = Hosts::new(3);
    let root = scratch("multi-host-auth");
    // A short grace: the slots nobody may take fall to the learner host.
    let r = remote_configs(&root, 2.0);
    let mut learner = learner_proc(&h, &root, &r, 24);
    let mut intruder = actor_proc(&h, &root, &r.wrong, "intruder-run", "intruder");
    let status = intruder.wait(Duration::from_secs(60));
    assert!(!status.success());
    let err = intruder.stderr();
    assert!(err.contains("cannot open a zenoh session"), "{err}");
    learner.wait_success(Duration::from_secs(300));
    let s = read_json(&root.join("learner-run").join("summary.json"));
    assert_eq!(s["episodes"], 24, "{s}");
    assert_eq!(s["hosts"], serde_json::json!([]), "nobody joined: {s}");
    assert_eq!(s["balanced"], true, "{s}");
    let zlog =
        std::fs::read_to_string(root.join("learner-run").join("logs").join("zenoh.log")).unwrap();
    assert!(
        zlog.contains("Invalid password") || zlog.contains("UsrPwd"),
        "the refusal is logged:\n{zlog}"
    );
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn a_host_of_another_build_is_refused_at_the_handshake_with_the_reason_on_both_sides() {
    use proto::remote::{JOIN_KEY, JoinReply, JoinRequest, WireHandshake};
    // One host's loopback is enough here: the joiner is this test itself, speaking the
    // protocol with another protocol version.
    let root = scratch("multi-host-handshake");
    let r = remote_configs(&root, 2.0);
    let port = 20_000 + std::process::id() % 20_000;
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let cfg = root.join("config.toml");
    std::fs::write(&cfg, CONFIG).unwrap();
    let out = root.join("learner-run");
    let mut args = s(&[
        "-n",
        "1",
        "--remote-actors",
        "1",
        "--task",
        "three-way",
        "--method",
        "oracle",
        "--episodes",
        "8",
        "--json",
    ]);
    args.extend([
        "--listen".into(),
        endpoint.clone(),
        "--remote-config".into(),
        r.learner.display().to_string(),
        "--config".into(),
        cfg.display().to_string(),
        "--out".into(),
        out.display().to_string(),
    ]);
    let mut learner = Proc::new(
        start(
            {
                let mut c = Command::new(EXE);
                c.args(&args);
                c
            },
            &root,
            "learner",
        ),
        &root,
        "learner",
    );
    let mut remote = net::RemoteConfig::from_file(&r.actors).unwrap();
    remote.connect = vec![endpoint];
    let session = poll(
        Duration::from_secs(30),
        "the learner host listening",
        || net::NetSession::open(&remote, net::Side::Actors).ok(),
    );
    let req = JoinRequest {
        handshake: WireHandshake {
            protocol_version: WireHandshake::CURRENT.protocol_version + 1,
            ..WireHandshake::CURRENT
        },
        host: "oldbuild".into(),
        actors: 1,
    };
    let reply: JoinReply = session
        .query_one(
            JOIN_KEY,
            &req,
            Duration::from_secs(2),
            Duration::from_secs(20),
        )
        .unwrap();
    let JoinReply::Refused { reason, handshake } = reply else {
        panic!("a host of another build was granted slots");
    };
    assert_eq!(handshake, WireHandshake::CURRENT);
    assert!(reason.contains("protocol"), "{reason}");
    learner.wait_success(Duration::from_secs(300));
    let log = std::fs::read_to_string(out.join("logs").join("bridge.log")).unwrap();
    assert!(
        log.contains("refused a join") && log.contains("oldbuild"),
        "{log}"
    );
    let s = read_json(&out.join("summary.json"));
    assert_eq!(s["episodes"], 8, "{s}");
    let _ = std::fs::remove_dir_all(&root);
}

/// Peak resident memory of process `pid` so far, in MiB (`VmHWM`), if it is still there.
fn peak_rss_mib(pid: u32) -> Option<u64> {
    let text = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = text.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024)
}

#[test]
fn a_killed_actor_host_that_does_not_come_back_leaves_its_slots_to_the_learner_host() {
    let h = Hosts::new(4);
    let root = scratch("multi-host-takeover");
    let r = remote_configs(&root, 2.0);
    let mut learner = learner_proc(&h, &root, &r, 30);
    let mut actors = actor_proc(&h, &root, &r.actors, "actor-run", "actors");
    let log = root
        .join("learner-run")
        .join("episodes")
        .join("actor-2.jsonl");
    poll(
        Duration::from_secs(120),
        "the actor host's second episode",
        || (lines(&log).len() >= 2).then_some(()),
    );
    kill9(actors.pid() as i32);
    actors.wait(Duration::from_secs(10));
    learner.wait_success(Duration::from_secs(300));
    let s = read_json(&root.join("learner-run").join("summary.json"));
    assert_eq!(s["episodes"], 30, "{s}");
    assert!(s["mr_lost"].as_u64().unwrap() >= 1, "{s}");
    let b = host(&s, "hostb");
    assert_eq!(
        (b["lost"].as_bool(), b["finished"].as_bool()),
        (Some(true), Some(false)),
        "{b}"
    );
    let acc = s["accounting"].as_array().unwrap();
    // The slots' second processes ran here, after the grace period, and balance.
    for id in [1, 2] {
        let here: Vec<&Value> = acc
            .iter()
            .filter(|a| a["actor"] == id && a["incarnation"] == 2)
            .collect();
        assert_eq!(here.len(), 1, "{acc:?}");
        assert!(here[0]["host"].is_null(), "{}", here[0]);
        assert_eq!(here[0]["balanced"], true, "{}", here[0]);
    }
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn a_slow_link_backs_the_remote_actors_off_with_bounded_memory_and_exact_books() {
    let h = Hosts::new(5);
    h.slow_actor_link(20);
    let root = scratch("multi-host-slow");
    let r = remote_configs(&root, 60.0);
    let mut learner = learner_proc(&h, &root, &r, 9);
    let mut actors = actor_proc(&h, &root, &r.actors, "actor-run", "actors");
    let (mut actor_peak, mut learner_peak) = (0, 0);
    let t0 = Instant::now();
    while actors.child.as_mut().unwrap().try_wait().unwrap().is_none() {
        actor_peak = actor_peak.max(peak_rss_mib(actors.pid()).unwrap_or(0));
        learner_peak = learner_peak.max(peak_rss_mib(learner.pid()).unwrap_or(0));
        assert!(
            t0.elapsed() < Duration::from_secs(300),
            "{}",
            actors.stderr()
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    actors.wait_success(Duration::from_secs(5));
    learner.wait_success(Duration::from_secs(300));
    let s = read_json(&root.join("learner-run").join("summary.json"));
    assert_eq!(s["episodes"], 9, "{s}");
    assert_eq!(s["balanced"], true, "{s}");
    assert_eq!(host(&s, "hostb")["balanced"], true, "{s}");
    // The remote actors waited for credit (the link, not a queue, set their pace).
    for id in [1, 2] {
        let rep = read_json(
            &root
                .join("learner-run")
                .join("actors")
                .join(format!("actor-{id}-1.json")),
        );
        eprintln!(
            "slow link: actor {id} waited {:.1} s for credit, published {}",
            rep["credit_wait_s"].as_f64().unwrap_or(0.0),
            rep["published"]
        );
        assert!(rep["credit_wait_s"].as_f64().unwrap() > 0.5, "{rep}");
        assert_eq!(rep["dropped"], 0, "{rep}");
    }
    eprintln!(
        "slow link: supervisors' peak RSS {actor_peak} MiB (actor host), {learner_peak} MiB \
         (learner host), {:.1} s",
        t0.elapsed().as_secs_f64()
    );
    // Neither supervisor (each with its bridge) grew with what the link held back.
    assert!(
        actor_peak < 200,
        "actor host supervisor peaked at {actor_peak} MiB"
    );
    assert!(
        learner_peak < 400,
        "learner host supervisor peaked at {learner_peak} MiB"
    );
    let _ = std::fs::remove_dir_all(&root);
}
