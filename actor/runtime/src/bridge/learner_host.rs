//! The learner host's bridge, a thread of its supervisor: it answers joins (checking the
//! joiner's protocol version and layout hash), relays the actor hosts' transition batches
//! into this host's iceoryx2 streams under each remote process's own header (so the learner's
//! per-process books and credit work as for a local actor), sends the latest weights, sets
//! and learner status out, files the hosts' episode records and reports in this run folder,
//! and tells the supervisor when a host is lost.

use std::collections::{BTreeMap, HashMap};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use net::{NetPublisher, NetSession, Pending, RemoteConfig, Seen, Side};
use proto::remote::{
    ForwardedBooks, HostDone, HostMessage, JOIN_KEY, JoinGrant, JoinReply, JoinRequest, LatestKind,
    RemoteKeys, SlotGrant, WireBatch, WireHandshake, WireLatest, WireStream, check_host_name,
};
use proto::{ActorReport, EpisodeRecord, json_file};
use transport::{
    InitialStatesSubscriber, LearnerStatusSubscriber, Stream, TransitionPublisher, Weights,
    WeightsSubscriber,
};

use crate::bridge::BridgeLog;
use crate::bridge::slots::{Holder, Slots};
use crate::episode_log::{EpisodeLog, log_path, read_records};
use crate::error::RuntimeError;
use crate::spec::RunSpec;

type Ipc = ipc::Service;

/// Batches a subscription queues (per remote actor a credit window's worth).
fn batch_queue(spec: &RunSpec) -> usize {
    usize::from(spec.manifest.config.remote_actors.max(1)) * spec.sizing.window_batches * 2
}

/// What the supervisor must act on.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) enum HostEvent {
    /// A host disappeared; its slots (with the newest process each had started) are vacant.
    Lost(String, Vec<(u16, u16)>),
}

/// An actor host as the learner host knows it.
#[derive(Clone, Debug, Default)]
pub(crate) struct HostState {
    pub(crate) actors: Vec<u16>,
    /// It was lost at least once.
    pub(crate) lost: bool,
    pub(crate) finished: bool,
    /// Its newest books message (the last word of a lost host).
    pub(crate) books: Vec<ForwardedBooks>,
}

/// The books of the remote slots, for `summary.json`.
#[derive(Clone, Debug, Default)]
pub(crate) struct RemoteBooks {
    /// Every host that joined.
    pub(crate) hosts: BTreeMap<String, HostState>,
    /// Per remote process, forward records the relay could not deliver to the learner.
    pub(crate) relay_dropped: HashMap<(u16, u16), u64>,
    /// Which host ran each remote process.
    pub(crate) ran_on: HashMap<(u16, u16), String>,
    /// Per remote slot, its newest process started anywhere.
    pub(crate) newest: HashMap<u16, u16>,
    /// The processes that were running when their host was lost, with the forward records
    /// that host's last books message said it had forwarded for them.
    pub(crate) lost_with_host: HashMap<(u16, u16), u64>,
}

#[derive(Debug)]
struct Shared {
    slots: Slots,
    events: Vec<HostEvent>,
    hosts: BTreeMap<String, HostState>,
    relay_dropped: HashMap<(u16, u16), u64>,
    ran_on: HashMap<(u16, u16), String>,
    lost_with_host: HashMap<(u16, u16), u64>,
    /// Batches refused: from a host that does not hold the slot (a lost host's stragglers).
    refused_batches: u64,
}

/// The bridge thread and what it shares with the supervisor.
#[derive(Debug)]
pub(crate) struct LearnerBridge {
    shared: Arc<Mutex<Shared>>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<Result<(), RuntimeError>>>,
}

fn lock(m: &Mutex<Shared>) -> MutexGuard<'_, Shared> {
    // A panicking bridge thread cannot leave the table half-written (every update is one
    // assignment), so a poisoned lock is still a consistent table.
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

impl LearnerBridge {
    /// Opens the listening session (a bind failure is this error, before any child starts)
    /// and starts the thread for the remote slots of `spec`.
    pub(crate) fn start(spec: &RunSpec, cfg: &RemoteConfig) -> Result<Self, RuntimeError> {
        let session = NetSession::open(cfg, Side::Learner)?;
        let c = &spec.manifest.config;
        let first = c.actors - c.remote_actors;
        let shared = Arc::new(Mutex::new(Shared {
            slots: Slots::new(
                first..c.actors,
                Instant::now(),
                Duration::from_secs_f64(cfg.rejoin_grace_s),
            ),
            events: Vec::new(),
            hosts: BTreeMap::new(),
            relay_dropped: HashMap::new(),
            ran_on: HashMap::new(),
            lost_with_host: HashMap::new(),
            refused_batches: 0,
        }));
        let stop = Arc::new(AtomicBool::new(false));
        let log = BridgeLog::open(&spec.dir)?;
        log.line(&format!(
            "listening on {} for {} actor slots ({}..{}), session {}",
            cfg.endpoints(Side::Learner),
            c.remote_actors,
            first,
            c.actors,
            session.id()
        ));
        let (sh, st, sp) = (shared.clone(), stop.clone(), spec.clone());
        let thread = std::thread::Builder::new()
            .name("bridge".into())
            .spawn(move || {
                let r = Relay::open(&sp, session, sh, log).and_then(|mut r| r.run(&st));
                if let Err(e) = &r {
                    eprintln!("spawn-actors: bridge: {e}");
                }
                r
            })
            .map_err(|source| RuntimeError::Spawn {
                role: "bridge".into(),
                exe: PathBuf::from("(thread)"),
                source,
            })?;
        Ok(LearnerBridge {
            shared,
            stop,
            thread: Some(thread),
        })
    }

    /// Whether the thread is still running (it ends only on a failure or [`Self::stop`]).
    pub(crate) fn alive(&self) -> bool {
        self.thread.as_ref().is_some_and(|t| !t.is_finished())
    }

    /// What happened since the last call.
    pub(crate) fn take_events(&self) -> Vec<HostEvent> {
        std::mem::take(&mut lock(&self.shared).events)
    }

    /// Slots vacant for the grace period: the supervisor runs them from now on.
    pub(crate) fn take_expired(&self) -> Vec<u16> {
        lock(&self.shared).slots.take_expired(Instant::now())
    }

    /// Notes a process of a slot the learner host starts itself.
    pub(crate) fn started_locally(&self, actor: u16, incarnation: u16) {
        lock(&self.shared).slots.started(actor, incarnation);
    }

    /// The newest process of `actor` started anywhere.
    pub(crate) fn incarnation(&self, actor: u16) -> u16 {
        lock(&self.shared)
            .slots
            .get(actor)
            .map_or(0, |s| s.incarnation)
    }

    /// Whether slot `actor` is run by an actor host now, or waits for one.
    pub(crate) fn is_remote(&self, actor: u16) -> bool {
        lock(&self.shared)
            .slots
            .get(actor)
            .is_some_and(|s| s.holder != Holder::Local)
    }

    /// The books of the remote slots so far.
    pub(crate) fn books(&self) -> RemoteBooks {
        let sh = lock(&self.shared);
        RemoteBooks {
            hosts: sh.hosts.clone(),
            relay_dropped: sh.relay_dropped.clone(),
            ran_on: sh.ran_on.clone(),
            newest: sh.slots.iter().map(|s| (s.actor, s.incarnation)).collect(),
            lost_with_host: sh.lost_with_host.clone(),
        }
    }

    /// Stops the thread (the session closes with it: the hosts see the learner host go).
    pub(crate) fn stop(mut self) -> Result<(), RuntimeError> {
        self.stop.store(true, Ordering::Relaxed);
        match self.thread.take().map(JoinHandle::join) {
            Some(Ok(r)) => r,
            Some(Err(_)) => Err(RuntimeError::Invariant("the bridge thread panicked")),
            None => Ok(()),
        }
    }
}

impl Drop for LearnerBridge {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}

/// The thread's state: the session's ports and this host's iceoryx2 ports.
struct Relay {
    spec: RunSpec,
    keys: RemoteKeys,
    session: NetSession,
    shared: Arc<Mutex<Shared>>,
    log: BridgeLog,
    node: Node<Ipc>,
    relays: HashMap<(WireStream, u16), TransitionPublisher<Ipc>>,
    logs: HashMap<u16, (EpisodeLog, u64)>,
    policy: WeightsSubscriber<Ipc>,
    predictor: Option<WeightsSubscriber<Ipc>>,
    sets: Option<InitialStatesSubscriber<Ipc>>,
    status: LearnerStatusSubscriber<Ipc>,
    out: HashMap<LatestKind, NetPublisher<WireLatest>>,
    newest: HashMap<LatestKind, WireLatest>,
    /// Per remote process, forward records passed to this host's stream (delivered or not).
    relayed: HashMap<(u16, u16), u64>,
    /// Per host, when its final message was first put off because batches it counted had
    /// not all arrived.
    deferred: HashMap<String, Instant>,
}

impl Relay {
    fn open(
        spec: &RunSpec,
        session: NetSession,
        shared: Arc<Mutex<Shared>>,
        log: BridgeLog,
    ) -> Result<Self, RuntimeError> {
        let keys = RemoteKeys::new(spec.names.run_id());
        let node = spec.node("bridge")?;
        let (names, sizing) = (&spec.names, &spec.sizing);
        let s = spec.strategies;
        let mut out = HashMap::new();
        for kind in LatestKind::ALL {
            out.insert(kind, session.publisher(&keys.latest(kind))?);
        }
        Ok(Relay {
            policy: WeightsSubscriber::open(&node, names, sizing, Weights::Policy)?,
            predictor: s
                .trains_predictor()
                .then(|| WeightsSubscriber::open(&node, names, sizing, Weights::Predictor))
                .transpose()?,
            sets: s
                .uses_reset_buffers()
                .then(|| InitialStatesSubscriber::open(&node, names, sizing))
                .transpose()?,
            status: LearnerStatusSubscriber::open(&node, names, sizing)?,
            spec: spec.clone(),
            keys,
            session,
            shared,
            log,
            node,
            relays: HashMap::new(),
            logs: HashMap::new(),
            out,
            newest: HashMap::new(),
            relayed: HashMap::new(),
            deferred: HashMap::new(),
        })
    }

    fn run(&mut self, stop: &AtomicBool) -> Result<(), RuntimeError> {
        let _alive = self.session.token(&self.keys.learner())?;
        let joins = self.session.queryable(JOIN_KEY)?;
        let dones = self.session.queryable(&self.keys.done())?;
        let latest = self.session.queryable(&self.keys.latest_all())?;
        let batches = self
            .session
            .subscribe::<WireBatch>(&self.keys.batches_all(), batch_queue(&self.spec))?;
        let messages = self
            .session
            .subscribe::<HostMessage>(&self.keys.host_all(), 1024)?;
        let watch = self.session.watch(&self.keys.alive_all())?;
        while !stop.load(Ordering::Relaxed) {
            let mut busy = self.send_latest()?;
            for _ in 0..64 {
                match batches.try_recv() {
                    Ok(Some((key, b))) => {
                        busy = true;
                        self.relay(host_of_key(&key), b)?;
                    }
                    Ok(None) => break,
                    Err(e) => {
                        self.log.line(&format!("refused a batch: {e}"));
                        busy = true;
                    }
                }
            }
            while let Some(m) = messages.try_recv().transpose() {
                busy = true;
                match m {
                    Ok((key, m)) => self.host_message(host_of_key(&key), m)?,
                    Err(e) => self.log.line(&format!("refused a host message: {e}")),
                }
            }
            while let Some(q) = joins.try_recv()? {
                busy = true;
                self.join(&q)?;
            }
            while let Some(q) = dones.try_recv()? {
                busy = true;
                self.done(&q)?;
            }
            while let Some(q) = latest.try_recv()? {
                busy = true;
                for (kind, v) in &self.newest {
                    q.reply_on(&self.keys.latest(*kind), v)?;
                }
            }
            while let Some(seen) = watch.try_recv()? {
                busy = true;
                if let Seen::Gone(key) = seen {
                    self.host_gone(host_of_key(&key));
                }
            }
            if !busy {
                // Idle: wait for the next batch (the commonest message) for a moment.
                if let Some((key, b)) = batches.recv_timeout(Duration::from_millis(2))? {
                    self.relay(host_of_key(&key), b)?;
                }
            }
        }
        let refused = lock(&self.shared).refused_batches;
        self.log.line(&format!(
            "stopped; {refused} batches refused (from hosts that no longer held their slot)"
        ));
        Ok(())
    }

    /// Sends on whatever is newest on this host; returns whether anything was.
    fn send_latest(&mut self) -> Result<bool, RuntimeError> {
        let mut fresh = Vec::new();
        self.policy.take_latest(|h, bytes| {
            fresh.push(WireLatest::weights(LatestKind::Policy, h, bytes));
        })?;
        if let Some(p) = &self.predictor {
            p.take_latest(|h, bytes| {
                fresh.push(WireLatest::weights(LatestKind::Predictor, h, bytes));
            })?;
        }
        if let Some(s) = self
            .sets
            .as_ref()
            .map(|s| s.take_latest())
            .transpose()?
            .flatten()
        {
            fresh.push(WireLatest::initial_states(&s));
        }
        if let Some(s) = self.status.take_latest()? {
            fresh.push(WireLatest::status(&s));
        }
        let any = !fresh.is_empty();
        for v in fresh {
            let kind = v.kind();
            if let Some(p) = self.out.get_mut(&kind) {
                p.put(&v)?;
            }
            self.newest.insert(kind, v);
        }
        Ok(any)
    }

    /// Passes one remote batch on to this host's consumers.
    fn relay(&mut self, host: &str, b: WireBatch) -> Result<(), RuntimeError> {
        {
            // From the host that holds the slot, and its newest process (a batch may come
            // before that process's `Started`, which travels on another key).
            let mut sh = lock(&self.shared);
            let newest = sh.slots.get(b.actor_id).map_or(0, |s| s.incarnation);
            if !sh.slots.held_by(b.actor_id, host) || b.incarnation < newest {
                sh.refused_batches += 1;
                return Ok(());
            }
            if b.incarnation > newest {
                sh.slots.started(b.actor_id, b.incarnation);
                sh.ran_on
                    .insert((b.actor_id, b.incarnation), host.to_owned());
            }
        }
        let key = (b.stream, b.actor_id);
        if !self.relays.contains_key(&key) {
            let stream = match b.stream {
                WireStream::Forward => Stream::Forward,
                WireStream::ResetStates => Stream::ResetStates,
            };
            let p = TransitionPublisher::open_stream(
                &self.node,
                &self.spec.names,
                &self.spec.sizing,
                stream,
                b.actor_id,
                b.incarnation,
            )?;
            self.relays.insert(key, p);
        }
        let Some(p) = self.relays.get_mut(&key) else {
            return Err(RuntimeError::Invariant("relay publisher just opened"));
        };
        let d = p.relay(b.seq, b.actor_id, b.incarnation, &b.records)?;
        if b.stream == WireStream::Forward {
            *self.relayed.entry((b.actor_id, b.incarnation)).or_default() += b.records.len() as u64;
        }
        if b.stream == WireStream::Forward && d.dropped_records > 0 {
            *lock(&self.shared)
                .relay_dropped
                .entry((b.actor_id, b.incarnation))
                .or_default() += d.dropped_records;
        }
        Ok(())
    }

    fn host_message(&mut self, host: &str, m: HostMessage) -> Result<(), RuntimeError> {
        match m {
            HostMessage::Episode { actor, index, line } => {
                self.file_episode(host, actor, index, &line)
            }
            HostMessage::Books(b) => {
                if let Some(h) = lock(&self.shared).hosts.get_mut(host) {
                    h.books = b;
                }
                Ok(())
            }
            HostMessage::Started { actor, incarnation } => {
                let mut sh = lock(&self.shared);
                if sh.slots.held_by(actor, host) {
                    sh.slots.started(actor, incarnation);
                    sh.ran_on.insert((actor, incarnation), host.to_owned());
                }
                Ok(())
            }
        }
    }

    /// Appends line `index` of `actor`'s log (sent by `host`) to this host's log for that
    /// slot, once: a line already filed, or from a host that no longer holds the slot, is
    /// dropped.
    fn file_episode(
        &mut self,
        host: &str,
        actor: u16,
        index: u64,
        line: &str,
    ) -> Result<(), RuntimeError> {
        if !lock(&self.shared).slots.held_by(actor, host) {
            return Ok(());
        }
        if !self.logs.contains_key(&actor) {
            let path = log_path(&self.spec.dir, actor);
            let len = read_records(&path)?.len() as u64;
            self.logs.insert(actor, (EpisodeLog::open(&path)?, len));
        }
        let Some((log, len)) = self.logs.get_mut(&actor) else {
            return Err(RuntimeError::Invariant("episode log just opened"));
        };
        if index != *len {
            if index > *len {
                self.log.line(&format!(
                    "{host}: actor {actor}'s episode {index} came before {len}; dropped"
                ));
            }
            return Ok(());
        }
        let rec: EpisodeRecord = json_file::from_text("episode record", line)?;
        if rec.actor != actor {
            self.log.line(&format!(
                "{host}: a record of actor {} sent as actor {actor}'s; dropped",
                rec.actor
            ));
            return Ok(());
        }
        log.append(&rec)?;
        *len += 1;
        Ok(())
    }

    fn join(&mut self, q: &Pending) -> Result<(), RuntimeError> {
        let reply = match q.request::<JoinRequest>() {
            Ok(req) => self.decide(&req),
            Err(e) => JoinReply::Refused {
                handshake: WireHandshake::CURRENT,
                reason: format!("not a join request this build can read ({e})"),
            },
        };
        if let JoinReply::Refused { reason, .. } = &reply {
            self.log.line(&format!("refused a join: {reason}"));
        }
        Ok(q.reply(&reply)?)
    }

    fn decide(&mut self, req: &JoinRequest) -> JoinReply {
        let refuse = |reason: String| JoinReply::Refused {
            handshake: WireHandshake::CURRENT,
            reason,
        };
        if let Err(e) = req.handshake.check() {
            return refuse(format!(
                "host {:?} runs another build: {e} (learner host: protocol {}, layout hash {:#018x}; {:?}: protocol {}, layout hash {:#018x})",
                req.host,
                WireHandshake::CURRENT.protocol_version,
                WireHandshake::CURRENT.layout_hash,
                req.host,
                req.handshake.protocol_version,
                req.handshake.layout_hash
            ));
        }
        if let Err(e) = check_host_name(&req.host) {
            return refuse(e);
        }
        let ids = match lock(&self.shared).slots.grant(&req.host, req.actors) {
            Ok(ids) => ids,
            Err(e) => return refuse(e),
        };
        // A slot's log lines (and its open log here: the host continues it).
        let mut slots = Vec::new();
        for &actor in &ids {
            self.logs.remove(&actor);
            let records = match read_records(&log_path(&self.spec.dir, actor)) {
                Ok(r) => r,
                Err(e) => return refuse(format!("the learner host cannot read its log: {e}")),
            };
            let mut log_lines = Vec::with_capacity(records.len());
            for r in &records {
                match json_file::to_text("episode record", r) {
                    Ok(l) => log_lines.push(l),
                    Err(e) => return refuse(e.to_string()),
                }
            }
            slots.push(SlotGrant { actor, log_lines });
        }
        let manifest_json = match json_file::to_text("manifest", &self.spec.manifest) {
            Ok(m) => m,
            Err(e) => return refuse(e.to_string()),
        };
        {
            let mut sh = lock(&self.shared);
            let h = sh.hosts.entry(req.host.clone()).or_default();
            h.finished = false;
            for &a in &ids {
                if !h.actors.contains(&a) {
                    h.actors.push(a);
                }
            }
        }
        self.log
            .line(&format!("{} joined: actor slots {ids:?}", req.host));
        JoinReply::Granted(JoinGrant {
            handshake: WireHandshake::CURRENT,
            run_id: self.spec.names.run_id().to_string(),
            manifest_json,
            slots,
        })
    }

    /// Files an actor host's last word: its remaining episode lines, its processes'
    /// reports, its books; then its slots are done.
    fn done(&mut self, q: &Pending) -> Result<(), RuntimeError> {
        let d: HostDone = match q.request() {
            Ok(d) => d,
            Err(e) => {
                self.log.line(&format!("refused a final message: {e}"));
                return Ok(q.reply(&false)?);
            }
        };
        let held = lock(&self.shared).slots.of_host(&d.host);
        if held.is_empty() {
            self.log.line(&format!(
                "{}: final message from a host without slots; ignored",
                d.host
            ));
            return Ok(q.reply(&false)?);
        }
        // Batches and this message travel separately: file it once every batch the host
        // says it sent has been passed on (its next try, a few seconds later), so that the
        // learner has them before the run ends. After 5 s it is filed as it is.
        let missing: u64 = d
            .books
            .iter()
            .map(|b| {
                b.records.saturating_sub(
                    self.relayed
                        .get(&(b.actor, b.incarnation))
                        .copied()
                        .unwrap_or(0),
                )
            })
            .sum();
        if missing > 0 {
            let since = *self
                .deferred
                .entry(d.host.clone())
                .or_insert_with(Instant::now);
            if since.elapsed() < Duration::from_secs(5) {
                return Ok(());
            }
            self.log.line(&format!(
                "{}: {missing} forward transitions it sent never arrived; filing its books as they are",
                d.host
            ));
        }
        for (actor, index, line) in &d.episodes {
            self.file_episode(&d.host, *actor, *index, line)?;
        }
        let dir = self.spec.dir.join("actors");
        std::fs::create_dir_all(&dir).map_err(RuntimeError::io("create", &dir))?;
        for text in &d.reports {
            let r: ActorReport = json_file::from_text("actor report", text)?;
            if !held.contains(&r.actor) {
                continue;
            }
            json_file::write(
                &dir.join(format!("actor-{}-{}.json", r.actor, r.incarnation)),
                &r,
            )?;
        }
        {
            let mut sh = lock(&self.shared);
            sh.slots.host_finished(&d.host);
            if let Some(h) = sh.hosts.get_mut(&d.host) {
                h.finished = true;
                h.books = d.books.clone();
            }
        }
        self.log.line(&format!(
            "{} finished: {} reports filed",
            d.host,
            d.reports.len()
        ));
        Ok(q.reply(&true)?)
    }

    fn host_gone(&mut self, host: &str) {
        let mut sh = lock(&self.shared);
        let finished = sh.hosts.get(host).is_none_or(|h| h.finished);
        if finished {
            return;
        }
        let ids = sh.slots.host_lost(host, Instant::now());
        let with_inc: Vec<(u16, u16)> = ids
            .iter()
            .map(|&a| (a, sh.slots.get(a).map_or(0, |s| s.incarnation)))
            .collect();
        let books = sh
            .hosts
            .get(host)
            .map(|h| h.books.clone())
            .unwrap_or_default();
        for &(a, inc) in with_inc.iter().filter(|&&(_, inc)| inc > 0) {
            let sent = books
                .iter()
                .find(|b| (b.actor, b.incarnation) == (a, inc))
                .map_or(0, |b| b.records);
            sh.lost_with_host.insert((a, inc), sent);
        }
        if let Some(h) = sh.hosts.get_mut(host) {
            h.lost = true;
        }
        sh.events.push(HostEvent::Lost(host.to_owned(), with_inc));
        drop(sh);
        for a in &ids {
            self.logs.remove(a);
        }
        self.log
            .line(&format!("{host} lost: actor slots {ids:?} are vacant"));
    }
}

/// The last segment of a key (`…/batch/<host>` → `<host>`).
fn host_of_key(key: &str) -> &str {
    key.rsplit('/').next().unwrap_or(key)
}
