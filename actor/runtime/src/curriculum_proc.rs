//! The curriculum daemon: states the rule-based agent passed after an abort go into the
//! reset buffer of their episode's initial state (with the RND target features cached);
//! with the latest predictor weights it re-scores every `e_i` and publishes the informative
//! set `I = {i : λ1 ≤ e_i ≤ λ2}` as a latest value. Every published set is also a line of
//! `DIR/curriculum.jsonl` (time, version, members, `e_i`).

use std::io::Write;
use std::time::{Duration, Instant};

use novelty::{InitialStateSet as Members, ResetBuffers, Rng64, SplitMix64};
use proto::CurriculumLine;
pub use proto::CurriculumReport;
use sim::math::mix_seed;

use actor::local::build_rnd;
use transport::{InitialStatesPublisher, Stream, TransitionSubscriber, Weights, WeightsSubscriber};

use crate::error::RuntimeError;
use crate::signals;
use crate::spec::RunSpec;

/// Runs the daemon until SIGTERM/SIGINT.
pub fn run_curriculum(spec: &RunSpec) -> Result<CurriculumReport, RuntimeError> {
    signals::install();
    let t0 = Instant::now();
    let node = spec.node("curriculum")?;
    let (names, sizing) = (&spec.names, &spec.sizing);
    let mut sub = TransitionSubscriber::open_stream(&node, names, sizing, Stream::ResetStates)?;
    let weights = WeightsSubscriber::open(&node, names, sizing, Weights::Predictor)?;
    let publ = InitialStatesPublisher::open(&node, names, sizing)?;
    let cfg = &spec.training;
    let mut rnd = build_rnd(cfg, spec.seed())?;
    let n = spec.initial_states;
    let mut resets = ResetBuffers::new(&rnd, n, cfg.curriculum.reset_buffer_capacity)?;
    let sampler = novelty::sampler(&cfg.curriculum)?;
    let mut members = Members::new();
    let mut draws = SplitMix64::new(mix_seed(&[spec.seed(), 0xe5]));
    let mut report = CurriculumReport::default();
    let path = spec.dir.join("curriculum.jsonl");
    let mut lines = crate::episode_log::open_append(&path)?;
    let mut predictor_version = 0;
    let mut dirty = true;
    let mut last_publish: Option<Instant> = None;
    let min_gap = Duration::from_millis(500);
    let tick = Duration::from_millis(100);
    while !signals::stop_requested() {
        let mut failure = None;
        sub.drain(|_, recs| {
            for r in recs {
                if failure.is_none()
                    && let Err(e) = resets.push(&rnd, usize::from(r.initial_state), &r.bev)
                {
                    failure = Some(e);
                }
            }
        })?;
        if let Some(e) = failure {
            return Err(e.into());
        }
        let received = sub.stats().records;
        if received != report.states {
            report.states = received;
            dirty = true;
        }
        let mut import_failure = None;
        if let Some(v) = weights.take_latest(|_, bytes| {
            if let Err(e) = rnd.import(bytes) {
                import_failure = Some(e);
            }
        })? {
            if let Some(e) = import_failure {
                return Err(e.into());
            }
            predictor_version = v;
            report.predictor_versions += 1;
            dirty = true;
        }
        if dirty && last_publish.is_none_or(|t| t.elapsed() >= min_gap) {
            resets.refresh_sampled(&rnd, cfg.curriculum.e_samples, &mut || draws.next_u64())?;
            let e = resets.informativeness();
            sampler.select(e, &mut members)?;
            report.sets += 1;
            let ids: Vec<u16> = members.members().iter().map(|&i| i as u16).collect();
            let set = proto::InitialStateSet::new(report.sets, &ids)?
                .with_scale(resets.anchor().unwrap_or(0.0));
            publ.publish(&set)?;
            let line = CurriculumLine {
                t_s: t0.elapsed().as_secs_f64(),
                version: report.sets,
                predictor_version,
                states: report.states,
                members: members.members().to_vec(),
                e: e.iter().map(|x| x.map(|n| n.calibrated)).collect(),
                scale: resets.anchor(),
            };
            let text = proto::json_file::line(&path, &line)?;
            writeln!(lines, "{text}").map_err(RuntimeError::io("write", &path))?;
            last_publish = Some(Instant::now());
            dirty = false;
        } else {
            publ.refresh()?;
        }
        sub.wait(tick)?;
    }
    report.lost_batches = sub.stats().lost_batches;
    report.last_set = members.members().to_vec();
    proto::json_file::write(&spec.dir.join("curriculum.json"), &report)?;
    Ok(report)
}
