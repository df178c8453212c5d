//! Guards the "no allocation per update" property of the hot path: a counting global
//! allocator ([`kernels::CountingAlloc`]) that only counts on the thread that asked for it.

use kernels::CountingAlloc;
use learner::{Trainer, TrainerConfig, Transition};

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

fn count_allocs(f: impl FnOnce()) -> u64 {
    CountingAlloc::count_on_this_thread(f)
}

/// Guards against a regression that allocates per insert, sample, export or import, or that
/// makes the update allocate more over time. The update itself allocates nothing in this
/// crate; gemm 0.19 allocates its packing buffer inside each call (one per call, two for the
/// 3-column products), which is what the bounded, constant per-update count below is.
#[test]
fn hot_paths_do_not_allocate() -> Result<(), learner::Error> {
    let mut cfg = TrainerConfig::default();
    cfg.sac.net.obs_dim = 32;
    cfg.sac.net.hidden = 64;
    cfg.sac.batch_size = 64;
    cfg.sac.threads = 1;
    cfg.replay.capacity = 1000;
    cfg.replay.bev_len = 16;
    cfg.warmup = 64;
    cfg.updates_per_insert = 0.0;
    let mut t = Trainer::new(cfg)?;
    let obs = [0.25f32; 32];
    let bev = [7u8; 16];
    let tr = Transition {
        obs: &obs,
        bev: &bev,
        action: 1,
        reward: 0.5,
        next_obs: &obs,
        done: false,
        truncated: true,
    };
    for _ in 0..100 {
        t.insert(&tr)?;
    }
    t.train_step()?;
    let mut replay = learner::ReplayBuffer::new(
        &learner::ReplayConfig {
            capacity: 100,
            bev_len: 16,
        },
        32,
    );
    let mut batch = learner::Batch::new(64, 32, 16);
    let mut rng = learner::Rng::new(1);
    let mut blob = Vec::new();
    t.export_policy(1, &mut blob);
    let mut policy = learner::InferencePolicy::from_blob(32, 64, &blob)?;

    let mut res: Result<(), learner::Error> = Ok(());
    let n = count_allocs(|| {
        res = (|| {
            for _ in 0..200 {
                t.insert(&tr)?;
                replay.insert(&tr)?;
            }
            replay.sample(&mut rng, &mut batch)?;
            t.export_policy(2, &mut blob);
            policy.load_blob(&blob)?;
            policy.probs(&obs)?;
            Ok(())
        })();
    });
    res?;
    assert_eq!(
        n, 0,
        "allocations in insert / sample / export / import / inference"
    );

    let mut res: Result<(), learner::Error> = Ok(());
    let one = count_allocs(|| res = t.train_step().map(|_| ()));
    res?;
    let mut res: Result<(), learner::Error> = Ok(());
    let twenty = count_allocs(|| {
        res = (|| {
            for _ in 0..20 {
                t.train_step()?;
            }
            Ok(())
        })();
    });
    res?;
    eprintln!("allocations per update (all inside gemm): {one}");
    assert_eq!(twenty, 20 * one, "per-update allocations must not vary");
    assert!(
        one <= 2 * 27,
        "more allocations than gemm calls can explain: {one}"
    );
    Ok(())
}
