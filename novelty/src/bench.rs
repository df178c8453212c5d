//! Throughput benchmark: predictor updates per second (targets cached, and while the input
//! normaliser still moves), novelty inference of one state, and per-state inference cost at
//! batch 256. Medians over repetitions, for the shapes of each profile training runs under
//! ([`SHAPES`](crate::bench::SHAPES): Table I's and the cpu profile's).

use std::time::Instant;

use serde::Serialize;

use crate::calibration::Novelty;
use crate::config::{RndConfig, TrainConfig};
use crate::error::Result;
use crate::forward_buffer::ForwardBuffer;
use crate::rnd::Rnd;
use crate::trainer::Trainer;
use av_cli::stats::median;
use kernels::rng::{Rng64, SplitMix64};

/// The RND shapes of one training profile.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct RndShapes {
    /// The profile (`table1`: `deploy/profile-paper.toml`; `cpu`: `deploy/profile-cpu.toml`).
    pub profile: &'static str,
    /// `rnd-train.batch-size`.
    pub batch: usize,
    /// `rnd.threads`.
    pub threads: usize,
}

/// The shapes the benchmarks measure: Table I's (the defaults) and the cpu profile's (every
/// committed result was trained under it). A test in `actor` reads both profiles and checks
/// these against them.
pub const SHAPES: [RndShapes; 2] = [
    RndShapes {
        profile: "table1",
        batch: 256,
        threads: 2,
    },
    RndShapes {
        profile: "cpu",
        batch: 64,
        threads: 1,
    },
];

/// What to measure.
#[derive(Clone, Debug)]
pub struct BenchOptions {
    /// Predictor batch and threads for training and batched inference.
    pub shapes: RndShapes,
    /// timed predictor updates
    pub updates: usize,
    /// timed single-state inferences
    pub infer_reps: usize,
    /// timed batch-256 inferences
    pub batch_reps: usize,
    /// channel counts to measure (the first one fills the unprefixed keys)
    pub channels: Vec<usize>,
    /// states per inference chunk (see `RndConfig::infer_chunk`)
    pub infer_chunk: usize,
}

impl Default for BenchOptions {
    fn default() -> Self {
        Self {
            shapes: SHAPES[0],
            updates: 15,
            infer_reps: 300,
            batch_reps: 15,
            channels: vec![1, 4],
            infer_chunk: RndConfig::default().infer_chunk,
        }
    }
}

/// Results for one channel count.
#[derive(Clone, Debug, Serialize)]
pub struct BenchResult {
    /// BEV channels
    pub channels: usize,
    /// predictor updates per second, the profile's batch, `f(s)` cached
    pub predictor_updates_per_s: f64,
    /// the same while the input normaliser still moves (a forward state arrives between
    /// updates, as before `normaliser-freeze-after`): every cached `f(s)` is stale and the
    /// batch computes the target too
    pub predictor_updates_per_s_moving_normaliser: f64,
    /// µs for target + predictor on one state (calling thread)
    pub infer_us_b1: f64,
    /// µs per state for target + predictor at batch 256 (all threads)
    pub infer_us_per_state_b256: f64,
    /// heap allocations per predictor update (all threads; `None` without [`CountingAlloc`])
    pub allocs_per_update: Option<f64>,
    /// heap allocations per single-state inference
    pub allocs_per_infer_b1: Option<f64>,
    /// share of the synthetic states' values that differ from the normaliser's base image —
    /// what conv1's cost scales with (`rnd::sparse`; simulator drives: `--example differing`)
    pub differing_share: f64,
}

pub use kernels::CountingAlloc;

fn allocations() -> Option<u64> {
    CountingAlloc::total()
}

fn per_call(before: Option<u64>, calls: usize) -> Option<f64> {
    Some((allocations()? - before?) as f64 / calls.max(1) as f64)
}

/// Measures each channel count in `opts.channels`.
pub fn run(opts: &BenchOptions) -> Result<Vec<BenchResult>> {
    opts.channels.iter().map(|&c| measure(opts, c)).collect()
}

fn measure(opts: &BenchOptions, channels: usize) -> Result<BenchResult> {
    const INFER_BATCH: usize = 256;
    let cfg = RndConfig {
        threads: opts.shapes.threads,
        infer_chunk: opts.infer_chunk,
        ..RndConfig::default()
    };
    let mut rnd = Rnd::new(cfg, channels)?;
    let train = TrainConfig {
        batch_size: opts.shapes.batch,
        forward_buffer_capacity: 1024,
        ..TrainConfig::default()
    };
    let mut trainer = Trainer::new(&rnd, train)?;
    let mut buf = ForwardBuffer::new(&rnd, 1024)?;
    let mut rng = SplitMix64::new(7);
    let states = synthetic_states(rnd.bev_len(), channels, 1024, &mut rng);
    buf.push_batch(&mut rnd, &states)?;
    let base = rnd.normaliser.base();
    let differing = states
        .chunks_exact(base.len())
        .flat_map(|s| s.iter().zip(base))
        .filter(|(x, b)| x != b)
        .count();
    let differing_share = differing as f64 / states.len() as f64;

    // warm-up, then timed updates
    for _ in 0..2 {
        trainer.step(&mut rnd, &mut buf, &mut rng)?;
    }
    let mut t = Vec::with_capacity(opts.updates.max(1));
    let before = allocations();
    for _ in 0..opts.updates.max(1) {
        let start = Instant::now();
        trainer.step(&mut rnd, &mut buf, &mut rng)?;
        t.push(start.elapsed().as_secs_f64());
    }
    let allocs_per_update = per_call(before, t.len());
    let predictor_updates_per_s = 1.0 / median(&mut t);
    t.clear();
    let len = rnd.bev_len();
    for i in 0..opts.updates.max(1) {
        buf.push(&mut rnd, &states[(i % 1024) * len..][..len])?;
        let start = Instant::now();
        trainer.step(&mut rnd, &mut buf, &mut rng)?;
        t.push(start.elapsed().as_secs_f64());
    }
    let predictor_updates_per_s_moving_normaliser = 1.0 / median(&mut t);

    let one = &states[..rnd.bev_len()];
    for _ in 0..20 {
        rnd.novelty(one)?;
    }
    let mut t = Vec::with_capacity(opts.infer_reps.max(1));
    let before = allocations();
    for i in 0..opts.infer_reps.max(1) {
        let s = &states[(i % 1024) * rnd.bev_len()..][..rnd.bev_len()];
        let start = Instant::now();
        std::hint::black_box(rnd.novelty(s)?);
        t.push(start.elapsed().as_secs_f64());
    }
    let allocs_per_infer_b1 = per_call(before, t.len());
    let infer_us_b1 = median(&mut t) * 1e6;

    let batch = &states[..INFER_BATCH * rnd.bev_len()];
    let mut out = vec![Novelty::default(); INFER_BATCH];
    rnd.novelty_batch(batch, &mut out)?;
    let mut t = Vec::with_capacity(opts.batch_reps.max(1));
    for _ in 0..opts.batch_reps.max(1) {
        let start = Instant::now();
        rnd.novelty_batch(batch, &mut out)?;
        t.push(start.elapsed().as_secs_f64());
    }
    let infer_us_per_state_b256 = median(&mut t) * 1e6 / INFER_BATCH as f64;
    Ok(BenchResult {
        channels,
        predictor_updates_per_s,
        predictor_updates_per_s_moving_normaliser,
        infer_us_b1,
        infer_us_per_state_b256,
        allocs_per_update,
        allocs_per_infer_b1,
        differing_share,
    })
}

/// BEV-like binary masks: a drivable band, a few vehicle boxes, the ego in the middle.
pub fn synthetic_states(
    bev_len: usize,
    channels: usize,
    n: usize,
    rng: &mut impl Rng64,
) -> Vec<u8> {
    let side = crate::BEV_SIZE;
    let mut out = vec![0u8; bev_len * n];
    for s in out.chunks_exact_mut(bev_len) {
        let road = 20 + rng.below(30);
        let cars: Vec<(usize, usize)> = (0..4)
            .map(|_| (rng.below(side - 6), rng.below(side - 4)))
            .collect();
        for y in 0..side {
            for x in 0..side {
                let px = &mut s[(y * side + x) * channels..][..channels];
                let on_road = x >= road && x < road + 24;
                let car = cars
                    .iter()
                    .any(|&(cy, cx)| y >= cy && y < cy + 6 && x >= cx && x < cx + 4);
                let ego = (38..46).contains(&y) && (40..44).contains(&x);
                let v = [on_road, x == road + 12, car, ego];
                for (c, p) in px.iter_mut().enumerate() {
                    let on = if channels == 1 {
                        on_road || car || ego
                    } else {
                        v[c % 4]
                    };
                    *p = if on { 255 } else { 0 };
                }
            }
        }
    }
    out
}

/// One profile's results as a JSON object: its shapes, then `c<N>` per channel count.
pub fn to_json(shapes: &RndShapes, results: &[BenchResult]) -> serde_json::Value {
    let mut map = serde_json::Map::new();
    map.insert("batch".into(), shapes.batch.into());
    map.insert("threads".into(), shapes.threads.into());
    for r in results {
        let mut m = serde_json::Map::new();
        let mut put = |k: &str, v: f64| {
            m.insert(k.into(), round(v).into());
        };
        put("predictor_updates_per_s", r.predictor_updates_per_s);
        put(
            "predictor_updates_per_s_moving_normaliser",
            r.predictor_updates_per_s_moving_normaliser,
        );
        put("infer_us_b1", r.infer_us_b1);
        put("infer_us_per_state_b256", r.infer_us_per_state_b256);
        if let (Some(u), Some(b)) = (r.allocs_per_update, r.allocs_per_infer_b1) {
            put("allocs_per_update", u);
            put("allocs_per_infer_b1", b);
        }
        m.insert(
            "differing_share".into(),
            ((r.differing_share * 1e4).round() / 1e4).into(),
        );
        map.insert(format!("c{}", r.channels), m.into());
    }
    map.into()
}

/// One profile's results as table rows under a heading naming its shapes.
pub fn to_table(shapes: &RndShapes, results: &[BenchResult]) -> String {
    let mut s = format!(
        "profile {} (batch {}, {} thread(s)); medians\nchannels  updates/s  (moving normaliser)  infer b1 (us)  infer/state b256 (us)  allocs/update  allocs/infer  differing\n",
        shapes.profile, shapes.batch, shapes.threads
    );
    let a = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.1}"));
    for r in results {
        s.push_str(&format!(
            "{:>8}  {:>9.2}  {:>19.2}  {:>13.1}  {:>21.1}  {:>13}  {:>12}  {:>9.3}\n",
            r.channels,
            r.predictor_updates_per_s,
            r.predictor_updates_per_s_moving_normaliser,
            r.infer_us_b1,
            r.infer_us_per_state_b256,
            a(r.allocs_per_update),
            a(r.allocs_per_infer_b1),
            r.differing_share
        ));
    }
    s
}

fn round(x: f64) -> f64 {
    (x * 100.0).round() / 100.0
}
