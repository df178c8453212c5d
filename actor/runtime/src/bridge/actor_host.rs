//! An actor host (`spawn-actors --connect`): joins a learner host's run over the network,
//! runs the actor slots it is granted as ordinary actor processes on its own iceoryx2
//! services, and is their bridge — their transition batches out, the learner's weights,
//! initial-state sets and status (the actors' credit) in, their episode records and books
//! out, and at the end every process's report. The actors cannot tell that the learner is
//! on another host.

use std::collections::HashMap;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use net::{NetPublisher, NetSession, RemoteConfig, Seen, Side};
use proto::remote::{
    ActorHostSummary, ForwardedBooks, HostDone, HostMessage, JOIN_KEY, JoinGrant, JoinReply,
    JoinRequest, LatestKind, RemoteKeys, WireBatch, WireHandshake, WireLatest, WireStream,
    check_host_name,
};
use proto::{ActorReport, RunId, RunManifest, json_file};
use transport::{
    InitialStatesPublisher, LearnerStatusPublisher, Stream, TransitionSubscriber, Weights,
    WeightsPublisher, monotonic_ns, remove_dead_nodes,
};

use crate::children::{MAX_RESTARTS, Proc, Role, absolute, fresh_run_id, reap, spawn, stop};
use crate::episode_log::{EpisodeLog, EpisodeRecord, log_path, read_records, repair_and_read};
use crate::error::RuntimeError;
use crate::run_lock::RunLock;
use crate::signals;
use crate::spec::{MANIFEST, RunSpec};

type Ipc = ipc::Service;

/// What `spawn-actors --connect` was asked to do.
#[derive(Clone, Debug)]
pub struct JoinOptions {
    /// Actor processes offered.
    pub actors: u16,
    /// This host's run folder (its own manifest, logs and reports).
    pub out: PathBuf,
    /// The network settings.
    pub remote: RemoteConfig,
    /// No progress lines.
    pub quiet: bool,
    /// The executable whose hidden subcommands run the actor processes.
    pub exe: PathBuf,
}

/// This host's name: the configured one, else the system's host name.
fn host_name(cfg: &RemoteConfig) -> Result<String, RuntimeError> {
    let name = match &cfg.host {
        Some(h) => h.clone(),
        None => {
            let mut buf = [0u8; 256];
            // SAFETY: `buf` is writable for its whole length, which is passed; the result is
            // NUL-terminated within it on success (the last byte is kept for the NUL).
            let rc = unsafe { libc::gethostname(buf.as_mut_ptr().cast(), buf.len() - 1) };
            if rc != 0 {
                return Err(RuntimeError::HostName(
                    "the system host name cannot be read; set host = \"…\" in the remote config"
                        .into(),
                ));
            }
            let end = buf.iter().position(|&b| b == 0).unwrap_or(buf.len());
            String::from_utf8_lossy(&buf[..end]).into_owned()
        }
    };
    check_host_name(&name).map_err(RuntimeError::HostName)?;
    Ok(name)
}

/// Opens the session and joins, retrying until `join-timeout-s` (the learner host may not
/// be up yet).
fn join(
    cfg: &RemoteConfig,
    host: &str,
    actors: u16,
) -> Result<(NetSession, JoinGrant), RuntimeError> {
    let timeout = Duration::from_secs_f64(cfg.join_timeout_s);
    let t0 = Instant::now();
    let session = loop {
        match NetSession::open(cfg, Side::Actors) {
            Ok(s) => break s,
            Err(e) if t0.elapsed() >= timeout => return Err(e.into()),
            Err(_) => {
                if signals::stop_requested() {
                    return Err(RuntimeError::Stopped);
                }
                std::thread::sleep(Duration::from_millis(500));
            }
        }
    };
    let req = JoinRequest {
        handshake: WireHandshake::CURRENT,
        host: host.to_owned(),
        actors,
    };
    let left = timeout
        .saturating_sub(t0.elapsed())
        .max(Duration::from_secs(2));
    let reply: JoinReply = session.query_one(JOIN_KEY, &req, Duration::from_secs(2), left)?;
    match reply {
        JoinReply::Granted(g) => Ok((session, g)),
        JoinReply::Refused { reason, .. } => Err(RuntimeError::JoinRefused {
            host: host.to_owned(),
            reason,
        }),
    }
}

/// This host's iceoryx2 end of the bridge.
struct Local {
    policy: WeightsPublisher<Ipc>,
    predictor: Option<WeightsPublisher<Ipc>>,
    sets: Option<InitialStatesPublisher<Ipc>>,
    status: LearnerStatusPublisher<Ipc>,
    forward: TransitionSubscriber<Ipc>,
    resets: Option<TransitionSubscriber<Ipc>>,
}

impl Local {
    fn open(spec: &RunSpec, node: &Node<Ipc>) -> Result<Self, RuntimeError> {
        let (names, sizing) = (&spec.names, &spec.sizing);
        let s = spec.strategies;
        Ok(Local {
            policy: WeightsPublisher::open(node, names, sizing, Weights::Policy)?,
            predictor: s
                .trains_predictor()
                .then(|| WeightsPublisher::open(node, names, sizing, Weights::Predictor))
                .transpose()?,
            sets: s
                .uses_reset_buffers()
                .then(|| InitialStatesPublisher::open(node, names, sizing))
                .transpose()?,
            status: LearnerStatusPublisher::open(node, names, sizing)?,
            forward: TransitionSubscriber::open_stream(node, names, sizing, Stream::Forward)?,
            resets: s
                .uses_reset_buffers()
                .then(|| {
                    TransitionSubscriber::open_stream(node, names, sizing, Stream::ResetStates)
                })
                .transpose()?,
        })
    }

    /// Hands the newest values to actors that subscribed since they were published
    /// (iceoryx2 delivers a late subscriber's history on the publisher's next update).
    fn refresh(&self) -> Result<(), RuntimeError> {
        self.policy.refresh()?;
        if let Some(p) = &self.predictor {
            p.refresh()?;
        }
        if let Some(p) = &self.sets {
            p.refresh()?;
        }
        self.status.refresh()?;
        Ok(())
    }

    /// Publishes a latest value from the learner host here.
    fn apply(&self, v: &WireLatest) -> Result<(), RuntimeError> {
        match v {
            WireLatest::Weights {
                kind,
                version,
                blob_layout_hash,
                bytes,
            } => {
                let p = match kind {
                    LatestKind::Policy => Some(&self.policy),
                    LatestKind::Predictor => self.predictor.as_ref(),
                    _ => None,
                };
                if let Some(p) = p {
                    p.publish(*version, *blob_layout_hash, bytes)?;
                }
            }
            WireLatest::InitialStates { .. } => {
                if let (Some(p), Some(set)) = (&self.sets, v.to_initial_states()) {
                    p.publish(&set?)?;
                }
            }
            WireLatest::Status { .. } => {
                if let Some(st) = v.to_status(monotonic_ns()) {
                    let st = st.map_err(RuntimeError::BadMessage)?;
                    self.status.publish(&st)?;
                }
            }
        }
        Ok(())
    }
}

/// The bridge's running state on this host.
struct Outbound {
    batches: NetPublisher<WireBatch>,
    messages: NetPublisher<HostMessage>,
    books: HashMap<(u16, u16), ForwardedBooks>,
    /// Per slot, the log lines sent so far.
    sent_lines: HashMap<u16, u64>,
    scratch: Vec<WireBatch>,
}

impl Outbound {
    /// Sends on every batch queued on this host's streams; returns how many.
    fn forward(&mut self, local: &mut Local) -> Result<usize, RuntimeError> {
        let scratch = &mut self.scratch;
        local.forward.drain(|h, recs| {
            scratch.push(WireBatch::new(WireStream::Forward, h, recs));
        })?;
        if let Some(r) = local.resets.as_mut() {
            r.drain(|h, recs| scratch.push(WireBatch::new(WireStream::ResetStates, h, recs)))?;
        }
        let n = self.scratch.len();
        for b in std::mem::take(&mut self.scratch) {
            let e = self
                .books
                .entry((b.actor_id, b.incarnation))
                .or_insert(ForwardedBooks {
                    actor: b.actor_id,
                    incarnation: b.incarnation,
                    ..ForwardedBooks::default()
                });
            match b.stream {
                WireStream::Forward => {
                    e.records += b.records.len() as u64;
                    e.batches += 1;
                }
                WireStream::ResetStates => e.reset_records += b.records.len() as u64,
            }
            self.batches.put(&b)?;
        }
        for s in local.forward.sources() {
            if let Some(e) = self.books.get_mut(&(s.actor_id, s.incarnation)) {
                e.lost_batches = s.lost_batches;
            }
        }
        Ok(n)
    }

    fn books(&self) -> Vec<ForwardedBooks> {
        let mut v: Vec<ForwardedBooks> = self.books.values().copied().collect();
        v.sort_by_key(|b| (b.actor, b.incarnation));
        v
    }

    /// Sends the episode lines of `slots` written since the last call.
    fn tail_logs(&mut self, dir: &std::path::Path, slots: &[u16]) -> Result<(), RuntimeError> {
        for &a in slots {
            let records = read_records(&log_path(dir, a))?;
            let sent = self.sent_lines.entry(a).or_insert(0);
            for (i, r) in records.iter().enumerate().skip(*sent as usize) {
                let line = json_file::to_text("episode record", r)?;
                self.messages.put(&HostMessage::Episode {
                    actor: a,
                    index: i as u64,
                    line,
                })?;
            }
            *sent = (*sent).max(records.len() as u64);
        }
        Ok(())
    }
}

/// Joins the run of the learner host in `opts.remote` and runs what it grants; returns this
/// host's summary (also written to `DIR/host-summary.json`).
pub fn join_run(opts: &JoinOptions) -> Result<ActorHostSummary, RuntimeError> {
    signals::install();
    let t0 = Instant::now();
    opts.remote.check(Side::Actors)?;
    if opts.actors == 0 || usize::from(opts.actors) > proto::MAX_ACTORS {
        return Err(RuntimeError::ActorCount {
            what: "-n",
            got: opts.actors,
            max: proto::MAX_ACTORS,
        });
    }
    let host = host_name(&opts.remote)?;
    std::fs::create_dir_all(&opts.out).map_err(RuntimeError::io("create", &opts.out))?;
    let _lock = RunLock::acquire(&opts.out)?;
    if opts.out.join(MANIFEST).exists() {
        return Err(RuntimeError::RunExists(opts.out.clone()));
    }
    crate::bridge::log_zenoh(&opts.out)?;
    let log = crate::bridge::BridgeLog::open(&opts.out)?.quiet(opts.quiet);
    let (session, grant) = join(&opts.remote, &host, opts.actors)?;
    let slots: Vec<u16> = grant.slots.iter().map(|s| s.actor).collect();
    log.line(&format!(
        "joined run {} as {host}: actor slots {slots:?}",
        grant.run_id
    ));
    // This host's copy of the run: the learner host's manifest under a run id of its own
    // (its own iceoryx2 services) and this folder, and each slot's log as the learner host
    // holds it, so that episode numbers and incarnations go on from there.
    let mut manifest: RunManifest = json_file::from_text("manifest", &grant.manifest_json)?;
    manifest.check().map_err(RuntimeError::ForeignManifest)?;
    manifest.config.run_id = fresh_run_id();
    manifest.config.out_dir = absolute(&opts.out)?.display().to_string();
    let spec = RunSpec::from_manifest(manifest)?;
    for s in &grant.slots {
        let path = log_path(&spec.dir, s.actor);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).map_err(RuntimeError::io("create", parent))?;
        }
        let mut text = s.log_lines.join("\n");
        if !text.is_empty() {
            text.push('\n');
        }
        json_file::write_bytes(&path, text.as_bytes())?;
    }
    spec.save()?;
    let run = RunId::new(&grant.run_id).map_err(|source| RuntimeError::RunId {
        id: grant.run_id.clone(),
        source,
    })?;
    let keys = RemoteKeys::new(&run);
    remove_dead_nodes::<Ipc>();
    let node = spec.node("bridge")?;
    let mut local = Local::open(&spec, &node)?;
    let latest = session.subscribe::<WireLatest>(&keys.latest_all(), 16)?;
    // The current weights, set and status before any actor starts: a host that joins
    // mid-run must not act on nothing (its actors wait until all of them are there).
    for v in session.query::<(), WireLatest>(&keys.latest_all(), &(), Duration::from_secs(3))? {
        local.apply(&v)?;
    }
    let learner = session.watch(&keys.learner())?;
    let _alive = session.token(&keys.alive(&host))?;
    let mut out = Outbound {
        batches: session.publisher(&keys.batches(&host))?,
        messages: session.publisher(&keys.host(&host))?,
        books: HashMap::new(),
        sent_lines: grant
            .slots
            .iter()
            .map(|s| (s.actor, s.log_lines.len() as u64))
            .collect(),
        scratch: Vec::new(),
    };
    let mut procs = Vec::new();
    for &id in &slots {
        let records = repair_and_read(&log_path(&spec.dir, id))?;
        let inc = records
            .iter()
            .map(|r| r.incarnation)
            .max()
            .unwrap_or(0)
            .saturating_add(1);
        let done = records.len() as u64;
        let finished = spec.episode_quota(id).is_some_and(|q| done >= q);
        out.messages.put(&HostMessage::Started {
            actor: id,
            incarnation: inc,
        })?;
        procs.push(Proc {
            role: Role::Actor(id),
            child: (!finished)
                .then(|| spawn(&opts.exe, &spec.dir, Role::Actor(id), inc, false))
                .transpose()?,
            incarnation: inc,
            restarts: 0,
            finished,
        });
    }
    let result = drive(
        opts, &spec, &mut local, &mut out, &mut procs, &latest, &learner,
    );
    for p in &mut procs {
        stop(p, Duration::from_secs(5));
    }
    // What the actors sent before they stopped, and their last lines.
    out.forward(&mut local)?;
    out.tail_logs(&spec.dir, &slots)?;
    let learner_lost = matches!(result, Err(RuntimeError::LearnerHostLost));
    result?;
    let mut reports = Vec::new();
    let mut summary = ActorHostSummary {
        host: host.clone(),
        run_id: grant.run_id.clone(),
        actors: slots.clone(),
        restarts: procs.iter().map(|p| p.restarts).sum(),
        ..ActorHostSummary::default()
    };
    for p in &procs {
        let Role::Actor(id) = p.role else { continue };
        let first = p.incarnation.saturating_sub(p.restarts as u16);
        for inc in first..=p.incarnation {
            let path = spec
                .dir
                .join("actors")
                .join(format!("actor-{id}-{inc}.json"));
            match json_file::read::<ActorReport>(&path) {
                Ok(r) => {
                    summary.episodes += r.episodes;
                    summary.published += r.published;
                    summary.dropped += r.dropped;
                    reports.push(json_file::to_text("actor report", &r)?);
                }
                Err(e) if e.is_not_found() => {}
                Err(e) => return Err(e.into()),
            }
        }
    }
    let books = out.books();
    summary.forwarded = books.iter().map(|b| b.records).sum();
    let mut episodes = Vec::new();
    for &a in &slots {
        for (i, r) in repair_and_read(&log_path(&spec.dir, a))?.iter().enumerate() {
            episodes.push((a, i as u64, json_file::to_text("episode record", r)?));
        }
    }
    let done = HostDone {
        host: host.clone(),
        episodes,
        reports,
        books,
    };
    if !learner_lost {
        summary.filed = session
            .query_one::<_, bool>(
                &keys.done(),
                &done,
                Duration::from_secs(3),
                Duration::from_secs(30),
            )
            .unwrap_or(false);
    }
    summary.wall_s = t0.elapsed().as_secs_f64();
    json_file::write(&spec.dir.join("host-summary.json"), &summary)?;
    log.line(&format!(
        "{host}: {} episodes, {} transitions forwarded; final books {}",
        summary.episodes,
        summary.forwarded,
        if summary.filed { "filed" } else { "NOT filed" }
    ));
    remove_dead_nodes::<Ipc>();
    if !summary.filed {
        return Err(RuntimeError::NotFiled);
    }
    Ok(summary)
}

/// The actor host's loop: forward, take in, restart crashed actors, until every slot is
/// done, a stop is requested, or the learner host goes.
fn drive(
    opts: &JoinOptions,
    spec: &RunSpec,
    local: &mut Local,
    out: &mut Outbound,
    procs: &mut [Proc],
    latest: &net::NetSubscriber<WireLatest>,
    learner: &net::Watch,
) -> Result<(), RuntimeError> {
    let slots: Vec<u16> = procs
        .iter()
        .filter_map(|p| match p.role {
            Role::Actor(id) => Some(id),
            _ => None,
        })
        .collect();
    let books_every = Duration::from_secs_f64(opts.remote.books_every_s);
    let mut last_books = Instant::now();
    let mut last_tail = Instant::now();
    let mut last_refresh = Instant::now();
    let mut learner_seen = false;
    loop {
        if signals::stop_requested() {
            return Ok(());
        }
        while let Some(seen) = learner.try_recv()? {
            match seen {
                Seen::Alive(_) => learner_seen = true,
                Seen::Gone(_) if learner_seen => return Err(RuntimeError::LearnerHostLost),
                Seen::Gone(_) => {}
            }
        }
        let mut busy = false;
        while let Some((_, v)) = latest.try_recv()? {
            local.apply(&v)?;
            busy = true;
        }
        busy |= out.forward(local)? > 0;
        if last_refresh.elapsed() >= Duration::from_millis(100) {
            last_refresh = Instant::now();
            local.refresh()?;
        }
        if last_tail.elapsed() >= Duration::from_millis(200) {
            last_tail = Instant::now();
            out.tail_logs(&spec.dir, &slots)?;
        }
        if last_books.elapsed() >= books_every {
            last_books = Instant::now();
            out.messages.put(&HostMessage::Books(out.books()))?;
        }
        for p in procs.iter_mut() {
            let Some(exit) = reap(p)? else {
                continue;
            };
            if exit.success() {
                p.finished = true;
                continue;
            }
            let Role::Actor(id) = p.role else { continue };
            if p.restarts >= MAX_RESTARTS {
                return Err(RuntimeError::GaveUp {
                    role: p.role.name(),
                    times: p.restarts + 1,
                    status: exit,
                    log: spec.dir.join("logs").join(format!("{}.log", p.role.name())),
                });
            }
            remove_dead_nodes::<Ipc>();
            let path = log_path(&spec.dir, id);
            let done = repair_and_read(&path)?.len() as u64;
            if spec.episode_quota(id).is_some_and(|q| done < q) {
                EpisodeLog::open(&path)?.append(&EpisodeRecord::lost(id, p.incarnation, done))?;
            }
            p.restarts += 1;
            p.incarnation += 1;
            out.messages.put(&HostMessage::Started {
                actor: id,
                incarnation: p.incarnation,
            })?;
            p.child = Some(spawn(&opts.exe, &spec.dir, p.role, p.incarnation, true)?);
            if !opts.quiet {
                eprintln!("\n{} exited ({exit}); restarted", p.role.name());
            }
        }
        if procs.iter().all(|p| p.finished) {
            return Ok(());
        }
        if !busy {
            local.forward.wait(Duration::from_millis(5))?;
        }
    }
}
