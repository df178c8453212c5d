//! The tables `reproduce` writes into `table.md` from the runs on disk: Table II (ours as
//! mean ± 95 % interval over seeds, the paper's value beside it), the average steps of the
//! successful final-evaluation episodes, the training wall-clock to a success rate, and the
//! per-run wall-clock, aborts and manual resets by cause.

use std::fmt::Write as _;

use actor::Method;
use proto::{RunRecord, Task};

use crate::stats::{ci95, mean_std, median_sorted};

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
                .filter(|r| r.task == t && r.method == m && r.profile == profile)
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

/// Markdown for an ablation whose initial states `non_informative` carry no information
/// (Figures 6–7): per (task, method), the share of training episodes started from them and
/// the final evaluation's SR and AS on the informative starts alone (mean ± 95 % interval
/// over the seeds; seeds) — the evaluation covers every start, and no method learns the
/// ones it was not trained from, so the overall SR and AS mix that in.
pub fn informative_table(records: &[RunRecord], non_informative: &[usize]) -> String {
    let caption = format!(
        "The ablation's initial states {non_informative:?} are non-informative: share of training episodes started from them · final evaluation SR · AS on the other (informative) starts only (mean ± 95 % interval over seeds; seeds)."
    );
    per_task_table(records, &caption, |rs| {
        let shares: Vec<f64> = rs
            .iter()
            .filter_map(|r| {
                let v = &r.detail.counters.visits;
                let total: u64 = v.iter().sum();
                let from: u64 = non_informative.iter().filter_map(|&i| v.get(i)).sum();
                (total > 0).then(|| from as f64 / total as f64)
            })
            .collect();
        let srs: Vec<f64> = rs
            .iter()
            .filter_map(|r| {
                r.eval
                    .as_ref()?
                    .success_rate_of(|i| !non_informative.contains(&i))
            })
            .collect();
        let as_: Vec<f64> = rs
            .iter()
            .filter_map(|r| {
                r.eval
                    .as_ref()?
                    .avg_steps_of(|i| !non_informative.contains(&i))
            })
            .collect();
        let share = if shares.is_empty() {
            "–".to_owned()
        } else {
            format!("{:.0} %", 100.0 * mean_std(&shares).0)
        };
        // Mean ± 95 % interval (seeds) to `digits` decimals, or – without a value.
        let cell = |v: &[f64], digits: usize| {
            if v.is_empty() {
                "–".to_owned()
            } else {
                let (m, ci) = (mean_std(v).0, ci95(v));
                format!("{m:.digits$} ± {ci:.digits$} ({})", v.len())
            }
        };
        format!("{share} · {} · {}", cell(&srs, 2), cell(&as_, 0))
    })
}

/// Evaluations behind a time-to-SR figure must have at least this many episodes: the
/// 10-episode periodic evaluations of earlier runs could not separate methods.
pub const TIME_TO_SR_MIN_EPISODES: u64 = 50;

/// Training wall-clock until the first evaluation of at least [`TIME_TO_SR_MIN_EPISODES`]
/// episodes with success rate ≥ `sr` (a periodic one, or the final one at `wall_s`); `None`
/// if no such evaluation reached it.
pub fn time_to_success(r: &RunRecord, sr: f64) -> Option<f64> {
    if !r.timed() {
        return None; // a run from before the timings were recorded: unknown
    }
    for (e, t) in r.detail.curves.evals.iter().zip(&r.eval_wall_s) {
        if u64::from(e.episodes) >= TIME_TO_SR_MIN_EPISODES && e.success_rate >= sr && t.is_finite()
        {
            return Some(*t);
        }
    }
    let final_big = r
        .eval
        .as_ref()
        .is_some_and(|e| u64::from(e.episodes) >= TIME_TO_SR_MIN_EPISODES);
    (final_big && r.success_rate >= sr).then_some(r.wall_s)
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
                .filter(|r| r.task == t && r.method == *m)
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
        let n_timed = rs.iter().filter(|r| r.timed()).count();
        let mut times: Vec<f64> = rs.iter().filter_map(|r| time_to_success(r, sr)).collect();
        times.sort_by(f64::total_cmp);
        if n_timed == 0 {
            "untimed".into()
        } else if times.is_empty() {
            format!("not reached (0/{})", rs.len())
        } else {
            let med = median_sorted(&times);
            format!("{:.1} min ({}/{})", med / 60.0, times.len(), rs.len())
        }
    })
}

/// Episodes at each end of a run the frontier table compares.
pub const FRONTIER_WINDOW: usize = 100;

/// One run's novelty frontier: aborts per 100 episodes and the median abort step over the
/// first and the last [`FRONTIER_WINDOW`] training episodes, and the late aborts (a manual
/// reset within [`proto::LATE_ABORT_STEPS`] steps of the hand-over) as a share of all aborts.
/// `None` for a run without aborts or without per-episode points.
pub fn frontier(r: &RunRecord) -> Option<Frontier> {
    let eps = &r.detail.curves.episodes;
    let aborts = r.detail.counters.aborts;
    if aborts == 0 || eps.len() < 2 * FRONTIER_WINDOW {
        return None;
    }
    let end = |w: &[proto::EpisodePoint]| {
        let mut steps: Vec<f64> = w
            .iter()
            .filter(|e| e.abort)
            .map(|e| f64::from(e.fwd))
            .collect();
        steps.sort_by(f64::total_cmp);
        let rate = 100.0 * steps.len() as f64 / w.len() as f64;
        (rate, (!steps.is_empty()).then(|| median_sorted(&steps)))
    };
    let (first, first_step) = end(&eps[..FRONTIER_WINDOW]);
    let (last, last_step) = end(&eps[eps.len() - FRONTIER_WINDOW..]);
    Some(Frontier {
        first,
        last,
        first_step,
        last_step,
        late: r.detail.counters.late_aborts as f64 / aborts as f64,
    })
}

/// See [`frontier`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frontier {
    /// Aborts per 100 episodes, first window.
    pub first: f64,
    /// Aborts per 100 episodes, last window.
    pub last: f64,
    /// Median forward steps before an abort, first window.
    pub first_step: Option<f64>,
    /// The same, last window.
    pub last_step: Option<f64>,
    /// Late aborts over all aborts.
    pub late: f64,
}

/// Markdown: per (task, method) with novelty aborts, per seed, [`frontier`].
pub fn frontier_table(records: &[RunRecord]) -> String {
    let caption = format!(
        "The novelty frontier, per seed: aborts per 100 episodes in the first → last {FRONTIER_WINDOW} training episodes · median forward steps before an abort, first → last · late aborts (a manual reset within {} rule-based steps of the hand-over) as a share of all aborts.",
        proto::LATE_ABORT_STEPS
    );
    per_task_table(records, &caption, |rs| {
        let cells: Vec<String> = rs
            .iter()
            .filter_map(|r| frontier(r))
            .map(|f| {
                let step = |x: Option<f64>| x.map_or("–".into(), |v| format!("{v:.0}"));
                format!(
                    "{:.0} → {:.0} · {} → {} · {:.0} %",
                    f.first,
                    f.last,
                    step(f.first_step),
                    step(f.last_step),
                    100.0 * f.late
                )
            })
            .collect();
        if cells.is_empty() {
            "no aborts".into()
        } else {
            cells.join("; ")
        }
    })
}

/// Markdown: per (task, method), means over seeds of the training wall-clock per run (per
/// `jobs` value: runs trained alone and two at a time are not comparable, so each mean names
/// how many runs shared the machine), the novelty or reset-Q aborts, and the manual resets by
/// cause (collision / goal failure / return failure; the baselines' teleports are the rest of
/// their MR).
pub fn run_table(records: &[RunRecord]) -> String {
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
                mean(&|r| r.detail.counters.aborts as f64),
                mean(&|r| r.detail.counters.mr_collisions as f64),
                mean(&|r| r.detail.counters.mr_goal_failures as f64),
                mean(&|r| r.detail.counters.mr_return_failures as f64),
            )
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reproduce::paper_episodes;
    use proto::Evaluation;

    fn rec(task: &str, method: &str, seed: u64, mr: u64, sr: f64) -> RunRecord {
        let (task, method): (Task, Method) = (task.parse().unwrap(), method.parse().unwrap());
        RunRecord {
            task,
            method,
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
            detail: proto::LocalSummary {
                task,
                method,
                seed,
                counters: proto::RunCounters::default(),
                env_steps: 1,
                updates: 0,
                rnd_updates: 0,
                success_rate: sr,
                avg_steps: 100.0,
                eval: Evaluation::default(),
                curves: proto::Curves::default(),
                lnt: None,
                wall_s: None,
            },
        }
    }

    /// `r` with the detail keys of `v` set (as a run file would have them).
    fn with_detail(mut r: RunRecord, v: serde_json::Value) -> RunRecord {
        let mut d = serde_json::to_value(&r.detail).unwrap();
        for (k, x) in v.as_object().unwrap() {
            d[k] = x.clone();
        }
        r.detail = serde_json::from_value(d).unwrap();
        r
    }

    #[test]
    fn frontier_compares_the_first_and_last_episodes() {
        let ep = |abort: bool, fwd: u32| proto::EpisodePoint {
            abort,
            fwd,
            ..proto::EpisodePoint::default()
        };
        let mut r = rec("four-way", "ours", 0, 10, 0.8);
        // First 100: 50 aborts at step 10; last 100: 10 aborts at step 90; 50 between.
        let mut eps: Vec<_> = (0..100).map(|i| ep(i % 2 == 0, 10)).collect();
        eps.extend((0..50).map(|_| ep(false, 300)));
        eps.extend((0..100).map(|i| ep(i % 10 == 0, 90)));
        r.detail.curves.episodes = eps;
        r.detail.counters.aborts = 60;
        r.detail.counters.late_aborts = 3;
        let f = frontier(&r).unwrap();
        assert_eq!((f.first, f.last), (50.0, 10.0));
        assert_eq!((f.first_step, f.last_step), (Some(10.0), Some(90.0)));
        assert!((f.late - 0.05).abs() < 1e-12);
        let t = frontier_table(&[r.clone()]);
        assert!(
            t.contains("| ours | – | – | 50 → 10 · 10 → 90 · 5 % | – | – |"),
            "{t}"
        );
        assert!(t.contains("| oracle | – | – | – | – | – |"), "{t}");
        r.detail.counters.aborts = 0;
        assert_eq!(frontier(&r), None);
        assert!(frontier_table(&[r]).contains("| no aborts |"));
    }

    #[test]
    fn run_table_averages_wall_clock_aborts_and_causes() {
        let mut a = with_detail(
            rec("four-way", "ours", 0, 10, 0.8),
            serde_json::json!({"aborts": 40, "mr_collisions": 8, "mr_goal_failures": 2}),
        );
        a.wall_s = 100.0;
        let mut b = with_detail(
            rec("four-way", "ours", 1, 20, 0.9),
            serde_json::json!({"aborts": 60, "mr_collisions": 12, "mr_return_failures": 6}),
        );
        b.wall_s = 300.0;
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
        let csv = include_str!("../../../docs/paper-table2.csv");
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
        let tex = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../../shared/paper/autonomous-av-training.tex");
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
            ..Evaluation::default()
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
    fn informative_table_reads_the_visits_and_the_informative_starts_only() {
        let mut a = rec("five-way", "ours", 0, 80, 0.5);
        a.detail.counters.visits = vec![1, 9, 0, 10];
        a.eval = Some(Evaluation {
            episodes: 4,
            successes: 2,
            by_initial_state: vec![[1, 0], [1, 1], [1, 0], [1, 1]],
            steps_by_initial_state: vec![600, 100, 600, 300],
            ..Evaluation::default()
        });
        let t = informative_table(std::slice::from_ref(&a), &[0, 2]);
        // 1 of 20 episodes from starts 0 and 2; both informative-start episodes succeeded,
        // in 100 and 300 steps.
        assert!(
            t.contains("| ours | – | – | – | 5 % · 1.00 ± 0.00 (1) · 200 ± 0 (1) | – |"),
            "{t}"
        );
        // A run file from before the per-start steps has no AS of the informative starts.
        if let Some(e) = a.eval.as_mut() {
            e.steps_by_initial_state.clear();
        }
        let t = informative_table(&[a], &[0, 2]);
        assert!(
            t.contains("| ours | – | – | – | 5 % · 1.00 ± 0.00 (1) · – | – |"),
            "{t}"
        );
    }

    #[test]
    fn time_to_success_is_the_first_evaluation_that_reaches_it() {
        let mut r = with_detail(
            rec("four-way", "ours", 0, 100, 0.96),
            serde_json::json!({"curves": {"episodes": [], "novelty_maps": [], "evals": [
                {"episode": 50, "success_rate": 0.5, "avg_steps": 1.0, "episodes": 50},
                {"episode": 60, "success_rate": 1.0, "avg_steps": 1.0, "episodes": 10},
                {"episode": 100, "success_rate": 0.9, "avg_steps": 1.0, "episodes": 50},
            ]}}),
        );
        r.wall_s = 30.0;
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
}
