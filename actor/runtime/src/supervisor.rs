//! `spawn-actors`: starts the learner, the curriculum daemon (for methods with novelty aborts or informative
//! initial states) and N actors as child processes of this executable, restarts any that
//! die, shows live progress, stops everything on Ctrl-C or when the budget is done, then
//! evaluates the final policy and writes `DIR/summary.json` and `DIR/metrics.jsonl`.
//!
//! Exact counts under crashes come from the per-actor episode logs (one complete line per
//! finished episode): an actor killed mid-episode has that episode recorded once, as lost
//! (a manual reset: a person has to put the car back), and its restart runs the rest of
//! its quota.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use learner::InferencePolicy;
use proto::{LearnerMode, RunConfig, RunManifest};
use sim::math::mix_seed;
use sim::{POLICY_OBS_LEN, Task};

use actor::LocalConfig;
use actor::local::evaluate_policy;
use actor::method::Driver;
use actor::{Evaluation, Scenarios};
use proto::{ChildPid, ProgressLine, RunKind, SpawnSummary};
use transport::{LearnerStatusSubscriber, remove_dead_nodes};

use crate::bridge::learner_host::{HostEvent, LearnerBridge};
use crate::children::{MAX_RESTARTS, Proc, Role, absolute, fresh_run_id, reap, spawn, stop};
use crate::episode_log::{EpisodeLog, EpisodeRecord, log_path, open_append, repair_and_read};
use crate::error::RuntimeError;
use crate::reserve::SpaceReserve;
use crate::run_lock::RunLock;
use crate::signals;
use crate::spec::{MANIFEST, RunSpec, check_in_process_only, strategies_of};
use crate::summary::{account, read_all_logs};

/// What `spawn-actors` was asked to do.
#[derive(Clone, Debug)]
pub struct SpawnOptions {
    /// Actor processes.
    pub actors: u16,
    /// Task.
    pub task: Task,
    /// Train a method, or only measure ingest.
    pub kind: RunKind,
    /// Episode budget over all actors (training).
    pub episodes: u64,
    /// Step budget over all actors (ingest-only).
    pub steps: u64,
    /// Base seed.
    pub seed: u64,
    /// Run folder.
    pub out: PathBuf,
    /// Training configuration.
    pub config: LocalConfig,
    /// Continue the run already in `out`.
    pub resume: bool,
    /// No terminal progress (machine-readable output only).
    pub quiet: bool,
    /// The executable whose hidden subcommands run the child processes.
    pub exe: PathBuf,
    /// Actor slots (after the `actors` of this host) for actor hosts that join over the
    /// network.
    pub remote_actors: u16,
    /// The network settings (needed when `remote_actors > 0`).
    pub remote: Option<net::RemoteConfig>,
}

/// `DIR/pids.json`: the live children (role, process id, incarnation), rewritten on every
/// start and restart, and emptied when the run ends.
fn write_pids(dir: &Path, procs: &[Proc]) -> Result<(), RuntimeError> {
    let v: Vec<ChildPid> = procs
        .iter()
        .filter_map(|p| {
            p.child.as_ref().map(|c| ChildPid {
                role: p.role.name(),
                pid: c.id(),
                incarnation: p.incarnation,
            })
        })
        .collect();
    Ok(proto::json_file::write(&dir.join("pids.json"), &v)?)
}

/// Checks the options, takes the run folder's lock ([`RunLock`], hold it for the life of the
/// run) and prepares the folder; nothing is started and nothing already there is touched
/// when this fails.
pub fn prepare(opts: &SpawnOptions) -> Result<(RunSpec, RunLock), RuntimeError> {
    let total = opts.actors.saturating_add(opts.remote_actors);
    if total == 0 || usize::from(total) > proto::MAX_ACTORS {
        return Err(RuntimeError::ActorCount {
            what: "-n plus --remote-actors",
            got: total,
            max: proto::MAX_ACTORS,
        });
    }
    if opts.remote_actors > 0 {
        let Some(r) = &opts.remote else {
            return Err(RuntimeError::NotSupported(
                "remote actor slots without a network configuration (--listen)",
            ));
        };
        r.check(net::Side::Learner)?;
        if opts.resume {
            return Err(RuntimeError::NotSupported(
                "resuming a run with remote actor slots",
            ));
        }
    }
    let ingest_only = opts.kind.is_ingest();
    if ingest_only && opts.steps == 0 {
        return Err(RuntimeError::NoBudget("--ingest-only needs --steps ≥ 1"));
    }
    if !ingest_only && opts.episodes == 0 {
        return Err(RuntimeError::NoBudget("--episodes must be ≥ 1"));
    }
    strategies_of(opts.kind)?;
    check_in_process_only(opts.kind, &opts.config)?;
    let manifest_path = opts.out.join(MANIFEST);
    if opts.resume {
        let mut spec = RunSpec::load(&manifest_path)?;
        let lock = RunLock::acquire(&opts.out)?;
        // The folder it runs in now (it may have been copied or moved) and a run id of its
        // own, written back before any child reads the manifest: the children must write
        // here, never into the folder the run came from.
        spec.manifest.config.run_id = fresh_run_id();
        spec.manifest.config.out_dir = absolute(&opts.out)?.display().to_string();
        let spec = RunSpec::from_manifest(spec.manifest)?;
        spec.save()?;
        return Ok((spec, lock));
    }
    std::fs::create_dir_all(&opts.out).map_err(RuntimeError::io("create", &opts.out))?;
    let lock = RunLock::acquire(&opts.out)?;
    if manifest_path.exists() {
        return Err(RuntimeError::RunExists(opts.out.clone()));
    }
    let probe = opts.out.join(".write-test");
    std::fs::write(&probe, b"")
        .and_then(|()| std::fs::remove_file(&probe))
        .map_err(RuntimeError::io("write into", &opts.out))?;
    let training =
        toml::to_string(&opts.config).map_err(|e| RuntimeError::TrainingWrite(Box::new(e)))?;
    let rt = &opts.config.runtime;
    let config = RunConfig {
        run_id: fresh_run_id(),
        task: opts.task,
        method: match opts.kind {
            RunKind::Train(m) => Some(m),
            RunKind::IngestOnly | RunKind::IngestInference => None,
        },
        actors: total,
        remote_actors: opts.remote_actors,
        seed: opts.seed,
        episodes: if ingest_only { 0 } else { opts.episodes },
        total_steps: if ingest_only { opts.steps } else { 0 },
        mode: if ingest_only {
            LearnerMode::IngestOnly
        } else {
            LearnerMode::Train
        },
        ingest_inference: opts.kind == RunKind::IngestInference,
        lossless: rt.lossless,
        batch_records: rt.batch_records.max(1),
        window_batches: rt.window_batches.max(1),
        max_weight_bytes: 4 << 20,
        out_dir: absolute(&opts.out)?.display().to_string(),
        training,
    };
    let manifest = RunManifest {
        config,
        actors: (0..total)
            .map(|id| proto::ActorEntry {
                id,
                seed: mix_seed(&[opts.seed, 0xac7, u64::from(id)]),
            })
            .collect(),
        created_unix_ms: std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_millis() as u64),
        ..RunManifest::default()
    };
    let spec = RunSpec::from_manifest(manifest)?;
    spec.save()?;
    Ok((spec, lock))
}

/// Runs the whole thing; see the module docs.
pub fn spawn_actors(opts: &SpawnOptions, spec: &RunSpec) -> Result<SpawnSummary, RuntimeError> {
    signals::install();
    let t0 = Instant::now();
    let dir = spec.dir.clone();
    let n = spec.actors();
    // The books of the run's earlier segments (an interrupted run's summary), continued by
    // this segment's at the end.
    let earlier = match opts.resume {
        true => read_earlier_summary(&dir.join("summary.json"))?,
        false => None,
    };
    remove_dead_nodes::<ipc::Service>();
    let mut reserve = SpaceReserve::take(&dir)?;
    let node = spec.node("supervisor")?;
    let status = LearnerStatusSubscriber::open(&node, &spec.names, &spec.sizing)?;
    // The daemon scores e_i (informative initial states) and measures the novelty scale
    // (every method that aborts on novelty).
    let informative = spec.strategies.uses_reset_buffers();
    // Incarnations continue over a resumed run.
    let mut first_inc = vec![1u16; usize::from(n)];
    for id in 0..n {
        if let Some(m) = repair_and_read(&log_path(&dir, id))?
            .iter()
            .map(|r| r.incarnation)
            .max()
        {
            first_inc[usize::from(id)] = m.saturating_add(1);
        }
    }
    let remote = spec.manifest.config.remote_actors;
    let local_actors = n - remote;
    // The bridge for actor hosts: listening before any child starts, so that a port in use
    // or a bad credentials file fails the run here.
    let bridge = match (&opts.remote, remote > 0) {
        (Some(cfg), true) => {
            crate::bridge::log_zenoh(&dir)?;
            Some(LearnerBridge::start(spec, cfg)?)
        }
        (None, true) => {
            return Err(RuntimeError::NotSupported(
                "remote actor slots without a network configuration (--listen)",
            ));
        }
        _ => None,
    };
    let mut procs: Vec<Proc> = Vec::new();
    procs.push(Proc {
        role: Role::Learner,
        child: Some(spawn(&opts.exe, &dir, Role::Learner, 1, opts.resume)?),
        incarnation: 1,
        restarts: 0,
        finished: false,
    });
    if informative {
        procs.push(Proc {
            role: Role::Curriculum,
            child: Some(spawn(&opts.exe, &dir, Role::Curriculum, 1, false)?),
            incarnation: 1,
            restarts: 0,
            finished: false,
        });
    }
    for id in 0..n {
        let inc = first_inc[usize::from(id)];
        // A remote slot waits for an actor host (or, after the grace period, for this one).
        let child = (id < local_actors)
            .then(|| spawn(&opts.exe, &dir, Role::Actor(id), inc, false))
            .transpose()?;
        procs.push(Proc {
            role: Role::Actor(id),
            incarnation: if child.is_some() { inc } else { 0 },
            child,
            restarts: 0,
            finished: false,
        });
    }
    write_pids(&dir, &procs)?;
    let result = supervise(opts, spec, &mut procs, &status, bridge.as_ref(), t0);
    // Whatever happened: actors first, then the daemon and the learner (final checkpoint).
    for p in procs
        .iter_mut()
        .filter(|p| matches!(p.role, Role::Actor(_)))
    {
        stop(p, Duration::from_secs(5));
    }
    let mut learner_clean = true;
    for p in procs
        .iter_mut()
        .filter(|p| !matches!(p.role, Role::Actor(_)))
    {
        let clean = stop(p, Duration::from_secs(120));
        if p.role == Role::Learner {
            learner_clean = clean;
        }
    }
    // The hosts' books are complete once every child is stopped; then the session closes.
    let host_books = bridge.as_ref().map(LearnerBridge::books);
    let bridge_result = bridge.map_or(Ok(()), LearnerBridge::stop);
    remove_dead_nodes::<ipc::Service>();
    // The last writes get the room the reserve kept (the run may have filled its disk).
    reserve.release();
    // No child is left: pids.json says so (a failure to say it must not hide the run's own
    // result, so it is only reported).
    if let Err(e) = write_pids(&dir, &procs) {
        eprintln!("spawn-actors: {e}");
    }
    // What broke the run (an actor failing on a full disk, say), or a learner that could
    // not stop cleanly (its final checkpoint failed): no policy to evaluate, but the books
    // are still written, with the cause, so that `--resume` (after the cause is fixed) can
    // finish the run.
    let (interrupted, metrics, broke) = match result {
        Ok((interrupted, metrics)) => (interrupted, Some(metrics), None),
        Err(e) => (false, None, Some(e)),
    };
    let unclean = (!learner_clean).then(|| {
        let log = dir.join("logs").join("learner.log");
        RuntimeError::LearnerUnclean {
            last: last_line(&log).unwrap_or_else(|| "its log is empty".into()),
            log,
        }
    });
    let cause = broke.or(unclean).or(bridge_result.err());
    let tally = read_all_logs(&dir, n, spec.initial_states, true)?;
    let mut s = SpawnSummary {
        task: Some(spec.manifest.config.task),
        method: spec.method(),
        n,
        seed: spec.seed(),
        env_steps: tally.counters.env_steps(),
        counters: tally.counters,
        interrupted,
        failed: cause.as_ref().map(ToString::to_string),
        replay_checkpointed: spec.training.learner.checkpoint_replay,
        ..SpawnSummary::default()
    };
    for p in &procs {
        match p.role {
            Role::Actor(_) => s.actor_restarts += p.restarts,
            Role::Learner => s.learner_restarts = p.restarts,
            Role::Curriculum => s.curriculum_restarts = p.restarts,
        }
    }
    account(&dir, &procs, &mut s, learner_clean, host_books.as_ref())?;
    if !interrupted && !spec.ingest_only() && cause.is_none() {
        let e = final_evaluation(spec)?;
        s.success_rate = Some(e.success_rate());
        s.avg_steps = Some(e.avg_steps);
        s.evaluation = Some(e);
    }
    s.wall_s = t0.elapsed().as_secs_f64();
    match earlier {
        Some(e) => s.continue_from(e),
        None => s.segments = vec![s.segment()],
    }
    let flushed = metrics.map_or(Ok(()), |mut m| {
        m.flush()
            .map_err(RuntimeError::io("write", &dir.join("metrics.jsonl")))
    });
    let written = proto::json_file::write(&dir.join("summary.json"), &s);
    if let Some(e) = cause {
        // The failure is the cause to report, whether or not the summary could be written
        // after it.
        return Err(e);
    }
    written?;
    flushed?;
    if let Some(a) = s.accounting.iter().find(|a| a.balanced == Some(false)) {
        let sum = |x: Option<u64>| x.unwrap_or(0);
        return Err(RuntimeError::Unbalanced {
            actor: a.actor,
            incarnation: a.incarnation,
            published: sum(a.published),
            accounted: a.received + sum(a.received_earlier) + sum(a.lost) + sum(a.dropped),
        });
    }
    Ok(s)
}

/// The last non-empty line of a child's log (its last 4 KiB read), without the program
/// name the child prefixes its errors with.
fn last_line(path: &Path) -> Option<String> {
    use std::io::{Read, Seek, SeekFrom};
    let mut f = std::fs::File::open(path).ok()?;
    let len = f.metadata().ok()?.len();
    f.seek(SeekFrom::Start(len.saturating_sub(4096))).ok()?;
    let mut tail = Vec::new();
    f.read_to_end(&mut tail).ok()?;
    let text = String::from_utf8_lossy(&tail);
    let line = text.lines().rev().find(|l| !l.trim().is_empty())?.trim();
    Some(
        line.strip_prefix("spawn-actors: ")
            .unwrap_or(line)
            .to_owned(),
    )
}

/// The summary an earlier segment of this run wrote, if it wrote one (a segment whose
/// supervisor was killed wrote none, and its processes died before they reported).
fn read_earlier_summary(path: &Path) -> Result<Option<SpawnSummary>, RuntimeError> {
    match proto::json_file::read(path) {
        Ok(s) => Ok(Some(s)),
        Err(e) if e.is_not_found() => Ok(None),
        Err(e) => Err(e.into()),
    }
}

fn final_evaluation(spec: &RunSpec) -> Result<Evaluation, RuntimeError> {
    let cfg = &spec.training;
    if spec.strategies.driver == Driver::Random {
        return Ok(evaluate_policy(
            spec.task,
            cfg,
            cfg.eval_episodes,
            spec.seed(),
            Scenarios::Final,
            None,
        )?);
    }
    let path = spec.policy_path();
    let blob = std::fs::read(&path).map_err(RuntimeError::io("read", &path))?;
    let mut policy = InferencePolicy::from_blob(POLICY_OBS_LEN, cfg.learner.sac.net.hidden, &blob)?;
    Ok(evaluate_policy(
        spec.task,
        cfg,
        cfg.eval_episodes,
        spec.seed(),
        Scenarios::Final,
        Some(&mut policy),
    )?)
}

/// Acts on what the bridge saw: a lost host's episodes in flight are recorded as lost (a
/// person must put those cars back); a slot no host took within the grace period, or one
/// its host left unfinished, runs here; a slot whose host finished is done. Returns whether
/// a process was started.
fn follow_hosts(
    opts: &SpawnOptions,
    spec: &RunSpec,
    procs: &mut [Proc],
    b: &LearnerBridge,
) -> Result<bool, RuntimeError> {
    if !b.alive() {
        return Err(RuntimeError::BridgeStopped);
    }
    let dir = &spec.dir;
    for HostEvent::Lost(_, slots) in b.take_events() {
        for (id, inc) in slots.into_iter().filter(|&(_, inc)| inc > 0) {
            let path = log_path(dir, id);
            let done = repair_and_read(&path)?.len() as u64;
            if spec.episode_quota(id).is_some_and(|q| done < q) {
                EpisodeLog::open(&path)?.append(&EpisodeRecord::lost(id, inc, done))?;
            }
        }
    }
    // Slots no host took in time fall to this host (`is_remote` is false for them now).
    b.take_expired();
    let mut started = false;
    for p in procs.iter_mut() {
        let Role::Actor(id) = p.role else { continue };
        let local = id < spec.actors() - spec.manifest.config.remote_actors;
        if local || p.child.is_some() || p.finished || b.is_remote(id) {
            continue;
        }
        let records = repair_and_read(&log_path(dir, id))?;
        if spec
            .episode_quota(id)
            .is_some_and(|q| records.len() as u64 >= q)
        {
            p.finished = true;
            continue;
        }
        let newest = records.iter().map(|r| r.incarnation).max().unwrap_or(0);
        let inc = newest.max(b.incarnation(id)).max(p.incarnation) + 1;
        b.started_locally(id, inc);
        p.incarnation = inc;
        p.child = Some(spawn(&opts.exe, dir, p.role, inc, true)?);
        started = true;
        if !opts.quiet {
            eprintln!("\nactor slot {id}: no actor host runs it; running it here (process {inc})");
        }
    }
    Ok(started)
}

/// The supervision loop; returns whether it was interrupted and the metrics file.
fn supervise(
    opts: &SpawnOptions,
    spec: &RunSpec,
    procs: &mut [Proc],
    status: &LearnerStatusSubscriber<ipc::Service>,
    bridge: Option<&LearnerBridge>,
    t0: Instant,
) -> Result<(bool, std::io::BufWriter<std::fs::File>), RuntimeError> {
    let dir = &spec.dir;
    let mpath = dir.join("metrics.jsonl");
    let mut metrics = std::io::BufWriter::new(open_append(&mpath)?);
    let every = Duration::from_secs_f64(spec.training.runtime.progress_every_s.max(0.1));
    let tty = std::io::stderr().is_terminal();
    let mut last_line = Instant::now();
    let mut last_print = Instant::now();
    // Rates over the last 10 s (episodes end in bursts, so shorter windows jitter).
    let mut window: std::collections::VecDeque<(Instant, u64, u64)> = Default::default();
    let mut learner = proto::LearnerStatus::default();
    loop {
        if signals::stop_requested() {
            if !opts.quiet {
                eprintln!("\ninterrupted: stopping actors, then the learner (final checkpoint)");
            }
            return Ok((true, metrics));
        }
        let mut restarted = false;
        for p in procs.iter_mut() {
            let Some(exit) = reap(p)? else {
                continue;
            };
            if let Role::Actor(_) = p.role
                && exit.success()
            {
                p.finished = true;
                continue;
            }
            // A crash (or an unexpected exit of the learner/daemon): clean up and restart.
            if p.restarts >= MAX_RESTARTS {
                return Err(RuntimeError::GaveUp {
                    role: p.role.name(),
                    times: p.restarts + 1,
                    status: exit,
                    log: dir.join("logs").join(format!("{}.log", p.role.name())),
                });
            }
            remove_dead_nodes::<ipc::Service>();
            if let Role::Actor(id) = p.role {
                let path = log_path(dir, id);
                let done = repair_and_read(&path)?.len() as u64;
                if spec.episode_quota(id).is_some_and(|q| done < q) {
                    EpisodeLog::open(&path)?.append(&EpisodeRecord::lost(
                        id,
                        p.incarnation,
                        done,
                    ))?;
                }
            }
            p.restarts += 1;
            p.incarnation += 1;
            p.child = Some(spawn(&opts.exe, dir, p.role, p.incarnation, true)?);
            restarted = true;
            if !opts.quiet {
                eprintln!("\n{} exited ({exit}); restarted", p.role.name());
            }
        }
        if let Some(b) = bridge {
            restarted |= follow_hosts(opts, spec, procs, b)?;
        }
        if restarted {
            write_pids(dir, procs)?;
        }
        if procs
            .iter()
            .filter(|p| matches!(p.role, Role::Actor(_)))
            .all(|p| p.finished)
        {
            return Ok((false, metrics));
        }
        if let Some(st) = status.take_latest()? {
            learner = st;
        }
        if last_line.elapsed() >= every {
            last_line = Instant::now();
            let tally = read_all_logs(dir, spec.actors(), spec.initial_states, false)?;
            let c = &tally.counters;
            let now = Instant::now();
            window.push_back((now, c.env_steps(), learner.updates));
            while window.len() > 2 && now.duration_since(window[0].0) > Duration::from_secs(10) {
                window.pop_front();
            }
            let (steps_s, updates_s) = match window.front() {
                Some(&(t, steps, upd)) if now > t => {
                    let dt = now.duration_since(t).as_secs_f64();
                    (
                        c.env_steps().saturating_sub(steps) as f64 / dt,
                        learner.updates.saturating_sub(upd) as f64 / dt,
                    )
                }
                _ => (0.0, 0.0),
            };
            let restarts: u32 = procs.iter().map(|p| p.restarts).sum();
            let line = ProgressLine {
                t_s: t0.elapsed().as_secs_f64(),
                episodes: c.episodes,
                manual_resets: c.manual_resets,
                aborts: c.aborts,
                recent_success_rate: tally.recent_success_rate(),
                env_steps: c.env_steps(),
                env_steps_per_s: steps_s,
                updates: learner.updates,
                updates_per_s: updates_s,
                predictor_updates: learner.predictor_updates,
                received: learner.received,
                lost_batches: learner.lost,
                replay_len: learner.replay_len,
                restarts,
            };
            let text = proto::json_file::line(&mpath, &line)?;
            writeln!(metrics, "{text}")
                .and_then(|()| metrics.flush())
                .map_err(RuntimeError::io("write", &mpath))?;
            if !opts.quiet && (tty || last_print.elapsed() >= Duration::from_secs(10)) {
                last_print = Instant::now();
                let budget = if spec.ingest_only() {
                    format!("{} steps", spec.manifest.config.total_steps)
                } else {
                    format!("{}", spec.manifest.config.episodes)
                };
                let msg = format!(
                    "episodes {}/{budget}  manual resets {}  recent SR {:.2}  env {:.0} steps/s  updates {} ({:.1}/s)  lost {}  restarts {restarts}  {:.0} s",
                    c.episodes,
                    c.manual_resets,
                    tally.recent_success_rate(),
                    steps_s,
                    learner.updates,
                    updates_s,
                    learner.lost,
                    t0.elapsed().as_secs_f64()
                );
                if tty {
                    eprint!("\r{msg}  ");
                } else {
                    eprintln!("{msg}");
                }
            }
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}
