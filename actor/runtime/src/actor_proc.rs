//! The actor process: Algorithm 1's episode state machine over one simulator with a
//! [`RemoteBrain`] — the local inference copies of the policy and RND, refreshed from the
//! learner's latest weights; transitions rendered straight into loaned shared memory and
//! published in batches; reset-phase states to the curriculum daemon; the next initial state
//! from the daemon's latest informative set.
//!
//! Flow control: in lossless mode the actor sends batch `q` only while
//! `q < acked + window`, where `acked` is what the learner's status says it has processed
//! of this process; otherwise it waits on the status event (no spinning). Without it the
//! transport drops what the learner has no room for, and counts it.

use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use learner::InferencePolicy;
use novelty::{Rnd, Rng64, SplitMix64};
pub use proto::ActorReport;
use proto::{LearnerStatus, Phase, RunKind, TransitionFlags};
use sim::{Action, POLICY_OBS_LEN};

use actor::local::build_rnd;
use actor::method::{Driver, NextInitialState, Strategies};
use actor::{AbortedState, ActorError, Brain, EpisodeRunner, HandOverLearning, Step};
use transport::{
    InitialStatesSubscriber, LearnerStatusSubscriber, OpenBatch, PublishStats, Stream,
    TransitionPublisher, Weights, WeightsSubscriber, monotonic_ns,
};

use crate::episode_log::{EpisodeLog, EpisodeRecord, log_path, repair_and_read};
use crate::error::RuntimeError;
use crate::signals;
use crate::spec::RunSpec;

type Ipc = ipc::Service;

/// The learning side of an actor process: inference copies, publishers, subscribers.
#[derive(Debug)]
pub struct RemoteBrain {
    id: u16,
    incarnation: u16,
    strategies: Strategies,
    /// What SAC learns from the rule-based agent's drives: those transitions go to the
    /// learner on the forward stream, as [`Phase::ResetToGoal`] records (SAC's replay only).
    hand_over: HandOverLearning,
    forward: TransitionPublisher<Ipc>,
    forward_batch: Option<OpenBatch<Ipc>>,
    resets: Option<TransitionPublisher<Ipc>>,
    reset_batch: Option<OpenBatch<Ipc>>,
    weights: WeightsSubscriber<Ipc>,
    predictor_weights: Option<WeightsSubscriber<Ipc>>,
    sets: Option<InitialStatesSubscriber<Ipc>>,
    status: LearnerStatusSubscriber<Ipc>,
    policy: InferencePolicy,
    rnd: Option<Rnd>,
    policy_version: u64,
    have_policy: bool,
    /// Compute every rendered forward state's novelty (the inference ingest benchmark).
    ingest_novelty: bool,
    have_predictor: bool,
    set: Vec<u16>,
    have_set: bool,
    /// `curriculum.uniform-mix`
    uniform_mix: f32,
    rng: SplitMix64,
    lossless: bool,
    window: u64,
    learner_incarnation: u64,
    credit_base: u64,
    books: crate::books::Books,
    have_status: bool,
    episode_base: u64,
    step_quota: u64,
    forward_steps: u64,
    credit_wait: Duration,
    start_ns: u64,
}

fn invariant(what: &'static str) -> RuntimeError {
    RuntimeError::Invariant(what)
}

impl RemoteBrain {
    /// Opens every port actor `id` (process `incarnation`) of `spec` needs for the run's
    /// episode strategies.
    pub fn open(
        spec: &RunSpec,
        node: &Node<Ipc>,
        id: u16,
        incarnation: u16,
        episode_base: u64,
    ) -> Result<Self, RuntimeError> {
        let (names, sizing) = (&spec.names, &spec.sizing);
        let strategies = spec.strategies;
        let novelty = strategies.trains_predictor();
        // The inference ingest benchmark computes every rendered state's novelty with an RND
        // of its own (untrained: the ingest learner publishes no weights).
        let ingest_novelty = spec.kind == RunKind::IngestInference;
        let informative = strategies.next == NextInitialState::Informative;
        let learns = matches!(spec.kind, RunKind::Train(_)) && strategies.trains_policy();
        let cfg = &spec.training;
        // Reset states go to the curriculum daemon for e_i and, for every method that aborts
        // on novelty, for the calibration scale it sends back with each set.
        let daemon = strategies.uses_reset_buffers();
        let forward = TransitionPublisher::open_stream(
            node,
            names,
            sizing,
            Stream::Forward,
            id,
            incarnation,
        )?;
        let resets = daemon
            .then(|| {
                TransitionPublisher::open_stream(
                    node,
                    names,
                    sizing,
                    Stream::ResetStates,
                    id,
                    incarnation,
                )
            })
            .transpose()?;
        let weights = WeightsSubscriber::open(node, names, sizing, Weights::Policy)?;
        let predictor_weights = novelty
            .then(|| WeightsSubscriber::open(node, names, sizing, Weights::Predictor))
            .transpose()?;
        let sets = daemon
            .then(|| InitialStatesSubscriber::open(node, names, sizing))
            .transpose()?;
        let status = LearnerStatusSubscriber::open(node, names, sizing)?;
        let hidden = spec.training.learner.sac.net.hidden;
        let rnd = (novelty || ingest_novelty)
            .then(|| build_rnd(&spec.training, spec.seed()))
            .transpose()?;
        Ok(RemoteBrain {
            id,
            incarnation,
            strategies,
            hand_over: cfg.hand_over_learning(learns),
            forward,
            forward_batch: None,
            resets,
            reset_batch: None,
            weights,
            predictor_weights,
            sets,
            status,
            policy: InferencePolicy::new(POLICY_OBS_LEN, hidden),
            rnd,
            policy_version: 0,
            // A random driver needs no policy; the ingest benchmarks' learner sends none, so
            // the inference one drives the zero policy (uniform; the same arithmetic).
            have_policy: strategies.driver == Driver::Random || spec.ingest_only(),
            ingest_novelty,
            have_predictor: !novelty,
            set: Vec::new(),
            have_set: !informative,
            uniform_mix: spec.training.curriculum.uniform_mix,
            rng: SplitMix64::new(spec.actor_seed(id, incarnation) ^ 0x5eed),
            lossless: spec.lossless(),
            window: u64::from(spec.manifest.config.window_batches.max(1)),
            learner_incarnation: 0,
            credit_base: 0,
            books: crate::books::Books::default(),
            have_status: false,
            episode_base,
            step_quota: spec.step_quota(id),
            forward_steps: 0,
            credit_wait: Duration::ZERO,
            start_ns: 0,
        })
    }

    /// Waits (event-driven) until the learner's status and weights — and the daemon's set
    /// and the predictor weights where the method uses them — have arrived.
    pub fn wait_ready(&mut self, timeout: Duration) -> Result<(), RuntimeError> {
        let t0 = Instant::now();
        loop {
            self.sync()?;
            if self.have_policy && self.have_predictor && self.have_set && self.have_status {
                return Ok(());
            }
            if signals::stop_requested() {
                return Err(RuntimeError::Stopped);
            }
            if t0.elapsed() > timeout {
                let mut missing = Vec::new();
                if !self.have_status {
                    missing.push("learner status");
                }
                if !self.have_policy {
                    missing.push("policy weights");
                }
                if !self.have_predictor {
                    missing.push("predictor weights");
                }
                if !self.have_set {
                    missing.push("initial-state set");
                }
                return Err(RuntimeError::Timeout {
                    id: self.id,
                    waited_s: timeout.as_secs_f64(),
                    missing: missing.join(", "),
                });
            }
            self.status.wait(Duration::from_millis(50))?;
        }
    }

    /// Takes whatever is newest: weights, predictor weights, initial-state set, status.
    fn sync(&mut self) -> Result<(), RuntimeError> {
        let mut failure: Option<RuntimeError> = None;
        let policy = &mut self.policy;
        if let Some(v) = self.weights.take_latest(|_, bytes| {
            if let Err(e) = policy.load_blob(bytes) {
                failure = Some(e.into());
            }
        })? {
            self.policy_version = v;
            self.have_policy = failure.is_none();
        }
        if let (Some(sub), Some(rnd)) = (&self.predictor_weights, self.rnd.as_mut())
            && sub
                .take_latest(|_, bytes| {
                    if let Err(e) = rnd.import(bytes) {
                        failure = Some(e.into());
                    }
                })?
                .is_some()
        {
            self.have_predictor = failure.is_none();
        }
        if let Some(e) = failure {
            return Err(e);
        }
        if let Some(sub) = &self.sets
            && let Some(set) = sub.take_latest()?
        {
            self.set.clear();
            self.set.extend_from_slice(set.ids());
            self.have_set = true;
            if let (Some(rnd), Some(scale)) = (self.rnd.as_mut(), set.scale()) {
                rnd.set_reset_anchor(scale);
            }
        }
        if let Some(st) = self.status.take_latest()? {
            self.apply_status(&st);
        }
        Ok(())
    }

    fn apply_status(&mut self, st: &LearnerStatus) {
        let next = self.forward.next_seq();
        if st.incarnation != self.learner_incarnation {
            if self.have_status {
                // A new learner process: what the old one had not acknowledged is gone
                // with it; start a fresh window from here.
                self.books.learner_replaced();
            }
            self.learner_incarnation = st.incarnation;
            self.credit_base = next;
            self.have_status = true;
        }
        if let Some(acked) = st.acked_for(self.id, self.incarnation) {
            self.credit_base = self.credit_base.max(acked);
            self.books.acked(acked);
        }
    }

    fn has_credit(&self) -> bool {
        !self.lossless || self.forward.next_seq() < self.credit_base + self.window
    }

    fn loan_forward(&mut self) -> Result<(), RuntimeError> {
        if self.forward_batch.is_some() {
            return Ok(());
        }
        if !self.has_credit() {
            let t0 = Instant::now();
            while !self.has_credit() {
                if signals::stop_requested() {
                    return Err(RuntimeError::Stopped);
                }
                self.status.wait(Duration::from_millis(50))?;
                if let Some(st) = self.status.take_latest()? {
                    self.apply_status(&st);
                }
            }
            self.credit_wait += t0.elapsed();
        }
        self.forward_batch = Some(self.forward.loan_batch()?);
        Ok(())
    }

    /// Commits the forward record just written; sends the batch when it is full.
    fn commit_forward(&mut self) -> Result<(), ActorError> {
        let batch = self
            .forward_batch
            .as_mut()
            .ok_or_else(|| invariant("no forward batch"))?;
        batch.commit();
        if batch.is_full()
            && let Some(b) = self.forward_batch.take()
        {
            self.send_forward(b)?;
            self.sync()?;
        }
        Ok(())
    }

    /// Sends a forward batch and enters it in the books.
    fn send_forward(&mut self, b: OpenBatch<Ipc>) -> Result<(), RuntimeError> {
        let (seq, records) = (self.forward.next_seq(), b.len() as u64);
        let d = self.forward.send(b)?;
        self.books.sent(seq, records, &d);
        Ok(())
    }

    fn forward_record(&mut self) -> Result<&mut proto::Transition, RuntimeError> {
        self.loan_forward()?;
        self.forward_batch
            .as_mut()
            .map(OpenBatch::current)
            .ok_or_else(|| invariant("no forward batch"))
    }

    fn reset_record(&mut self) -> Result<&mut proto::Transition, RuntimeError> {
        if self.reset_batch.is_none() {
            let publ = self
                .resets
                .as_mut()
                .ok_or_else(|| invariant("reset state for a method without a curriculum"))?;
            self.reset_batch = Some(publ.loan_batch()?);
        }
        self.reset_batch
            .as_mut()
            .map(OpenBatch::current)
            .ok_or_else(|| invariant("no reset batch"))
    }

    /// Writes step `t` of `phase` into the next record of the forward stream and commits it.
    fn publish_step(&mut self, t: &Step<'_>, phase: Phase) -> Result<(), ActorError> {
        let (id, version, episode) = (self.id, self.policy_version, self.episode_base + t.episode);
        let rec = self.forward_record()?;
        rec.obs.copy_from_slice(t.obs);
        rec.next_obs.copy_from_slice(t.next_obs);
        rec.reward = t.reward;
        rec.step = t.step;
        rec.episode_id = episode;
        rec.policy_version = version;
        rec.stamp_ns = monotonic_ns();
        rec.actor_id = id;
        rec.initial_state = t.initial_state as u16;
        rec.action = t.action.index() as u8;
        let mut bits = 0;
        if t.done {
            bits |= TransitionFlags::DONE;
        }
        if t.truncated {
            bits |= TransitionFlags::TRUNCATED;
        }
        if t.collision {
            bits |= TransitionFlags::COLLISION;
        }
        rec.flags = TransitionFlags::new(phase, bits);
        self.commit_forward()
    }

    /// Sends the partly filled batches (at the end of the process).
    pub fn flush(&mut self) -> Result<(), RuntimeError> {
        if let Some(b) = self.forward_batch.take() {
            self.send_forward(b)?;
        }
        if let (Some(b), Some(p)) = (self.reset_batch.take(), self.resets.as_mut()) {
            p.send(b)?;
        }
        Ok(())
    }

    /// Policy version in use.
    pub fn policy_version(&self) -> u64 {
        self.policy_version
    }

    /// The report of this process so far.
    pub fn report(&self) -> ActorReport {
        let f: PublishStats = self.forward.stats();
        let r = self.resets.as_ref().map(|p| p.stats()).unwrap_or_default();
        ActorReport {
            actor: self.id,
            incarnation: self.incarnation,
            published: f.records,
            dropped: f.dropped_records,
            unacked_at_learner_restart: self.books.unacked_batches_at_restart(),
            received_by_earlier_learners: self.books.acked_earlier(),
            lost: self.books.lost(),
            reset_published: r.records,
            reset_dropped: r.dropped_records,
            credit_wait_s: self.credit_wait.as_secs_f64(),
            start_ns: self.start_ns,
            end_ns: monotonic_ns(),
            ..ActorReport::default()
        }
    }
}

impl Brain for RemoteBrain {
    fn act(&mut self, obs: &[f32]) -> Result<Action, ActorError> {
        let u = self.rng.next_f32();
        actor::policy::sample_action("forward", &mut self.policy, obs, u)
    }

    fn forward_bev(&mut self) -> Result<&mut [u8], ActorError> {
        Ok(&mut self.forward_record()?.bev[..])
    }

    fn should_abort(&mut self) -> Result<bool, ActorError> {
        let rnd = self
            .rnd
            .as_ref()
            .ok_or_else(|| invariant("abort without RND"))?;
        let bev = &self
            .forward_batch
            .as_mut()
            .ok_or_else(|| invariant("abort check before rendering"))?
            .current()
            .bev;
        Ok(rnd.should_abort(bev)?)
    }

    fn forward_transition(&mut self, t: &Step<'_>) -> Result<(), ActorError> {
        if signals::stop_requested()
            || (self.step_quota > 0 && self.forward_steps >= self.step_quota)
        {
            return Err(ActorError::Stopped);
        }
        if self.start_ns == 0 {
            self.start_ns = monotonic_ns();
        }
        if self.ingest_novelty {
            // What `ours`' abort check costs on this state (never acted on).
            let n = self.should_abort()?;
            std::hint::black_box(n);
        }
        self.forward_steps += 1;
        self.publish_step(t, Phase::Forward)
    }

    fn hand_over_learning(&self) -> HandOverLearning {
        self.hand_over
    }

    fn reset_drive_transition(&mut self, t: &Step<'_>) -> Result<(), ActorError> {
        if signals::stop_requested() {
            return Err(ActorError::Stopped);
        }
        // The runner asks `hand_over_learning` per drive; this guards other callers.
        if !self.hand_over.learns_any_reset_drive() {
            return Ok(());
        }
        // Not a forward step: no part of the step quota, and its BEV bytes are not written
        // (the learner reads none of a reset-drive record's mask).
        self.publish_step(t, Phase::ResetToGoal)
    }

    fn aborted_return(&mut self, t: &Step<'_>) -> Result<(), ActorError> {
        if self.hand_over.abort_bootstrap().is_none() {
            return Ok(());
        }
        self.publish_step(t, Phase::ResetToGoal)
    }

    fn failed_hand_over(&mut self, t: &Step<'_>) -> Result<(), ActorError> {
        if self.hand_over.failure_reward().is_none() {
            return Ok(());
        }
        self.publish_step(t, Phase::ResetToGoal)
    }

    fn aborted_state(&mut self, s: &AbortedState<'_>) -> Result<(), ActorError> {
        if signals::stop_requested() {
            return Err(ActorError::Stopped);
        }
        let (id, version, episode) = (self.id, self.policy_version, self.episode_base + s.episode);
        let rec = self.forward_record()?;
        rec.obs.copy_from_slice(s.obs);
        rec.next_obs.copy_from_slice(s.obs);
        rec.reward = 0.0;
        rec.step = s.step;
        rec.episode_id = episode;
        rec.policy_version = version;
        rec.stamp_ns = monotonic_ns();
        rec.actor_id = id;
        rec.initial_state = s.initial_state as u16;
        rec.action = 0;
        // A state, not a transition: the learner gives it to the RND predictor only.
        rec.flags = TransitionFlags::new(Phase::Forward, TransitionFlags::ABORT);
        self.commit_forward()
    }

    fn reset_bev(&mut self) -> Result<&mut [u8], ActorError> {
        Ok(&mut self.reset_record()?.bev[..])
    }

    fn reset_state(&mut self, initial_state: usize) -> Result<(), ActorError> {
        let id = self.id;
        let rec = self.reset_record()?;
        rec.actor_id = id;
        rec.initial_state = initial_state as u16;
        rec.stamp_ns = monotonic_ns();
        rec.flags = TransitionFlags::new(Phase::ResetToGoal, 0);
        let batch = self
            .reset_batch
            .as_mut()
            .ok_or_else(|| invariant("no reset batch"))?;
        batch.commit();
        if batch.is_full()
            && let (Some(b), Some(p)) = (self.reset_batch.take(), self.resets.as_mut())
        {
            p.send(b).map_err(RuntimeError::from)?;
        }
        Ok(())
    }

    fn next_initial_state(&mut self, n: usize) -> Result<usize, ActorError> {
        if signals::stop_requested() {
            return Err(ActorError::Stopped);
        }
        self.sync()?;
        if self.strategies.next == NextInitialState::Informative {
            return Ok(novelty::draw_initial_state(
                &self.set,
                n,
                self.uniform_mix,
                &mut self.rng,
            ));
        }
        Ok(self.rng.below(n))
    }
}

/// Runs process `incarnation` of actor `id` until its quota is done or it is told to stop.
pub fn run_actor(spec: &RunSpec, id: u16, incarnation: u16) -> Result<ActorReport, RuntimeError> {
    signals::install();
    if id >= spec.actors() {
        return Err(RuntimeError::ActorId {
            id,
            actors: spec.actors(),
        });
    }
    let path = log_path(&spec.dir, id);
    let mut done = repair_and_read(&path)?.len() as u64;
    let quota = spec.episode_quota(id);
    let node = spec.node(&format!("actor-{id}-{incarnation}"))?;
    let mut brain = RemoteBrain::open(spec, &node, id, incarnation, done)?;
    let timeout = Duration::from_secs_f64(spec.training.runtime.startup_timeout_s.max(1.0));
    let mut report = match brain.wait_ready(timeout) {
        Ok(()) => {
            let mut log = EpisodeLog::open(&path)?;
            run_episodes(
                spec,
                id,
                incarnation,
                quota,
                &mut done,
                &mut brain,
                &mut log,
            )?
        }
        Err(RuntimeError::Stopped) => ActorReport::default(),
        Err(e) => return Err(e),
    };
    brain.flush()?;
    let r = brain.report();
    report = ActorReport {
        episodes: report.episodes,
        forward_steps: report.forward_steps,
        reset_steps: report.reset_steps,
        ..r
    };
    let dir = spec.dir.join("actors");
    std::fs::create_dir_all(&dir).map_err(RuntimeError::io("create", &dir))?;
    proto::json_file::write(&dir.join(format!("actor-{id}-{incarnation}.json")), &report)?;
    Ok(report)
}

fn run_episodes(
    spec: &RunSpec,
    id: u16,
    incarnation: u16,
    quota: Option<u64>,
    done: &mut u64,
    brain: &mut RemoteBrain,
    log: &mut EpisodeLog,
) -> Result<ActorReport, RuntimeError> {
    let mut report = ActorReport::default();
    if quota.is_some_and(|q| *done >= q) {
        return Ok(report);
    }
    let seed = spec.actor_seed(id, incarnation);
    let mut runner = match EpisodeRunner::new(
        spec.task,
        spec.training.env.clone(),
        spec.strategies,
        seed,
        brain,
    ) {
        Ok(r) => r,
        Err(ActorError::Stopped) => return Ok(report),
        Err(e) => return Err(e.into()),
    };
    runner.spare_goal(spec.training.rnd.abort_spare_goal_m);
    runner.abort_preview(
        spec.training.rnd.abort_preview_decel,
        spec.training.rnd.abort_preview_traffic,
    );
    while quota.is_none_or(|q| *done < q) {
        match runner.run_episode(brain) {
            Ok(o) => {
                log.append(&EpisodeRecord {
                    actor: id,
                    incarnation,
                    episode: *done,
                    outcome: o,
                    policy_version: brain.policy_version(),
                })?;
                *done += 1;
                report.episodes += 1;
            }
            Err(ActorError::Stopped) => break,
            Err(e) => return Err(e.into()),
        }
    }
    report.forward_steps = runner.counters().forward_steps;
    report.reset_steps = runner.counters().reset_steps;
    Ok(report)
}
