//! Training the runs of a plan: one local training run per (task, method, seed), each
//! written to its own file as soon as it finishes (runs already on disk under the same
//! profile, settings and budget are kept, so the table builds across sittings), and reading
//! back the runs a plan accepts.

use std::path::{Path, PathBuf};

use actor::{LocalConfig, LocalSummary, Method, MethodStrategies, train_local};
pub use proto::RunRecord;
use proto::Task;

use crate::error::HarnessError;

/// The paper's episode budget: 600, 500 for the roundabout.
pub fn paper_episodes(task: Task) -> u64 {
    if task == Task::Roundabout { 500 } else { 600 }
}

/// File of a run.
pub fn run_path(out: &Path, task: Task, method: Method, seed: u64) -> PathBuf {
    out.join("runs")
        .join(format!("{}-{}-{seed}.json", task.name(), method.name()))
}

/// A fingerprint of the settings a run of `method` is trained under (FNV-1a of the canonical
/// JSON of the configuration without the sections the method never reads, plus the
/// behavioural versions of the code it runs: [`sim::DYNAMICS_VERSION`],
/// [`actor::ACTOR_VERSION`], [`learner::LEARNER_VERSION`] and, for methods using RND,
/// [`novelty::NOVELTY_VERSION`]): a run is only reused by a later `reproduce` if it was
/// trained under the same settings and code behaviour, not merely under a profile of the
/// same name — and retuning, say, the RND does not throw away the baselines, which never
/// read it.
pub fn profile_digest(cfg: &LocalConfig, method: Method, task: Task) -> String {
    use actor::method::{AbortRule, NextInitialState, WayBack};
    let s = method.strategies();
    let mut v = serde_json::to_value(cfg).unwrap_or_default();
    // Sections the method never reads are left out of the hash altogether (not set to their
    // defaults), so a field added to one of them leaves the other methods' runs valid.
    let mut unused = vec!["runtime"];
    // A recording setting that never changes what a run trains.
    if let Some(c) = v.get_mut("curves").and_then(|c| c.as_object_mut()) {
        c.remove("check-handovers");
    }
    // Probe options at their off values: the runs trained before they existed stay valid.
    if let Some(r) = v.get_mut("rnd").and_then(|r| r.as_object_mut()) {
        for key in ["abort-spare-goal-m", "abort-preview-decel"] {
            if r.get(key).and_then(serde_json::Value::as_f64) == Some(0.0) {
                r.remove(key);
            }
        }
        if r.get("abort-preview-traffic") == Some(&serde_json::Value::Bool(false)) {
            r.remove("abort-preview-traffic");
        }
    }
    // The BEV only ever reaches the RND: its stopping-distance overlay, at its off value or
    // for a method without novelty, leaves the runs trained before it existed valid.
    if let Some(e) = v.get_mut("env").and_then(|e| e.as_object_mut())
        && (s.abort != AbortRule::Novelty
            || e.get("bev-stopping-decel")
                .and_then(serde_json::Value::as_f64)
                == Some(0.0))
    {
        e.remove("bev-stopping-decel");
    }
    if s.abort != AbortRule::Novelty {
        unused.extend(["rnd", "rnd-train"]);
        if let Some(l) = v.get_mut("learner").and_then(|l| l.as_object_mut()) {
            l.remove("predictor");
        }
        // Curriculum points are sampled from reset buffers, which only novelty aborts keep.
        if let Some(c) = v.get_mut("curves").and_then(|c| c.as_object_mut()) {
            c.remove("curriculum-every");
        }
    }
    if s.abort != AbortRule::Novelty && s.next != NextInitialState::Informative {
        unused.push("curriculum");
    }
    if s.abort != AbortRule::ResetQ {
        unused.push("lnt");
    }
    // A random driver trains nothing: the learner's settings cannot change its runs.
    if !s.trains_policy() {
        unused.push("learner");
    }
    // Which rule-based drives SAC learns from only acts where a learning policy hands over
    // to the rule-based agent, and what SAC learns from a hand-over only where a novelty
    // abort hands over: oracle, lnt and random runs (and ours-wo-curr for the second) keep
    // their digests whatever the profile says.
    let hands_over = s.trains_policy() && s.way_back == WayBack::RuleBased;
    // Whether the rule-based agent backs out of standoffs, and what SAC learns from a
    // hand-over it saved that way, only act where it drives and a standoff can happen (a
    // task with an oncoming zone, `sim::Env::has_oncoming_zones`); at their off values they
    // leave the runs trained before the options existed valid.
    let backs_up = hands_over
        && cfg.env.agent_backs_up
        && sim::Env::new(task, cfg.env.clone()).has_oncoming_zones();
    if !backs_up {
        if let Some(e) = v.get_mut("env").and_then(|e| e.as_object_mut()) {
            e.remove("agent-backs-up");
        }
        unused.push("back-up-is-hand-over-failure");
    }
    if !hands_over {
        unused.push("learn-from-reset-drive");
    } else if s.abort == AbortRule::Never
        && v.get("learn-from-reset-drive") == Some(&serde_json::Value::Bool(true))
    {
        // A method that never aborts hands over after time-outs only: "after aborts and
        // time-outs" trains it exactly as "time-outs" does, and keeps that digest.
        v["learn-from-reset-drive"] = "time-outs".into();
    }
    if !hands_over || s.abort != AbortRule::Novelty {
        unused.extend([
            "bootstrap-aborts",
            "hand-over-failure-reward",
            "back-up-is-hand-over-failure",
        ]);
    }
    if let Some(o) = v.as_object_mut() {
        for k in unused {
            o.remove(k);
        }
        // Runs trained under other simulator dynamics, or (for a method using RND) another
        // novelty computation, are not comparable either.
        o.insert("sim-dynamics".into(), sim::DYNAMICS_VERSION.into());
        o.insert("actor".into(), actor::ACTOR_VERSION.into());
        o.insert("learner-version".into(), learner::LEARNER_VERSION.into());
        if o.contains_key("rnd") {
            o.insert("novelty".into(), novelty::NOVELTY_VERSION.into());
        }
    }
    let json = serde_json::to_vec(&v).unwrap_or_default();
    format!("{:016x}", proto::layout_hash::fnv1a(&json))
}

/// One requested run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RunKey {
    /// Task.
    pub task: Task,
    /// Method.
    pub method: Method,
    /// Seed.
    pub seed: u64,
}

/// What [`run_missing`] is asked to do.
#[derive(Clone, Debug)]
pub struct Plan<'a> {
    /// Output folder (`runs/` below it).
    pub out: &'a Path,
    /// Tasks.
    pub tasks: &'a [Task],
    /// Methods.
    pub methods: &'a [Method],
    /// Seeds `0..seeds` per (task, method).
    pub seeds: u64,
    /// Profile name.
    pub profile: &'a str,
    /// Its configuration.
    pub cfg: &'a LocalConfig,
    /// Episodes per run (`None`: the paper's budget).
    pub episodes: Option<u64>,
    /// Runs trained at once (each on its own thread; every run is single-threaded under
    /// the shipped profiles).
    pub jobs: usize,
}

impl Plan<'_> {
    fn keys(&self) -> Vec<RunKey> {
        let mut v = Vec::new();
        for &task in self.tasks {
            for &method in self.methods {
                for seed in 0..self.seeds {
                    v.push(RunKey { task, method, seed });
                }
            }
        }
        v
    }

    fn episodes_of(&self, task: Task) -> u64 {
        self.episodes.unwrap_or_else(|| paper_episodes(task))
    }

    /// The stored run of `k` if it was trained under this plan's profile, settings and budget.
    fn stored(&self, k: RunKey) -> Option<RunRecord> {
        let r: RunRecord =
            proto::json_file::read(&run_path(self.out, k.task, k.method, k.seed)).ok()?;
        self.accepts(&r).then_some(r)
    }

    /// Whether run `r` belongs to this plan's results: trained under its profile, with the
    /// settings its method reads ([`profile_digest`]) and the plan's episode budget. The one
    /// check behind both reuse and the table, so a shorter run of the same profile is never
    /// averaged into Table II.
    pub fn accepts(&self, r: &RunRecord) -> bool {
        r.profile == self.profile
            && r.profile_digest == profile_digest(self.cfg, r.method, r.task)
            && r.episodes == self.episodes_of(r.task)
    }
}

/// Runs whatever is missing (or was trained under other settings), `plan.jobs` at a time;
/// each run's file is written as soon as it finishes. `clock` gives seconds since an
/// arbitrary start (the library reads no clock); `on_run` hears of every run, kept or new.
/// Returns the records of every requested run, in request order. After a failed run no new
/// run starts; the runs in flight finish and are written, then the error is returned.
pub fn run_missing(
    plan: &Plan<'_>,
    clock: &(dyn Fn() -> f64 + Sync),
    on_run: &(dyn Fn(&RunRecord, bool) + Sync),
) -> Result<Vec<RunRecord>, HarnessError> {
    let dir = plan.out.join("runs");
    std::fs::create_dir_all(&dir).map_err(HarnessError::io("create", &dir))?;
    let keys = plan.keys();
    let mut done: Vec<Option<RunRecord>> = Vec::with_capacity(keys.len());
    let mut todo = Vec::new();
    for (i, &k) in keys.iter().enumerate() {
        let r = plan.stored(k);
        if let Some(r) = &r {
            on_run(r, true);
        } else {
            todo.push(i);
        }
        done.push(r);
    }
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results = std::sync::Mutex::new(Vec::new());
    let failed = std::sync::atomic::AtomicBool::new(false);
    std::thread::scope(|scope| {
        for _ in 0..plan.jobs.clamp(1, todo.len().max(1)) {
            scope.spawn(|| {
                use std::sync::atomic::Ordering::SeqCst;
                while !failed.load(SeqCst) {
                    let Some(&i) = todo.get(next.fetch_add(1, SeqCst)) else {
                        break;
                    };
                    let res = run_one(plan, keys[i], clock);
                    match &res {
                        Ok(r) => on_run(r, false),
                        Err(_) => failed.store(true, SeqCst),
                    }
                    if let Ok(mut v) = results.lock() {
                        v.push((i, res));
                    }
                }
            });
        }
    });
    let results = results.into_inner().map_err(|_| HarnessError::Panicked)?;
    for (i, res) in results {
        done[i] = Some(res?);
    }
    Ok(done.into_iter().flatten().collect())
}

/// Trains one run and writes its file (write then rename: an interrupted write never leaves
/// a half file).
fn run_one(
    plan: &Plan<'_>,
    k: RunKey,
    clock: &(dyn Fn() -> f64 + Sync),
) -> Result<RunRecord, HarnessError> {
    let t0 = clock();
    let mut at = Vec::new();
    let s: LocalSummary = train_local(
        k.task,
        k.method,
        plan.episodes_of(k.task),
        k.seed,
        plan.cfg,
        |_| at.push(clock() - t0),
    )?;
    // Wall-clock when each periodic evaluation's training episodes were done.
    let eval_wall_s = s
        .curves
        .evals
        .iter()
        .map(|e| {
            usize::try_from(e.episode)
                .ok()
                .and_then(|k| at.get(k.wrapping_sub(1)))
                .copied()
                .unwrap_or(f64::NAN)
        })
        .collect();
    let r = RunRecord {
        task: k.task,
        method: k.method,
        seed: k.seed,
        profile: plan.profile.into(),
        profile_digest: profile_digest(plan.cfg, k.method, k.task),
        episodes: s.counters.episodes,
        manual_resets: s.counters.manual_resets,
        success_rate: s.success_rate,
        avg_steps: s.avg_steps,
        eval: Some(s.eval.clone()),
        env_steps: s.env_steps,
        wall_s: clock() - t0,
        eval_wall_s,
        jobs: plan.jobs.max(1),
        detail: s,
    };
    proto::json_file::write(&run_path(plan.out, k.task, k.method, k.seed), &r)?;
    Ok(r)
}

/// Every run on disk under `plan.out/runs/` that the plan accepts ([`Plan::accepts`]: its
/// profile, settings and budget — any task, method and seed), sorted by (task, method,
/// seed), and how many other run files were passed over (another profile, older settings,
/// another budget, or unreadable).
pub fn stored_runs(plan: &Plan<'_>) -> Result<(Vec<RunRecord>, usize), HarnessError> {
    let dir = plan.out.join("runs");
    let mut all = Vec::new();
    let mut other = 0;
    for entry in std::fs::read_dir(&dir).map_err(HarnessError::io("read", &dir))? {
        let p = entry.map_err(HarnessError::io("read", &dir))?.path();
        if p.extension().is_none_or(|e| e != "json") {
            continue;
        }
        match proto::json_file::read::<RunRecord>(&p) {
            Ok(r) if plan.accepts(&r) => all.push(r),
            _ => other += 1,
        }
    }
    // By name, as the files sort (the order the tables and figures were built in before the
    // records were typed).
    all.sort_by(|a, b| {
        (a.task.name(), a.method.name(), a.seed).cmp(&(b.task.name(), b.method.name(), b.seed))
    });
    Ok((all, other))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Guards resumability and reuse: missing runs are trained (two at a time here) and
    /// written, a second call keeps them, and a change of settings under the same profile
    /// name trains them again.
    #[test]
    fn missing_runs_are_trained_kept_and_retrained_when_settings_change() {
        let out = std::env::temp_dir().join(format!("reproduce-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        let mut cfg = LocalConfig {
            eval_episodes: 2,
            ..LocalConfig::default()
        };
        cfg.env.max_steps = Some(50);
        let plan = |cfg| Plan {
            out: &out,
            tasks: &[Task::ThreeWay],
            methods: &[Method::Random],
            seeds: 3,
            profile: "t",
            cfg,
            episodes: Some(2),
            jobs: 2,
        };
        let heard = std::sync::Mutex::new(Vec::new());
        let on = |r: &RunRecord, kept: bool| heard.lock().unwrap().push((r.seed, kept));
        let clock = || 0.0;
        let cfg = &cfg;
        let first = run_missing(&plan(cfg), &clock, &on).unwrap();
        assert_eq!(first.iter().map(|r| r.seed).collect::<Vec<_>>(), [0, 1, 2]);
        assert!(first.iter().all(|r| r.jobs == 2 && r.episodes == 2));
        assert!(heard.lock().unwrap().iter().all(|&(_, kept)| !kept));
        heard.lock().unwrap().clear();
        let again = run_missing(&plan(cfg), &clock, &on).unwrap();
        assert_eq!(again.len(), 3);
        assert!(heard.lock().unwrap().iter().all(|&(_, kept)| kept));
        let (stored, other) = stored_runs(&plan(cfg)).unwrap();
        assert_eq!((stored.len(), other), (3, 0));
        // The table's check is the reuse check: another budget is not this plan's.
        let longer = Plan {
            episodes: Some(3),
            ..plan(cfg)
        };
        let (stored, other) = stored_runs(&longer).unwrap();
        assert_eq!((stored.len(), other), (0, 3));

        // Settings random never reads do not invalidate its runs; one it reads does.
        let mut unused = cfg.clone();
        unused.rnd.lambda0 = 2.0;
        unused.lnt.q_min = -3.0;
        unused.learner.sac.alpha = 0.5;
        heard.lock().unwrap().clear();
        run_missing(&plan(&unused), &clock, &on).unwrap();
        assert!(heard.lock().unwrap().iter().all(|&(_, kept)| kept));
        assert_ne!(
            profile_digest(cfg, Method::Ours, Task::Detour),
            profile_digest(&unused, Method::Ours, Task::Detour)
        );
        assert_ne!(
            profile_digest(cfg, Method::Oracle, Task::Detour),
            profile_digest(&unused, Method::Oracle, Task::Detour)
        );
        // The reset drive's learning is no part of a run that never hands over to the
        // rule-based agent, and part of one that does.
        let mut drive = cfg.clone();
        drive.learn_from_reset_drive = actor::ResetDriveLearning::AfterTimeOuts;
        for m in [Method::Random, Method::Oracle, Method::Lnt] {
            assert_eq!(
                profile_digest(cfg, m, Task::Detour),
                profile_digest(&drive, m, Task::Detour),
                "{m:?}"
            );
        }
        for m in [Method::OursWoCurr, Method::Ours, Method::OursUniform] {
            assert_ne!(
                profile_digest(cfg, m, Task::Detour),
                profile_digest(&drive, m, Task::Detour),
                "{m:?}"
            );
        }
        // After aborts as well is the same run for a method that never aborts, another for
        // the methods that do.
        let mut every = cfg.clone();
        every.learn_from_reset_drive = actor::ResetDriveLearning::AfterAbortsAndTimeOuts;
        assert_eq!(
            profile_digest(&drive, Method::OursWoCurr, Task::Detour),
            profile_digest(&every, Method::OursWoCurr, Task::Detour)
        );
        for m in [Method::Ours, Method::OursUniform] {
            assert_ne!(
                profile_digest(&drive, m, Task::Detour),
                profile_digest(&every, m, Task::Detour),
                "{m:?}"
            );
        }
        // A setting only the methods that abort on novelty read: part of their runs, and of
        // no other method's.
        let read_by_aborting_methods_only = |other: &LocalConfig| {
            for m in [
                Method::Random,
                Method::Oracle,
                Method::Lnt,
                Method::OursWoCurr,
            ] {
                assert_eq!(
                    profile_digest(cfg, m, Task::Detour),
                    profile_digest(other, m, Task::Detour),
                    "{m:?}"
                );
            }
            for m in [Method::Ours, Method::OursUniform] {
                assert_ne!(
                    profile_digest(cfg, m, Task::Detour),
                    profile_digest(other, m, Task::Detour),
                    "{m:?}"
                );
            }
        };
        // What SAC learns from a novelty abort's hand-over.
        let mut hand_over = cfg.clone();
        hand_over.hand_over_failure_reward = -50.0;
        hand_over.bootstrap_aborts = true;
        read_by_aborting_methods_only(&hand_over);
        let mut backed_up = hand_over.clone();
        backed_up.env.agent_backs_up = true;
        let mut backed_up_failed = backed_up.clone();
        backed_up_failed.back_up_is_hand_over_failure = true;
        for m in [Method::Ours, Method::OursUniform] {
            assert_ne!(
                profile_digest(&backed_up, m, Task::Detour),
                profile_digest(&backed_up_failed, m, Task::Detour),
                "{m:?}"
            );
            // Where no agent backs up, learning from its backing up changes nothing.
            assert_eq!(
                profile_digest(&hand_over, m, Task::FourWay),
                profile_digest(&backed_up_failed, m, Task::FourWay),
                "{m:?}"
            );
        }
        // The BEV's stopping-distance overlay, which only the RND reads (at its off value it
        // is no part of any run: the unchanged `cfg` has it off).
        let mut stopping = cfg.clone();
        stopping.env.bev_stopping_decel = 3.0;
        read_by_aborting_methods_only(&stopping);
        // The abort preview (off in the unchanged `cfg`).
        let mut preview = cfg.clone();
        preview.rnd.abort_preview_decel = 3.0;
        read_by_aborting_methods_only(&preview);
        let mut traffic = cfg.clone();
        traffic.rnd.abort_preview_traffic = true;
        read_by_aborting_methods_only(&traffic);
        // The rule-based agent backing out of standoffs (off in the unchanged `cfg`): part of
        // the runs of every method it drives for, and of no other method's.
        let mut back_up = cfg.clone();
        back_up.env.agent_backs_up = true;
        for m in [Method::Random, Method::Oracle, Method::Lnt] {
            assert_eq!(
                profile_digest(cfg, m, Task::Detour),
                profile_digest(&back_up, m, Task::Detour),
                "{m:?}"
            );
        }
        for m in [Method::OursWoCurr, Method::Ours, Method::OursUniform] {
            assert_ne!(
                profile_digest(cfg, m, Task::Detour),
                profile_digest(&back_up, m, Task::Detour),
                "{m:?}"
            );
            // On a task without an oncoming zone it can change nothing.
            assert_eq!(
                profile_digest(cfg, m, Task::FourWay),
                profile_digest(&back_up, m, Task::FourWay),
                "{m:?}"
            );
        }
        let mut changed = cfg.clone();
        changed.eval_episodes = 3;
        heard.lock().unwrap().clear();
        run_missing(&plan(&changed), &clock, &on).unwrap();
        assert!(heard.lock().unwrap().iter().all(|&(_, kept)| !kept));
        let (_, other) = stored_runs(&plan(cfg)).unwrap();
        assert_eq!(other, 3, "the old settings' runs were replaced");
        std::fs::remove_dir_all(&out).unwrap();
    }
}
