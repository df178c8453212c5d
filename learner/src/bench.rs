//! The measurements behind `learner-bench`: SAC updates per second at one and two threads
//! (sampling from a full replay buffer included), RND predictor updates through the learner's
//! hook (targets cached, and while the input normaliser still moves) and batch-1 policy
//! inference latency, each the median over repetitions, for the shapes of each profile
//! training runs under ([`SHAPES`](crate::bench::SHAPES)).

use std::time::Instant;

use serde::Serialize;

use crate::Rng;
use crate::config::{NetConfig, ReplayConfig, SacConfig, TrainerConfig};
use crate::error::{Error, TrainError};
use crate::policy::InferencePolicy;
use crate::predictor::ForwardStateTrainer;
use crate::replay::Transition;
use crate::rnd::RndPredictor;
use crate::trainer::Trainer;
use av_cli::stats::median;

/// The learner's shapes under one training profile.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct SacShapes {
    /// The profile (`table1` or `cpu`, as [`novelty::bench::SHAPES`]).
    pub profile: &'static str,
    /// `learner.sac.net.hidden`.
    pub hidden: usize,
    /// `learner.sac.batch-size`.
    pub batch: usize,
    /// `learner.sac.threads`, the count training uses (0: every core); the benchmark measures
    /// one and two threads either way.
    pub threads: usize,
    /// The RND predictor's shapes under the same profile.
    pub rnd: novelty::bench::RndShapes,
}

/// Table I's shapes (the defaults) and the cpu profile's; a test in `actor` reads both
/// profiles and checks these against them.
pub const SHAPES: [SacShapes; 2] = [
    SacShapes {
        profile: "table1",
        hidden: 512,
        batch: 256,
        threads: 0,
        rnd: novelty::bench::SHAPES[0],
    },
    SacShapes {
        profile: "cpu",
        hidden: 128,
        batch: 64,
        threads: 1,
        rnd: novelty::bench::SHAPES[1],
    },
];

/// What to measure.
#[derive(Clone, Debug)]
pub struct BenchOptions {
    /// Policy observation length.
    pub obs: usize,
    /// Network width, batches and threads.
    pub shapes: SacShapes,
    /// Repetitions (the median is reported).
    pub reps: usize,
    /// SAC updates per repetition.
    pub updates_per_rep: usize,
    /// Policy calls per repetition.
    pub infer_calls: usize,
    /// BEV channels of the RND predictor measurement (the simulator's masks have 4).
    pub bev_channels: usize,
}

impl Default for BenchOptions {
    fn default() -> Self {
        Self {
            obs: 128,
            shapes: SHAPES[0],
            reps: 7,
            updates_per_rep: 10,
            infer_calls: 2000,
            bev_channels: 4,
        }
    }
}

/// One profile's results (`--json` prints one per profile, keyed by its name).
#[derive(Clone, Debug, Serialize)]
pub struct BenchReport {
    /// The shapes measured.
    pub shapes: SacShapes,
    /// SAC updates per second, one thread.
    pub sac_updates_per_s_t1: f64,
    /// SAC updates per second, two threads.
    pub sac_updates_per_s_t2: f64,
    /// RND predictor updates per second (the profile's batch and threads, `f(s)` cached
    /// when a state enters the forward-state buffer), through [`RndPredictor`].
    pub rnd_updates_per_s: f64,
    /// The same while the input normaliser still moves (a forward state arrives before
    /// every update, as before `normaliser-freeze-after`, so every cached `f(s)` is stale).
    pub rnd_updates_per_s_moving_normaliser: f64,
    /// BEV channels of that measurement.
    pub rnd_bev_channels: usize,
    /// Policy inference latency at batch 1, microseconds.
    pub policy_infer_us_b1: f64,
}

fn filled_trainer(o: &BenchOptions, threads: usize) -> Result<Trainer, Error> {
    let cfg = TrainerConfig {
        sac: SacConfig {
            net: NetConfig {
                obs_dim: o.obs,
                hidden: o.shapes.hidden,
            },
            batch_size: o.shapes.batch,
            threads,
            ..SacConfig::default()
        },
        replay: ReplayConfig {
            capacity: 50_000,
            bev_len: 0,
        },
        ..TrainerConfig::default()
    };
    let mut t = Trainer::new(cfg)?;
    let mut rng = Rng::new(42);
    let mut obs = vec![0.0f32; o.obs];
    let mut next = vec![0.0f32; o.obs];
    for _ in 0..t.replay().capacity() {
        obs.iter_mut().for_each(|x| *x = rng.uniform(-1.0, 1.0));
        next.iter_mut().for_each(|x| *x = rng.uniform(-1.0, 1.0));
        let action = rng.below(3) as usize;
        let done = rng.below(100) == 0;
        t.insert(&Transition {
            obs: &obs,
            bev: &[],
            action,
            reward: rng.uniform(-1.0, 1.0),
            next_obs: &next,
            done,
            truncated: false,
        })?;
    }
    Ok(t)
}

/// Median SAC updates per second with `threads` worker threads.
pub fn sac_updates_per_s(o: &BenchOptions, threads: usize) -> Result<f64, Error> {
    let mut t = filled_trainer(o, threads)?;
    for _ in 0..3 {
        t.train_step()?;
    }
    let mut rates = Vec::with_capacity(o.reps);
    for _ in 0..o.reps {
        let start = Instant::now();
        for _ in 0..o.updates_per_rep {
            t.train_step()?;
        }
        rates.push(o.updates_per_rep as f64 / start.elapsed().as_secs_f64());
    }
    Ok(median(&mut rates))
}

/// Median batch-1 policy latency in microseconds.
pub fn policy_infer_us(o: &BenchOptions) -> Result<f64, Error> {
    let t = filled_trainer(&BenchOptions { ..o.clone() }, 1)?;
    let mut blob = Vec::new();
    t.export_policy(1, &mut blob);
    let mut p = InferencePolicy::from_blob(o.obs, o.shapes.hidden, &blob)?;
    let mut rng = Rng::new(5);
    let inputs: Vec<Vec<f32>> = (0..64)
        .map(|_| (0..o.obs).map(|_| rng.uniform(-1.0, 1.0)).collect())
        .collect();
    let mut sink = 0.0f32;
    for x in inputs.iter().cycle().take(200) {
        sink += p.probs(x)?[0];
    }
    let mut us = Vec::with_capacity(o.reps);
    for _ in 0..o.reps {
        let start = Instant::now();
        for x in inputs.iter().cycle().take(o.infer_calls) {
            sink += p.probs(x)?[0];
        }
        us.push(start.elapsed().as_secs_f64() * 1e6 / o.infer_calls as f64);
    }
    std::hint::black_box(sink);
    Ok(median(&mut us))
}

/// Median RND predictor updates per second through the learner's hook: with the targets
/// cached, and with a new forward state before every update (the normaliser still moving).
pub fn rnd_updates_per_s(o: &BenchOptions) -> Result<(f64, f64), Error> {
    let rnd = novelty::RndConfig {
        threads: o.shapes.rnd.threads,
        ..novelty::RndConfig::default()
    };
    let train = novelty::TrainConfig {
        batch_size: o.shapes.rnd.batch,
        forward_buffer_capacity: 1024,
        ..novelty::TrainConfig::default()
    };
    let cfg_err = |e: novelty::Error| Error::Config(format!("RND predictor: {e}"));
    let mut p = RndPredictor::new(rnd, train, o.bev_channels, 7).map_err(cfg_err)?;
    let mut rng = novelty::SplitMix64::new(11);
    let states = novelty::bench::synthetic_states(p.bev_len(), o.bev_channels, 1024, &mut rng);
    p.observe_batch(&states).map_err(cfg_err)?;
    let step = |p: &mut RndPredictor| p.step().map_err(|e| Error::Train(TrainError::Predictor(e)));
    step(&mut p)?;
    let per_rep = 4;
    let mut rates = Vec::with_capacity(o.reps);
    for _ in 0..o.reps {
        let start = Instant::now();
        for _ in 0..per_rep {
            step(&mut p)?;
        }
        rates.push(per_rep as f64 / start.elapsed().as_secs_f64());
    }
    let cached = median(&mut rates);
    rates.clear();
    let len = p.bev_len();
    for r in 0..o.reps {
        let mut elapsed = 0.0;
        for i in 0..per_rep {
            let s = &states[((r * per_rep + i) % 1024) * len..][..len];
            p.observe_batch(s).map_err(cfg_err)?;
            let start = Instant::now();
            step(&mut p)?;
            elapsed += start.elapsed().as_secs_f64();
        }
        rates.push(per_rep as f64 / elapsed);
    }
    Ok((cached, median(&mut rates)))
}

/// Runs every measurement at `o`'s shapes.
pub fn run(o: &BenchOptions) -> Result<BenchReport, Error> {
    let (rnd_cached, rnd_moving) = rnd_updates_per_s(o)?;
    Ok(BenchReport {
        shapes: o.shapes,
        sac_updates_per_s_t1: sac_updates_per_s(o, 1)?,
        sac_updates_per_s_t2: sac_updates_per_s(o, 2)?,
        rnd_updates_per_s: rnd_cached,
        rnd_updates_per_s_moving_normaliser: rnd_moving,
        rnd_bev_channels: o.bev_channels,
        policy_infer_us_b1: policy_infer_us(o)?,
    })
}
