//! The experiment harness behind `reproduce`: one local training run per (task, method,
//! seed), each written to its own file as soon as it finishes (runs already on disk are
//! skipped, so the table builds across sittings), and Table II rebuilt from whatever runs
//! exist, with the paper's numbers beside ours.

use crate::episode::Evaluation;
use crate::error::ActorError;
use crate::local::{LocalConfig, LocalSummary, train_local};
use crate::method::Method;
use crate::method::MethodStrategies;
use serde::{Deserialize, Serialize};
use sim::Task;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One finished run, as stored in `runs/<task>-<method>-<seed>.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RunRecord {
    /// Task name.
    pub task: String,
    /// Method name.
    pub method: String,
    /// Seed.
    pub seed: u64,
    /// Training profile.
    pub profile: String,
    /// [`profile_digest`] of the configuration it was trained under (empty in files written
    /// before digests were recorded: such runs are never reused).
    #[serde(default)]
    pub profile_digest: String,
    /// Training episodes.
    pub episodes: u64,
    /// Manual resets over the whole run.
    pub manual_resets: u64,
    /// Success rate of the final evaluation.
    pub success_rate: f64,
    /// Average steps of the final evaluation.
    pub avg_steps: f64,
    /// The final evaluation in full (absent in files written before it was recorded).
    #[serde(default)]
    pub eval: Option<Evaluation>,
    /// Environment steps of training.
    pub env_steps: u64,
    /// Wall-clock seconds of the run.
    pub wall_s: f64,
    /// Seconds from the start of the run to the end of the training episodes behind each
    /// periodic evaluation in `detail.curves.evals` (same order; earlier evaluations' own time
    /// included).
    #[serde(default)]
    pub eval_wall_s: Vec<f64>,
    /// Runs that were being trained at once (`reproduce --jobs`): wall-clock is comparable
    /// only between runs with the same value.
    #[serde(default = "one")]
    pub jobs: usize,
    /// Everything else the run reported.
    pub detail: serde_json::Value,
}

fn one() -> usize {
    1
}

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
/// [`crate::ACTOR_VERSION`], [`learner::LEARNER_VERSION`] and, for methods using RND,
/// [`novelty::NOVELTY_VERSION`]): a run is only reused by a later `reproduce` if it was
/// trained under the same settings and code behaviour, not merely under a profile of the
/// same name — and retuning, say, the RND does not throw away the baselines, which never
/// read it.
pub fn profile_digest(cfg: &LocalConfig, method: Method) -> String {
    use crate::method::{AbortRule, NextInitialState};
    let s = method.strategies();
    let mut v = serde_json::to_value(cfg).unwrap_or_default();
    // Sections the method never reads are left out of the hash altogether (not set to their
    // defaults), so a field added to one of them leaves the other methods' runs valid.
    let mut unused = vec!["runtime"];
    if s.abort != AbortRule::Novelty {
        unused.extend(["rnd", "rnd-train"]);
        if let Some(l) = v.get_mut("learner").and_then(|l| l.as_object_mut()) {
            l.remove("predictor");
        }
    }
    if s.abort != AbortRule::Novelty && s.next != NextInitialState::Informative {
        unused.push("curriculum");
    }
    if s.abort != AbortRule::ResetQ {
        unused.push("lnt");
    }
    if let Some(o) = v.as_object_mut() {
        for k in unused {
            o.remove(k);
        }
        // Runs trained under other simulator dynamics, or (for a method using RND) another
        // novelty computation, are not comparable either.
        o.insert("sim-dynamics".into(), sim::DYNAMICS_VERSION.into());
        o.insert("actor".into(), crate::ACTOR_VERSION.into());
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
        let text = std::fs::read_to_string(run_path(self.out, k.task, k.method, k.seed)).ok()?;
        let r: RunRecord = serde_json::from_str(&text).ok()?;
        self.accepts(&r).then_some(r)
    }

    /// Whether run `r` belongs to this plan's results: trained under its profile, with the
    /// settings its method reads ([`profile_digest`]) and the plan's episode budget. The one
    /// check behind both reuse and the table, so a shorter run of the same profile is never
    /// averaged into Table II.
    pub fn accepts(&self, r: &RunRecord) -> bool {
        let (Ok(task), Ok(method)) = (r.task.parse::<Task>(), r.method.parse::<Method>()) else {
            return false;
        };
        r.profile == self.profile
            && r.profile_digest == profile_digest(self.cfg, method)
            && r.episodes == self.episodes_of(task)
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
) -> Result<Vec<RunRecord>, ActorError> {
    let dir = plan.out.join("runs");
    std::fs::create_dir_all(&dir).map_err(|e| io(&dir, e))?;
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
    let results = results
        .into_inner()
        .map_err(|_| ActorError::Config("a run panicked".into()))?;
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
) -> Result<RunRecord, ActorError> {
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
        task: k.task.name().into(),
        method: k.method.name().into(),
        seed: k.seed,
        profile: plan.profile.into(),
        profile_digest: profile_digest(plan.cfg, k.method),
        episodes: s.counters.episodes,
        manual_resets: s.counters.manual_resets,
        success_rate: s.success_rate,
        avg_steps: s.avg_steps,
        eval: Some(s.eval.clone()),
        env_steps: s.env_steps,
        wall_s: clock() - t0,
        eval_wall_s,
        jobs: plan.jobs.max(1),
        detail: serde_json::to_value(&s).unwrap_or_default(),
    };
    let path = run_path(plan.out, k.task, k.method, k.seed);
    let text = serde_json::to_string_pretty(&r).unwrap_or_default();
    let tmp = path.with_extension("json.tmp");
    std::fs::write(&tmp, text).map_err(|e| io(&tmp, e))?;
    std::fs::rename(&tmp, &path).map_err(|e| io(&path, e))?;
    Ok(r)
}

/// Every run on disk under `plan.out/runs/` that the plan accepts ([`Plan::accepts`]: its
/// profile, settings and budget — any task, method and seed), sorted by (task, method,
/// seed), and how many other run files were passed over (another profile, older settings,
/// another budget, or unreadable).
pub fn stored_runs(plan: &Plan<'_>) -> Result<(Vec<RunRecord>, usize), ActorError> {
    let dir = plan.out.join("runs");
    let mut all = Vec::new();
    let mut other = 0;
    for entry in std::fs::read_dir(&dir).map_err(|e| io(&dir, e))? {
        let p = entry.map_err(|e| io(&dir, e))?.path();
        if p.extension().is_none_or(|e| e != "json") {
            continue;
        }
        match std::fs::read_to_string(&p)
            .ok()
            .and_then(|t| serde_json::from_str::<RunRecord>(&t).ok())
        {
            Some(r) if plan.accepts(&r) => all.push(r),
            _ => other += 1,
        }
    }
    all.sort_by(|a, b| (&a.task, &a.method, a.seed).cmp(&(&b.task, &b.method, b.seed)));
    Ok((all, other))
}

fn io(p: &Path, e: std::io::Error) -> ActorError {
    ActorError::Config(format!("{}: {e}", p.display()))
}

/// (AS, SR, MR) of one cell of Table II.
type Cell = (f64, f64, f64);

/// The paper's Table II: (AS, SR, MR) per method and task.
fn paper(method: Method, task: Task) -> Option<Cell> {
    let col = Task::ALL.iter().position(|&t| t == task)?;
    let rows: [(Method, [Cell; 5]); 5] = [
        (
            Method::Random,
            [
                (947.9, 0.06, 600.0),
                (773.7, 0.48, 600.0),
                (685.4, 0.58, 600.0),
                (725.1, 0.50, 600.0),
                (920.6, 0.45, 500.0),
            ],
        ),
        (
            Method::Oracle,
            [
                (146.5, 1.00, 600.0),
                (414.0, 0.86, 600.0),
                (348.8, 0.87, 600.0),
                (288.5, 0.94, 600.0),
                (453.2, 0.96, 500.0),
            ],
        ),
        (
            Method::Lnt,
            [
                (150.0, 1.00, 176.0),
                (465.4, 0.72, 398.0),
                (493.3, 0.72, 570.0),
                (471.4, 0.74, 538.0),
                (516.4, 0.86, 312.0),
            ],
        ),
        (
            Method::OursWoCurr,
            [
                (151.5, 1.00, 108.7),
                (408.4, 0.81, 129.0),
                (351.9, 0.84, 144.0),
                (290.1, 0.93, 75.0),
                (492.0, 0.92, 73.0),
            ],
        ),
        (
            Method::Ours,
            [
                (151.5, 1.00, 70.1),
                (404.3, 0.85, 85.0),
                (347.8, 0.87, 104.0),
                (281.6, 0.94, 54.0),
                (476.0, 0.95, 47.0),
            ],
        ),
    ];
    rows.iter().find(|(m, _)| *m == method).map(|(_, r)| r[col])
}

fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = if v.len() > 1 {
        v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (m, var.sqrt())
}

/// Half-width of the 95 % confidence interval of the mean of `v` (Student's t with
/// `n − 1` degrees of freedom; 0 for a single value).
pub fn ci95(v: &[f64]) -> f64 {
    // t_{0.975, k} for k = 1..=10, then the normal quantile as the floor.
    const T: [f64; 10] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
    ];
    let n = v.len();
    if n < 2 {
        return 0.0;
    }
    let t = T
        .get(n - 2)
        .copied()
        .unwrap_or(1.96 + 2.4 / (n as f64 - 1.0));
    t * mean_std(v).1 / (n as f64).sqrt()
}

/// Table II in Markdown from `records`: ours as mean ± the 95 % confidence interval over
/// seeds (with the seed count), the paper's value in brackets when `paper_reference` (the
/// ablation's runs have another setting, so no Table II value stands beside them); cells
/// without runs are `–`.
pub fn table(records: &[RunRecord], profile: &str, paper_reference: bool) -> String {
    let mut s = String::new();
    let reference = if paper_reference {
        " [paper, Table II]"
    } else {
        " (no paper value: this profile's setting is not Table II's)"
    };
    let _ = writeln!(
        s,
        "Profile `{profile}`. Each cell: mean ± 95 % confidence interval over seeds (Student's t; n = seeds){reference}. AS = average evaluation steps over every evaluation episode (the paper's definition), SR = evaluation success rate (goal without collision), MR = manual resets over training; final evaluation on held-out scenarios.\n"
    );
    let _ = write!(s, "| method |");
    for t in Task::ALL {
        let _ = write!(s, " {} AS | {} SR | {} MR |", t.name(), t.name(), t.name());
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "|---|{}", "---|".repeat(3 * Task::ALL.len()));
    for &m in Method::ALL.iter().chain(Method::ABLATIONS.iter()) {
        let _ = write!(s, "| {} |", m.name());
        for t in Task::ALL {
            let rs: Vec<&RunRecord> = records
                .iter()
                .filter(|r| r.task == t.name() && r.method == m.name() && r.profile == profile)
                .collect();
            let p = paper(m, t).filter(|_| paper_reference);
            for (k, f) in [
                |r: &RunRecord| r.avg_steps,
                |r: &RunRecord| r.success_rate,
                |r: &RunRecord| r.manual_resets as f64,
            ]
            .iter()
            .enumerate()
            {
                let prec = if k == 1 { 2 } else { 1 };
                let pv = if paper_reference {
                    let v = p.map(|p| [p.0, p.1, p.2][k]);
                    format!(
                        " [{}]",
                        v.map_or_else(|| "–".into(), |v| format!("{v:.prec$}"))
                    )
                } else {
                    String::new()
                };
                if rs.is_empty() {
                    let _ = write!(s, " –{pv} |");
                } else {
                    let v: Vec<f64> = rs.iter().map(|r| f(r)).collect();
                    let (mu, _) = mean_std(&v);
                    let h = ci95(&v);
                    let _ = write!(s, " {mu:.prec$} ± {h:.prec$} (n={}){pv} |", v.len());
                }
            }
        }
        let _ = writeln!(s);
    }
    s
}

/// Markdown: per (task, method), the final evaluation's average steps over its successful
/// episodes only (mean over seeds that had any), beside [`table`]'s AS over every episode —
/// a policy that times out less often is not penalised here for the steps of its failures.
pub fn success_steps_table(records: &[RunRecord]) -> String {
    per_task_table(
        records,
        "Average steps of the successful final-evaluation episodes only (mean ± 95 % interval over the seeds with a success; seeds).",
        |rs| {
            let v: Vec<f64> = rs
                .iter()
                .filter_map(|r| r.eval.as_ref().and_then(|e| e.avg_steps_success))
                .collect();
            if v.is_empty() {
                return "–".into();
            }
            format!("{:.1} ± {:.1} ({})", mean_std(&v).0, ci95(&v), v.len())
        },
    )
}

/// Evaluations behind a time-to-SR figure must have at least this many episodes: the
/// 10-episode periodic evaluations of earlier runs could not separate methods.
pub const TIME_TO_SR_MIN_EPISODES: u64 = 50;

/// Training wall-clock until the first evaluation of at least [`TIME_TO_SR_MIN_EPISODES`]
/// episodes with success rate ≥ `sr` (a periodic one, or the final one at `wall_s`); `None`
/// if no such evaluation reached it.
pub fn time_to_success(r: &RunRecord, sr: f64) -> Option<f64> {
    if !timed(r) {
        return None; // a run from before the timings were recorded: unknown
    }
    let evals = r.detail["curves"]["evals"].as_array()?;
    let big = |e: &serde_json::Value| {
        e["episodes"]
            .as_u64()
            .is_some_and(|n| n >= TIME_TO_SR_MIN_EPISODES)
    };
    for (e, t) in evals.iter().zip(&r.eval_wall_s) {
        if big(e) && e["success_rate"].as_f64().is_some_and(|x| x >= sr) && t.is_finite() {
            return Some(*t);
        }
    }
    let final_big = r
        .eval
        .as_ref()
        .is_some_and(|e| u64::from(e.episodes) >= TIME_TO_SR_MIN_EPISODES);
    (final_big && r.success_rate >= sr).then_some(r.wall_s)
}

/// Whether the run recorded the wall-clock of each of its periodic evaluations.
fn timed(r: &RunRecord) -> bool {
    r.detail["curves"]["evals"]
        .as_array()
        .is_some_and(|e| e.len() == r.eval_wall_s.len())
}

/// Markdown: `caption`, then one row per method and one cell per task, `cell` given the
/// runs of that (task, method) (never called without runs: such cells are `–`).
fn per_task_table(
    records: &[RunRecord],
    caption: &str,
    mut cell: impl FnMut(&[&RunRecord]) -> String,
) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{caption}\n");
    let _ = write!(s, "| method |");
    for t in Task::ALL {
        let _ = write!(s, " {} |", t.name());
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "|---|{}", "---|".repeat(Task::ALL.len()));
    for m in Method::ALL.iter().chain(Method::ABLATIONS.iter()) {
        let _ = write!(s, "| {} |", m.name());
        for t in Task::ALL {
            let rs: Vec<&RunRecord> = records
                .iter()
                .filter(|r| r.task == t.name() && r.method == m.name())
                .collect();
            let c = if rs.is_empty() {
                "–".into()
            } else {
                cell(&rs)
            };
            let _ = write!(s, " {c} |");
        }
        let _ = writeln!(s);
    }
    s
}

/// Markdown: per (task, method), the median over seeds of [`time_to_success`] and how many
/// seeds reached `sr` at all.
pub fn time_table(records: &[RunRecord], sr: f64) -> String {
    let caption = format!(
        "Training wall-clock to the first evaluation of ≥ {TIME_TO_SR_MIN_EPISODES} episodes with SR ≥ {sr:.2} (median over the seeds that reached it; reached / seeds). Periodic evaluations every `curves.eval-every` episodes on their own scenarios, plus the final one."
    );
    per_task_table(records, &caption, |rs| {
        let n_timed = rs.iter().filter(|r| timed(r)).count();
        let mut times: Vec<f64> = rs.iter().filter_map(|r| time_to_success(r, sr)).collect();
        times.sort_by(f64::total_cmp);
        if n_timed == 0 {
            "untimed".into()
        } else if times.is_empty() {
            format!("not reached (0/{})", rs.len())
        } else {
            let mid = times.len() / 2;
            let med = if times.len().is_multiple_of(2) {
                (times[mid - 1] + times[mid]) / 2.0
            } else {
                times[mid]
            };
            format!("{:.1} min ({}/{})", med / 60.0, times.len(), rs.len())
        }
    })
}

/// Markdown: per (task, method), means over seeds of the training wall-clock per run (per
/// `jobs` value: runs trained alone and two at a time are not comparable, so each mean names
/// how many runs shared the machine), the novelty or reset-Q aborts, and the manual resets by
/// cause (collision / goal failure / return failure; the baselines' teleports are the rest of
/// their MR).
pub fn run_table(records: &[RunRecord]) -> String {
    let count = |r: &RunRecord, k: &str| r.detail[k].as_f64().unwrap_or(0.0);
    per_task_table(
        records,
        "Per run, mean over seeds: training wall-clock (@ runs trained at once) · aborts · manual resets by cause (collision / goal failure / return failure; the rest of random's and oracle's MR are teleports).",
        |rs| {
            let mean = |f: &dyn Fn(&RunRecord) -> f64| {
                rs.iter().map(|r| f(r)).sum::<f64>() / rs.len() as f64
            };
            let mut jobs: Vec<usize> = rs.iter().map(|r| r.jobs).collect();
            jobs.sort_unstable();
            jobs.dedup();
            let wall: Vec<String> = jobs
                .iter()
                .map(|&j| {
                    let w: Vec<f64> = rs
                        .iter()
                        .filter(|r| r.jobs == j)
                        .map(|r| r.wall_s)
                        .collect();
                    format!("{:.0} s @{j}", w.iter().sum::<f64>() / w.len() as f64)
                })
                .collect();
            format!(
                "{} · {:.0} · {:.0} / {:.0} / {:.0}",
                wall.join(", "),
                mean(&|r| count(r, "aborts")),
                mean(&|r| count(r, "mr_collisions")),
                mean(&|r| count(r, "mr_goal_failures")),
                mean(&|r| count(r, "mr_return_failures")),
            )
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(task: &str, method: &str, seed: u64, mr: u64, sr: f64) -> RunRecord {
        RunRecord {
            task: task.into(),
            method: method.into(),
            seed,
            profile: "cpu".into(),
            profile_digest: String::new(),
            episodes: 600,
            manual_resets: mr,
            success_rate: sr,
            avg_steps: 100.0,
            eval: None,
            env_steps: 1,
            wall_s: 1.0,
            eval_wall_s: Vec::new(),
            jobs: 1,
            detail: serde_json::Value::Null,
        }
    }

    #[test]
    fn run_table_averages_wall_clock_aborts_and_causes() {
        let mut a = rec("four-way", "ours", 0, 10, 0.8);
        a.wall_s = 100.0;
        a.detail = serde_json::json!({"aborts": 40, "mr_collisions": 8, "mr_goal_failures": 2});
        let mut b = rec("four-way", "ours", 1, 20, 0.9);
        b.wall_s = 300.0;
        b.detail = serde_json::json!({"aborts": 60, "mr_collisions": 12, "mr_return_failures": 6});
        let t = run_table(&[a.clone(), b.clone()]);
        assert!(
            t.contains("| ours | – | – | 200 s @1 · 50 · 10 / 1 / 3 | – | – |"),
            "{t}"
        );
        assert!(t.contains("| oracle | – | – | – | – | – |"), "{t}");
        // Runs trained two at a time are averaged apart from those trained alone.
        b.jobs = 2;
        let t = run_table(&[a, b]);
        assert!(t.contains("| 100 s @1, 300 s @2 · 50 ·"), "{t}");
    }

    #[test]
    fn table_aggregates_seeds_and_shows_the_paper() {
        let rs = [
            rec("four-way", "ours", 0, 100, 0.8),
            rec("four-way", "ours", 1, 120, 0.9),
            rec("four-way", "ours", 0, 1, 1.0),
        ];
        let mut rs = rs.to_vec();
        rs[2].profile = "paper".into();
        let t = table(&rs, "cpu", true);
        // Two seeds: t(0.975, 1) = 12.706, sd 14.14 → ± 127.1.
        assert!(t.contains("110.0 ± 127.1 (n=2) [104.0]"), "{t}");
        assert!(t.contains("0.85 ± 0.64 (n=2) [0.87]"), "{t}");
        assert!(t.contains("| oracle | – [146.5]"), "{t}");
        assert!(t.contains("| lnt | – [150.0]"), "{t}");
        assert!(t.contains("– [570.0]"), "LNT's four-way MR: {t}");
        assert_eq!(paper_episodes(Task::Roundabout), 500);
        let t = table(&rs, "cpu", false);
        assert!(t.contains("110.0 ± 127.1 (n=2) |"), "no paper value: {t}");
        assert!(!t.contains("[104.0]"), "{t}");
    }

    #[test]
    fn ci95_uses_students_t() {
        assert_eq!(ci95(&[1.0]), 0.0);
        // Five values with sd 1: 2.776 / sqrt(5).
        let v = [-1.2649, -0.6325, 0.0, 0.6325, 1.2649];
        let (_, sd) = mean_std(&v);
        assert!((sd - 1.0).abs() < 1e-3, "{sd}");
        assert!((ci95(&v) - 2.776 / 5f64.sqrt()).abs() < 1e-3);
    }

    /// The paper values printed beside ours are the paper's Table II: compared with a CSV
    /// transcribed from its LaTeX source (docs/paper-table2.csv), and with the source itself
    /// where the checkout has it beside the project.
    #[test]
    fn paper_cells_match_the_papers_table() {
        let csv = include_str!("../../docs/paper-table2.csv");
        let mut n = 0;
        for line in csv.lines().filter(|l| !l.starts_with('#')).skip(1) {
            let f: Vec<&str> = line.split(',').collect();
            let (m, t): (Method, Task) = (f[0].parse().unwrap(), f[1].parse().unwrap());
            let want: Vec<f64> = f[2..].iter().map(|x| x.parse().unwrap()).collect();
            let got = paper(m, t).unwrap();
            assert_eq!([got.0, got.1, got.2], [want[0], want[1], want[2]], "{line}");
            n += 1;
        }
        assert_eq!(n, 25);
        let tex = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../shared/paper/autonomous-av-training.tex");
        if let Ok(tex) = std::fs::read_to_string(&tex) {
            let block = &tex[tex.find("Quantitative Results").unwrap()..];
            for line in csv.lines().filter(|l| !l.starts_with('#')).skip(1) {
                let f: Vec<&str> = line.split(',').collect();
                for v in &f[2..] {
                    assert!(
                        block.contains(v),
                        "{v} of {line} is not in the paper's table"
                    );
                }
            }
        }
    }

    #[test]
    fn success_steps_table_averages_successful_episodes_only() {
        let mut a = rec("four-way", "oracle", 0, 600, 0.5);
        a.eval = Some(Evaluation {
            episodes: 4,
            successes: 2,
            collisions: 1,
            avg_steps: 300.0,
            avg_steps_success: Some(200.0),
            by_initial_state: Vec::new(),
        });
        let mut b = rec("four-way", "oracle", 1, 600, 0.0);
        b.eval = Some(Evaluation {
            episodes: 4,
            ..Evaluation::default()
        });
        let t = success_steps_table(&[a, b]);
        assert!(t.contains("| oracle | – | – | 200.0 ± 0.0 (1) |"), "{t}");
    }

    #[test]
    fn time_to_success_is_the_first_evaluation_that_reaches_it() {
        let mut r = rec("four-way", "ours", 0, 100, 0.96);
        r.wall_s = 30.0;
        r.detail = serde_json::json!({"curves": {"evals": [
            {"episode": 50, "success_rate": 0.5, "avg_steps": 1.0, "episodes": 50},
            {"episode": 60, "success_rate": 1.0, "avg_steps": 1.0, "episodes": 10},
            {"episode": 100, "success_rate": 0.9, "avg_steps": 1.0, "episodes": 50},
        ]}});
        r.eval = Some(Evaluation {
            episodes: 100,
            ..Evaluation::default()
        });
        r.eval_wall_s = vec![10.0, 15.0, 20.0];
        // The 10-episode evaluation at 15 s does not count.
        assert_eq!(time_to_success(&r, 0.85), Some(20.0));
        assert_eq!(
            time_to_success(&r, 0.95),
            Some(30.0),
            "the final evaluation"
        );
        assert_eq!(time_to_success(&r, 0.99), None);
        let t = time_table(&[r.clone()], 0.85);
        assert!(t.contains("| ours |"), "{t}");
        assert!(t.contains(" 0.3 min (1/1) |"), "{t}");
        // two seeds reached it: the median is their mean (20 s and 100 s: 1.0 min)
        let mut slow = r.clone();
        slow.seed = 1;
        slow.eval_wall_s = vec![10.0, 15.0, 100.0];
        let t = time_table(&[r.clone(), slow], 0.85);
        assert!(t.contains(" 1.0 min (2/2) |"), "{t}");
        r.success_rate = 0.5;
        assert!(time_table(&[r.clone()], 0.95).contains("not reached (0/1)"));
        r.eval_wall_s.clear();
        assert_eq!(time_to_success(&r, 0.85), None, "no timings: unknown");
        assert!(time_table(&[r], 0.85).contains(" untimed |"));
    }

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
        heard.lock().unwrap().clear();
        run_missing(&plan(&unused), &clock, &on).unwrap();
        assert!(heard.lock().unwrap().iter().all(|&(_, kept)| kept));
        assert_ne!(
            profile_digest(cfg, Method::Ours),
            profile_digest(&unused, Method::Ours)
        );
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
