//! The learner process: forward transitions from every actor into replay, SAC and RND
//! predictor updates at the configured ratio, weights out every `sync-every` updates,
//! checkpoints, a status with per-actor credit, and `DIR/learner-metrics.jsonl` (updates,
//! received, replay size and the last SAC step's losses, entropy, α and mean Q).
//!
//! Rate limiting (Reverb-style samples-per-insert): after each received batch the learner
//! runs the gradient steps those inserts are owed (`updates-per-insert`) and only then
//! acknowledges the batch. Actors in lossless mode send at most `window` unacknowledged
//! batches, so they are throttled to the learner's pace; when actors are slower, the
//! learner idles on its wake-up event. Neither side drifts silently.

use std::io::Write;
use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use learner::{Trainer, Transition as LearnerTransition, WeightsMark, latest_checkpoint};
use proto::LearnerMetricsLine;
pub use proto::LearnerReport;
use proto::{LearnerStatus, MAX_ACTORS, Phase};

use actor::local::{build_predictor, build_trainer, trainer_config};
use actor::priming::Unit;
use transport::{
    LearnerStatusPublisher, Stream, TransitionSubscriber, Weights, WeightsPublisher, monotonic_ns,
};

use crate::error::RuntimeError;
use crate::signals;
use crate::spec::RunSpec;

type Ipc = ipc::Service;

/// Runs the learner until SIGTERM/SIGINT; `resume` continues from the newest checkpoint in
/// `DIR/checkpoints` when there is one.
pub fn run_learner(spec: &RunSpec, resume: bool) -> Result<LearnerReport, RuntimeError> {
    signals::install();
    let t0 = Instant::now();
    let node = spec.node("learner")?;
    let (names, sizing) = (&spec.names, &spec.sizing);
    let novelty = spec.strategies.trains_predictor();
    let mut sub = TransitionSubscriber::open_stream(&node, names, sizing, Stream::Forward)?;
    let status_pub = LearnerStatusPublisher::open(&node, names, sizing)?;
    let weights_pub = WeightsPublisher::open(&node, names, sizing, Weights::Policy)?;
    let predictor_pub = novelty
        .then(|| WeightsPublisher::open(&node, names, sizing, Weights::Predictor))
        .transpose()?;
    let ckpt_dir = spec.checkpoint_dir();
    let mut report = LearnerReport {
        incarnation: monotonic_ns() | 1,
        ..LearnerReport::default()
    };
    // The ingest benchmark only receives and counts: no learner, no weights (its actors
    // drive randomly and wait for none).
    let stop = signals::stop_requested;
    let built = if spec.ingest_only() {
        Ok(None)
    } else if resume && latest_checkpoint(&ckpt_dir).is_ok() {
        report.resumed = true;
        resume_trainer(spec, &ckpt_dir, novelty, &mut report).map(Some)
    } else {
        if resume {
            eprintln!(
                "learner: no complete checkpoint in {}; training from scratch",
                ckpt_dir.display()
            );
        }
        build_trainer(
            spec.task,
            spec.strategies,
            &spec.training,
            spec.seed(),
            &stop,
        )
        .map(Some)
        .map_err(RuntimeError::from)
    };
    // Asked to stop while measuring the novelty unit: nothing trained, nothing to save.
    if matches!(built, Err(RuntimeError::Stopped)) {
        report.wall_s = t0.elapsed().as_secs_f64();
        proto::json_file::write(&spec.dir.join("learner.json"), &report)?;
        return Ok(report);
    }
    let mut trainer = built?;
    let mut status = LearnerStatus {
        incarnation: report.incarnation,
        ..LearnerStatus::default()
    };
    let mut blob = Vec::new();
    let publish_weights = |t: &Trainer, blob: &mut Vec<u8>| -> Result<WeightsMark, RuntimeError> {
        let v = t.agent().updates();
        blob.clear();
        t.export_policy(v, blob);
        weights_pub.publish(v, 0, blob)?;
        if let Some(p) = &predictor_pub {
            blob.clear();
            if t.export_predictor(blob) {
                p.publish(v, 0, blob)?;
            }
        }
        Ok(t.weights_mark())
    };
    let mut published_at = WeightsMark::default();
    if let Some(t) = &trainer {
        published_at = publish_weights(t, &mut blob)?;
        status.policy_version = published_at.sac;
        status.updates = t.agent().updates();
    }
    status.stamp_ns = monotonic_ns();
    status_pub.publish(&status)?;
    let sync_every = spec.training.sync_every.max(1);
    // As configured (validated finite and positive), checked after every drain pass (at
    // least once per tick). (A silent floor of 1 s here once made the disk test's
    // 0.2 s interval a 1 s one, and a run shorter than that met the full disk only at its
    // final checkpoint.)
    let ckpt_every = Duration::from_secs_f64(spec.training.runtime.checkpoint_every_s);
    let tick = Duration::from_millis(100);
    let (mut last_ckpt, mut last_tick) = (Instant::now(), Instant::now());
    let metrics_every = Duration::from_secs_f64(spec.training.runtime.progress_every_s.max(0.1));
    let mut last_metrics = Instant::now();
    let mpath = spec.dir.join("learner-metrics.jsonl");
    let mut metrics = crate::episode_log::open_append(&mpath)?;
    let with_bev = novelty;
    // The drain below was left with batches still queued: do not wait before the next.
    let mut backlog = false;
    loop {
        // After a stop request, one last pass drains what is queued (the actors were
        // stopped first), so every transition sent is received and acknowledged.
        let stopping = signals::stop_requested();
        if !stopping && !backlog {
            sub.wait(tick)?;
        }
        backlog = false;
        loop {
            let mut failure = None;
            let mut acked = None;
            let got = sub.receive_one(|h, recs| {
                if let Some(t) = trainer.as_mut() {
                    for r in recs {
                        if r.flags.abort() {
                            // The state a novelty abort stopped at: RND only.
                            let res = t
                                .observe_state(&r.bev)
                                .and_then(|()| t.train_pending().map(|_| ()));
                            if let Err(e) = res {
                                failure = Some(e);
                                return;
                            }
                            continue;
                        }
                        let step = LearnerTransition {
                            obs: &r.obs,
                            bev: if with_bev { &r.bev } else { &[] },
                            action: usize::from(r.action),
                            reward: r.reward,
                            next_obs: &r.next_obs,
                            done: r.flags.done(),
                            truncated: r.flags.truncated(),
                        };
                        // The rule-based drive on to the goal (`learn-from-reset-drive`):
                        // SAC's replay only, never a state for the RND predictor.
                        let res = if r.flags.phase() == Some(Phase::ResetToGoal) {
                            t.insert_replay_only(&LearnerTransition { bev: &[], ..step })
                        } else {
                            t.insert(&step)
                        }
                        .and_then(|()| t.train_pending().map(|_| ()));
                        if let Err(e) = res {
                            failure = Some(e);
                            return;
                        }
                    }
                }
                acked = Some((h.actor_id, h.incarnation, h.seq + 1));
            })?;
            if let Some(e) = failure {
                return Err(e.into());
            }
            if !got {
                break;
            }
            if let Some((id, inc, next)) = acked
                && usize::from(id) < MAX_ACTORS
            {
                status.acked[usize::from(id)] = next;
                status.acked_incarnation[usize::from(id)] = inc;
            }
            if let Some(t) = &trainer
                && t.weights_due(&published_at, sync_every)
            {
                published_at = publish_weights(t, &mut blob)?;
                status.policy_version = published_at.sac;
            }
            fill_status(&mut status, &sub, trainer.as_ref());
            status_pub.publish(&status)?;
            // Under sustained load the queue never runs dry: leave the drain on every tick
            // so refreshes, metrics and checkpoints still happen (not while stopping, when
            // the drain must finish).
            if !stopping && last_tick.elapsed() >= tick {
                backlog = true;
                break;
            }
        }
        if last_tick.elapsed() >= tick {
            last_tick = Instant::now();
            // Late joiners (a restarted actor) get the newest values.
            weights_pub.refresh()?;
            if let Some(p) = &predictor_pub {
                p.refresh()?;
            }
            fill_status(&mut status, &sub, trainer.as_ref());
            status_pub.publish(&status)?;
        }
        if last_metrics.elapsed() >= metrics_every {
            last_metrics = Instant::now();
            let last = trainer.as_ref().and_then(|t| t.last_stats());
            let line = LearnerMetricsLine {
                t_s: t0.elapsed().as_secs_f64(),
                updates: status.updates,
                predictor_updates: status.predictor_updates,
                received: status.received,
                lost_batches: status.lost,
                replay_len: status.replay_len,
                policy_version: status.policy_version,
                q1_loss: last.map(|u| u.q1_loss),
                actor_loss: last.map(|u| u.actor_loss),
                entropy: last.map(|u| u.entropy),
                alpha: last.map(|u| u.alpha),
                mean_q: last.map(|u| u.mean_q),
            };
            let text = proto::json_file::line(&mpath, &line)?;
            writeln!(metrics, "{text}").map_err(RuntimeError::io("write", &mpath))?;
        }
        if let Some(t) = &trainer
            && last_ckpt.elapsed() >= ckpt_every
        {
            // A periodic checkpoint that fails (a full disk) is said and retried at the next
            // interval: the learner keeps training rather than restart and lose its replay;
            // the last good checkpoint stays, and the final one decides how the run ends.
            match t.save_checkpoint(&ckpt_dir) {
                Ok(_) => report.checkpoints += 1,
                Err(e) => {
                    eprintln!("learner: checkpoint failed, retrying in {ckpt_every:?}: {e}");
                    report.checkpoint_failures += 1;
                }
            }
            last_ckpt = Instant::now();
        }
        if stopping {
            break;
        }
    }
    if let Some(t) = &trainer {
        if t.halted().is_none() {
            t.save_checkpoint(&ckpt_dir)?;
            report.checkpoints += 1;
        }
        blob.clear();
        t.export_policy(t.agent().updates(), &mut blob);
        proto::json_file::write_bytes(&spec.policy_path(), &blob)?;
        report.updates = t.agent().updates();
        report.predictor_updates = t.predictor_updates();
    }
    let stats = sub.stats();
    report.received = stats.records;
    report.lost_batches = stats.lost_batches;
    report.sources = sub.sources().copied().collect();
    report.sources.sort_by_key(|s| (s.actor_id, s.incarnation));
    report.wall_s = t0.elapsed().as_secs_f64();
    proto::json_file::write(&spec.dir.join("learner.json"), &report)?;
    Ok(report)
}

/// The learner of a resumed run: built from the run's own configuration (so a checkpoint of
/// another network shape is refused, naming both), with the newest intact checkpoint loaded;
/// newer ones that failed their checks are skipped, said on stderr and in the report.
fn resume_trainer(
    spec: &RunSpec,
    ckpt_dir: &std::path::Path,
    novelty: bool,
    report: &mut LearnerReport,
) -> Result<Trainer, RuntimeError> {
    let mut t = Trainer::new(trainer_config(&spec.training, spec.seed()))?;
    if novelty {
        let (p, _) = build_predictor(spec.task, &spec.training, spec.seed(), Unit::Restored)?;
        t = t.with_predictor(Box::new(p))?;
    }
    let r = t.load_latest(ckpt_dir)?;
    for (dir, why) in &r.skipped {
        eprintln!(
            "learner: skipped checkpoint {} ({why}); resuming from {}",
            dir.display(),
            r.dir.display()
        );
        report
            .checkpoints_skipped
            .push(format!("{}: {why}", dir.display()));
    }
    report.resumed_from = r.dir.display().to_string();
    report.replay_restored = t.replay().len() as u64;
    if report.replay_restored == 0 && !t.config().checkpoint_replay {
        eprintln!("learner: resumed with an empty replay (learner.checkpoint-replay is off)");
    }
    Ok(t)
}

fn fill_status(s: &mut LearnerStatus, sub: &TransitionSubscriber<Ipc>, t: Option<&Trainer>) {
    let st = sub.stats();
    s.received = st.records;
    s.lost = st.lost_batches;
    if let Some(t) = t {
        s.updates = t.agent().updates();
        s.predictor_updates = t.predictor_updates();
        s.replay_len = t.replay().len() as u64;
    }
    s.stamp_ns = monotonic_ns();
}
