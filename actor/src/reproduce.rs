//! The experiment harness behind `reproduce`: one local training run per (task, method,
//! seed), each written to its own file as soon as it finishes (runs already on disk are
//! skipped, so the table builds across sittings), and Table II rebuilt from whatever runs
//! exist, with the paper's numbers beside ours.

use crate::error::ActorError;
use crate::local::{LocalConfig, LocalSummary, train_local};
use crate::method::Method;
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
    /// Training episodes.
    pub episodes: u64,
    /// Manual resets over the whole run.
    pub manual_resets: u64,
    /// Success rate of the final evaluation.
    pub success_rate: f64,
    /// Average steps of the final evaluation.
    pub avg_steps: f64,
    /// Environment steps of training.
    pub env_steps: u64,
    /// Wall-clock seconds of the run.
    pub wall_s: f64,
    /// Everything else the run reported.
    pub detail: serde_json::Value,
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

/// Runs whatever is missing; `clock` gives seconds since an arbitrary start (the library
/// reads no clock). Returns the records of every requested run.
#[allow(clippy::too_many_arguments)]
pub fn run_missing(
    out: &Path,
    tasks: &[Task],
    methods: &[Method],
    seeds: u64,
    profile: &str,
    cfg: &LocalConfig,
    episodes: Option<u64>,
    clock: &dyn Fn() -> f64,
    mut on_run: impl FnMut(&RunRecord, bool),
) -> Result<Vec<RunRecord>, ActorError> {
    let dir = out.join("runs");
    std::fs::create_dir_all(&dir).map_err(|e| io(&dir, e))?;
    let mut all = Vec::new();
    for &task in tasks {
        for &method in methods {
            for seed in 0..seeds {
                let path = run_path(out, task, method, seed);
                if let Ok(text) = std::fs::read_to_string(&path)
                    && let Ok(r) = serde_json::from_str::<RunRecord>(&text)
                    && r.profile == profile
                {
                    on_run(&r, true);
                    all.push(r);
                    continue;
                }
                let n = episodes.unwrap_or_else(|| paper_episodes(task));
                let t0 = clock();
                let s: LocalSummary = train_local(task, method, n, seed, cfg, |_| {})?;
                let r = RunRecord {
                    task: task.name().into(),
                    method: method.name().into(),
                    seed,
                    profile: profile.into(),
                    episodes: s.counters.episodes,
                    manual_resets: s.counters.manual_resets,
                    success_rate: s.success_rate,
                    avg_steps: s.avg_steps,
                    env_steps: s.env_steps,
                    wall_s: clock() - t0,
                    detail: serde_json::to_value(&s).unwrap_or_default(),
                };
                let text = serde_json::to_string_pretty(&r).unwrap_or_default();
                // Write then rename: an interrupted write never leaves a half file.
                let tmp = path.with_extension("json.tmp");
                std::fs::write(&tmp, text).map_err(|e| io(&tmp, e))?;
                std::fs::rename(&tmp, &path).map_err(|e| io(&path, e))?;
                on_run(&r, false);
                all.push(r);
            }
        }
    }
    Ok(all)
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

/// Table II in Markdown from `records`: ours as mean ± std over seeds (with the seed count),
/// the paper's value in brackets; cells without runs are `–`.
pub fn table(records: &[RunRecord], profile: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Profile `{profile}`. Each cell: ours mean ± std over seeds (n = seeds) [paper]. AS = average evaluation steps, SR = evaluation success rate, MR = manual resets over training.\n"
    );
    let _ = write!(s, "| method |");
    for t in Task::ALL {
        let _ = write!(s, " {} AS | {} SR | {} MR |", t.name(), t.name(), t.name());
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "|---|{}", "---|".repeat(3 * Task::ALL.len()));
    for m in Method::ALL {
        let _ = write!(s, "| {} |", m.name());
        for t in Task::ALL {
            let rs: Vec<&RunRecord> = records
                .iter()
                .filter(|r| r.task == t.name() && r.method == m.name() && r.profile == profile)
                .collect();
            let p = paper(m, t);
            for (k, f) in [
                |r: &RunRecord| r.avg_steps,
                |r: &RunRecord| r.success_rate,
                |r: &RunRecord| r.manual_resets as f64,
            ]
            .iter()
            .enumerate()
            {
                let pv = p.map(|p| [p.0, p.1, p.2][k]);
                let pv = pv
                    .map(|v| {
                        if k == 1 {
                            format!("{v:.2}")
                        } else {
                            format!("{v:.1}")
                        }
                    })
                    .unwrap_or_else(|| "–".into());
                if rs.is_empty() {
                    let _ = write!(s, " – [{pv}] |");
                } else {
                    let v: Vec<f64> = rs.iter().map(|r| f(r)).collect();
                    let (mu, sd) = mean_std(&v);
                    let prec = if k == 1 { 2 } else { 1 };
                    let _ = write!(s, " {mu:.prec$} ± {sd:.prec$} (n={}) [{pv}] |", v.len());
                }
            }
        }
        let _ = writeln!(s);
    }
    s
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
            episodes: 600,
            manual_resets: mr,
            success_rate: sr,
            avg_steps: 100.0,
            env_steps: 1,
            wall_s: 1.0,
            detail: serde_json::Value::Null,
        }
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
        let t = table(&rs, "cpu");
        assert!(t.contains("110.0 ± 14.1 (n=2) [104.0]"), "{t}");
        assert!(t.contains("0.85 ± 0.07 (n=2) [0.87]"), "{t}");
        assert!(t.contains("| oracle | – [146.5]"), "{t}");
        assert!(t.contains("| lnt | – [150.0]"), "{t}");
        assert!(t.contains("– [570.0]"), "LNT's four-way MR: {t}");
        assert_eq!(paper_episodes(Task::Roundabout), 500);
    }
}
