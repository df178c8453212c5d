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
use proto::{LearnerStatus, Phase, TransitionFlags};
use serde::Serialize;
use sim::{Action, POLICY_OBS_LEN};

use crate::clock::monotonic_ns;
use crate::episode::{AbortedState, Brain, EpisodeRunner, Step};
use crate::error::ActorError;
use crate::local::build_rnd;
use crate::method::MethodStrategies;
use crate::method::{AbortRule, Method, NextInitialState, Strategies};
use crate::runtime::episode_log::{EpisodeLog, log_path, record_of, repair_and_read};
use crate::runtime::signals;
use crate::runtime::spec::RunSpec;
use crate::transport::{
    InitialStatesSubscriber, LearnerStatusSubscriber, OpenBatch, PublishStats, Stream,
    TransitionPublisher, Weights, WeightsSubscriber,
};

type Ipc = ipc::Service;

/// What an actor process did, written to `DIR/actors/actor-<id>-<incarnation>.json` when it
/// ends cleanly.
#[derive(Clone, Debug, Default, Serialize)]
pub struct ActorReport {
    /// The actor.
    pub actor: u16,
    /// Its process.
    pub incarnation: u16,
    /// Episodes this process finished.
    pub episodes: u64,
    /// Forward steps (= forward transitions published).
    pub forward_steps: u64,
    /// Rule-based steps.
    pub reset_steps: u64,
    /// Forward transitions sent.
    pub published: u64,
    /// Forward transitions the transport refused for a full learner queue.
    pub dropped: u64,
    /// Forward batches not yet acknowledged when the learner was replaced.
    pub unacked_at_learner_restart: u64,
    /// Reset-phase states sent to the curriculum daemon.
    pub reset_published: u64,
    /// Reset-phase states the transport refused.
    pub reset_dropped: u64,
    /// Seconds spent waiting for the learner's credit.
    pub credit_wait_s: f64,
    /// Host monotonic clock at the first step, ns.
    pub start_ns: u64,
    /// Host monotonic clock after the last batch was sent, ns.
    pub end_ns: u64,
}

/// The learning side of an actor process: inference copies, publishers, subscribers.
#[derive(Debug)]
pub struct RemoteBrain {
    id: u16,
    incarnation: u16,
    strategies: Strategies,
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
    unacked_at_restart: u64,
    have_status: bool,
    episode_base: u64,
    step_quota: u64,
    forward_steps: u64,
    bev_always: bool,
    credit_wait: Duration,
    start_ns: u64,
}

fn invariant(what: &str) -> ActorError {
    ActorError::Config(format!("internal: {what}"))
}

impl RemoteBrain {
    /// Opens every port actor `id` (process `incarnation`) of `spec` needs. `method` is the
    /// method the episodes run (the ingest benchmark drives randomly whatever the run's is).
    pub fn open(
        spec: &RunSpec,
        node: &Node<Ipc>,
        id: u16,
        incarnation: u16,
        method: Method,
        episode_base: u64,
    ) -> Result<Self, ActorError> {
        let (names, sizing) = (&spec.names, &spec.sizing);
        let strategies = method.strategies();
        let novelty = strategies.abort == AbortRule::Novelty;
        let informative = strategies.next == NextInitialState::Informative;
        // Reset states go to the curriculum daemon for e_i and, for every method that aborts
        // on novelty, for the calibration scale it sends back with each set.
        let daemon = informative || novelty;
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
        let rnd = novelty
            .then(|| build_rnd(&spec.training, spec.seed()))
            .transpose()?;
        Ok(RemoteBrain {
            id,
            incarnation,
            strategies,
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
            have_policy: false,
            have_predictor: !novelty,
            set: Vec::new(),
            have_set: !informative,
            uniform_mix: spec.training.curriculum.uniform_mix,
            rng: SplitMix64::new(spec.actor_seed(id, incarnation) ^ 0x5eed),
            lossless: spec.lossless(),
            window: u64::from(spec.manifest.config.window_batches.max(1)),
            learner_incarnation: 0,
            credit_base: 0,
            unacked_at_restart: 0,
            have_status: false,
            episode_base,
            step_quota: spec.step_quota(id),
            forward_steps: 0,
            bev_always: spec.ingest_only(),
            credit_wait: Duration::ZERO,
            start_ns: 0,
        })
    }

    /// Waits (event-driven) until the learner's status and weights — and the daemon's set
    /// and the predictor weights where the method uses them — have arrived.
    pub fn wait_ready(&mut self, timeout: Duration) -> Result<(), ActorError> {
        let t0 = Instant::now();
        loop {
            self.sync()?;
            if self.have_policy && self.have_predictor && self.have_set && self.have_status {
                return Ok(());
            }
            if signals::stop_requested() {
                return Err(ActorError::Stopped);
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
                return Err(ActorError::Timeout(format!(
                    "actor {} waited {:.0} s for {}",
                    self.id,
                    timeout.as_secs_f64(),
                    missing.join(", ")
                )));
            }
            self.status.wait(Duration::from_millis(50))?;
        }
    }

    /// Takes whatever is newest: weights, predictor weights, initial-state set, status.
    fn sync(&mut self) -> Result<(), ActorError> {
        let mut failure = None;
        let policy = &mut self.policy;
        if let Some(v) = self.weights.take_latest(|_, bytes| {
            if let Err(e) = policy.load_blob(bytes) {
                failure = Some(ActorError::Blob(e.to_string()));
            }
        })? {
            self.policy_version = v;
            self.have_policy = failure.is_none();
        }
        if let (Some(sub), Some(rnd)) = (&self.predictor_weights, self.rnd.as_mut())
            && sub
                .take_latest(|_, bytes| {
                    if let Err(e) = rnd.import(bytes) {
                        failure = Some(ActorError::Blob(e.to_string()));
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
                self.unacked_at_restart += next.saturating_sub(self.credit_base);
            }
            self.learner_incarnation = st.incarnation;
            self.credit_base = next;
            self.have_status = true;
        }
        if let Some(acked) = st.acked_for(self.id, self.incarnation) {
            self.credit_base = self.credit_base.max(acked);
        }
    }

    fn has_credit(&self) -> bool {
        !self.lossless || self.forward.next_seq() < self.credit_base + self.window
    }

    fn loan_forward(&mut self) -> Result<(), ActorError> {
        if self.forward_batch.is_some() {
            return Ok(());
        }
        if !self.has_credit() {
            let t0 = Instant::now();
            while !self.has_credit() {
                if signals::stop_requested() {
                    return Err(ActorError::Stopped);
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
            self.forward.send(b)?;
            self.sync()?;
        }
        Ok(())
    }

    fn forward_record(&mut self) -> Result<&mut proto::Transition, ActorError> {
        self.loan_forward()?;
        self.forward_batch
            .as_mut()
            .map(OpenBatch::current)
            .ok_or_else(|| invariant("no forward batch"))
    }

    fn reset_record(&mut self) -> Result<&mut proto::Transition, ActorError> {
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

    /// Sends the partly filled batches (at the end of the process).
    pub fn flush(&mut self) -> Result<(), ActorError> {
        if let Some(b) = self.forward_batch.take() {
            self.forward.send(b)?;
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
            unacked_at_learner_restart: self.unacked_at_restart,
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
        let a = self.policy.sample(obs, u)?;
        Action::from_index(a)
            .ok_or_else(|| ActorError::Config(format!("policy returned action {a}")))
    }

    fn wants_forward_bev(&self) -> bool {
        self.bev_always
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
        rec.flags = TransitionFlags::new(Phase::Forward, bits);
        self.forward_steps += 1;
        self.commit_forward()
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
            p.send(b)?;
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
pub fn run_actor(spec: &RunSpec, id: u16, incarnation: u16) -> Result<ActorReport, ActorError> {
    signals::install();
    if id >= spec.actors() {
        return Err(ActorError::Config(format!(
            "actor id {id} out of range (run has {} actors)",
            spec.actors()
        )));
    }
    let path = log_path(&spec.dir, id);
    let mut done = repair_and_read(&path)?.len() as u64;
    let quota = spec.episode_quota(id);
    let node = spec.node(&format!("actor-{id}-{incarnation}"))?;
    let method = if spec.ingest_only() {
        Method::Random
    } else {
        spec.method
    };
    let mut brain = RemoteBrain::open(spec, &node, id, incarnation, method, done)?;
    let timeout = Duration::from_secs_f64(spec.training.runtime.startup_timeout_s.max(1.0));
    let mut report = match brain.wait_ready(timeout) {
        Ok(()) => {
            let mut log = EpisodeLog::open(&path)?;
            run_episodes(
                spec,
                method,
                id,
                incarnation,
                quota,
                &mut done,
                &mut brain,
                &mut log,
            )?
        }
        Err(ActorError::Stopped) => ActorReport::default(),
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
    std::fs::create_dir_all(&dir).map_err(|e| ActorError::Io(format!("{}: {e}", dir.display())))?;
    let file = dir.join(format!("actor-{id}-{incarnation}.json"));
    let text = serde_json::to_string(&report).map_err(|e| ActorError::Io(e.to_string()))?;
    std::fs::write(&file, text + "\n")
        .map_err(|e| ActorError::Io(format!("{}: {e}", file.display())))?;
    Ok(report)
}

#[allow(clippy::too_many_arguments)]
fn run_episodes(
    spec: &RunSpec,
    method: Method,
    id: u16,
    incarnation: u16,
    quota: u64,
    done: &mut u64,
    brain: &mut RemoteBrain,
    log: &mut EpisodeLog,
) -> Result<ActorReport, ActorError> {
    let mut report = ActorReport::default();
    if quota > 0 && *done >= quota {
        return Ok(report);
    }
    let seed = spec.actor_seed(id, incarnation);
    let mut runner =
        match EpisodeRunner::new(spec.task, spec.training.env.clone(), method, seed, brain) {
            Ok(r) => r,
            Err(ActorError::Stopped) => return Ok(report),
            Err(e) => return Err(e),
        };
    while quota == 0 || *done < quota {
        match runner.run_episode(brain) {
            Ok(o) => {
                log.append(&record_of(
                    id,
                    incarnation,
                    *done,
                    &o,
                    brain.policy_version(),
                ))?;
                *done += 1;
                report.episodes += 1;
            }
            Err(ActorError::Stopped) => break,
            Err(e) => return Err(e),
        }
    }
    report.forward_steps = runner.counters().forward_steps;
    report.reset_steps = runner.counters().reset_steps;
    Ok(report)
}
