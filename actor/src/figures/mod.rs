//! The paper's figures from the runs on disk (`reproduce` rebuilds them with the table):
//! forward-step ratio over training (Fig. 5), novelty of probe states across the map at
//! several points in training (Fig. 4), average-steps learning curves (Fig. 6) and
//! initial-state visitation (Fig. 7). Mean lines with shaded ±std over seeds.

/// The raster plotter.
pub mod plot;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use plot::{Canvas, PALETTE, Rect, Series};
use sim::Task;

use crate::curves::Curves;
use crate::error::ActorError;
use crate::reproduce::RunRecord;

const PANEL_W: i32 = 600;
const PANEL_H: i32 = 400;

fn curves(r: &RunRecord) -> Option<Curves> {
    serde_json::from_value(r.detail.get("curves")?.clone()).ok()
}

/// Runs grouped by (task, method), with their curves, in a fixed method order.
fn grouped(records: &[RunRecord]) -> Grouped {
    let mut m: Grouped = BTreeMap::new();
    for r in records {
        if let Some(c) = curves(r) {
            m.entry((r.task.clone(), r.method.clone()))
                .or_default()
                .push(c);
        }
    }
    m
}

fn color_of(method: &str) -> plot::Rgb {
    let order = [
        "random",
        "oracle",
        "lnt",
        "ours-wo-curr",
        "ours",
        "ours-uniform",
    ];
    PALETTE[order.iter().position(|m| *m == method).unwrap_or(5) % PALETTE.len()]
}

/// Mean and std over seeds, per index, of equally long series (truncated to the shortest).
fn mean_std(runs: &[Vec<f64>]) -> (Vec<f64>, Vec<f64>) {
    let n = runs.iter().map(Vec::len).min().unwrap_or(0);
    let (mut mean, mut std) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for k in 0..n {
        let v: Vec<f64> = runs.iter().map(|r| r[k]).collect();
        let m = v.iter().sum::<f64>() / v.len() as f64;
        let var = if v.len() > 1 {
            v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (v.len() - 1) as f64
        } else {
            0.0
        };
        mean.push(m);
        std.push(var.sqrt());
    }
    (mean, std)
}

/// Centred moving average over `w` points.
fn smooth(v: &[f64], w: usize) -> Vec<f64> {
    let h = w / 2;
    (0..v.len())
        .map(|i| {
            let (a, b) = (i.saturating_sub(h), (i + h + 1).min(v.len()));
            v[a..b].iter().sum::<f64>() / (b - a) as f64
        })
        .collect()
}

fn grid(n: usize) -> (Canvas, Vec<Rect>) {
    let cols = n.clamp(1, 3) as i32;
    let rows = n.div_ceil(3).max(1) as i32;
    let c = Canvas::new((cols * PANEL_W) as u32, (rows * PANEL_H) as u32);
    let rects = (0..n as i32)
        .map(|k| Rect {
            x: (k % 3) * PANEL_W,
            y: (k / 3) * PANEL_H,
            w: PANEL_W,
            h: PANEL_H,
        })
        .collect();
    (c, rects)
}

fn empty(c: &mut Canvas, r: Rect, title: &str) {
    c.text(r.x + 20, r.y + 10, title, [0, 0, 0], 2);
    c.text(
        r.x + 20,
        r.y + r.h / 2,
        "no runs with curves yet",
        [120, 120, 120],
        2,
    );
}

type Grouped = BTreeMap<(String, String), Vec<Curves>>;

/// One panel per task: `item(method, runs)` turns the runs of each (task, method) kept by
/// `keep` into something to draw (`None`: nothing), `draw` draws a panel's items; a panel
/// without items says so.
fn per_task<T>(
    g: &Grouped,
    out: &Path,
    file: &str,
    what: &str,
    keep: impl Fn(&str) -> bool,
    item: impl Fn(&str, &[Curves]) -> Option<T>,
    draw: impl Fn(&mut Canvas, Rect, &str, &[T]),
) -> Result<PathBuf, ActorError> {
    let (mut c, rects) = grid(Task::ALL.len());
    for (t, r) in Task::ALL.iter().zip(rects) {
        let items: Vec<T> = g
            .iter()
            .filter(|((task, m), _)| task == t.name() && keep(m))
            .filter_map(|((_, m), runs)| item(m, runs))
            .collect();
        let title = format!("{}: {what}", t.name());
        if items.is_empty() {
            empty(&mut c, r, &title);
        } else {
            draw(&mut c, r, &title, &items);
        }
    }
    let p = out.join(file);
    c.save_png(&p)?;
    Ok(p)
}

fn label(method: &str, runs: &[Curves]) -> String {
    format!("{method} (n={})", runs.len())
}

/// Fig. 5: share of forward-policy steps per episode (smoothed over 25 episodes).
fn forward_ratio(g: &Grouped, out: &Path) -> Result<PathBuf, ActorError> {
    per_task(
        g,
        out,
        "forward_step_ratio.png",
        "forward-step ratio",
        |m| !matches!(m, "random" | "oracle"),
        |method, runs| {
            let per: Vec<Vec<f64>> = runs
                .iter()
                .map(|c| {
                    let raw: Vec<f64> = c
                        .episodes
                        .iter()
                        .map(|e| f64::from(e.fwd) / f64::from((e.fwd + e.rst).max(1)))
                        .collect();
                    smooth(&raw, 25)
                })
                .collect();
            let (mean, std) = mean_std(&per);
            Some(Series {
                label: label(method, runs),
                color: color_of(method),
                x: (1..=mean.len()).map(|k| k as f64).collect(),
                mean,
                std: Some(std),
            })
        },
        |c, r, title, series| {
            let y = Some((0.0, 1.0));
            plot::line_chart(c, r, title, "episode", "forward / all steps", series, y);
        },
    )
}

/// Fig. 6: average steps of the periodic evaluations.
fn as_curves(g: &Grouped, out: &Path) -> Result<PathBuf, ActorError> {
    per_task(
        g,
        out,
        "as_curves.png",
        "evaluation AS",
        |m| m != "random",
        |method, runs| {
            let per: Vec<Vec<f64>> = runs
                .iter()
                .map(|c| c.evals.iter().map(|e| e.avg_steps).collect())
                .collect();
            let xs: Vec<f64> = runs
                .first()
                .map(|c| c.evals.iter().map(|e| e.episode as f64).collect())
                .unwrap_or_default();
            let (mean, std) = mean_std(&per);
            (mean.len() >= 2).then(|| Series {
                label: label(method, runs),
                color: color_of(method),
                x: xs[..mean.len()].to_vec(),
                mean,
                std: Some(std),
            })
        },
        |c, r, title, series| {
            plot::line_chart(
                c,
                r,
                title,
                "training episode",
                "average steps",
                series,
                None,
            );
        },
    )
}

/// Fig. 7: share of episodes started from each initial state in the second half of
/// training, for the methods with a way back.
fn visitation(g: &Grouped, out: &Path) -> Result<PathBuf, ActorError> {
    per_task(
        g,
        out,
        "initial_state_visits.png",
        "initial states, 2nd half",
        |m| matches!(m, "ours" | "ours-uniform" | "ours-wo-curr"),
        |method, runs| {
            let n = runs
                .iter()
                .flat_map(|c| c.episodes.iter().map(|e| usize::from(e.i) + 1))
                .max()?;
            let shares: Vec<Vec<f64>> = runs
                .iter()
                .map(|c| {
                    let half = &c.episodes[c.episodes.len() / 2..];
                    let mut v = vec![0.0; n];
                    for e in half {
                        if let Some(x) = v.get_mut(usize::from(e.i)) {
                            *x += 1.0 / half.len().max(1) as f64;
                        }
                    }
                    v
                })
                .collect();
            let (mean, std) = mean_std(&shares);
            Some((label(method, runs), color_of(method), mean, Some(std)))
        },
        |c, r, title, series: &[plot::BarSeries]| {
            let n = series.iter().map(|s| s.2.len()).max().unwrap_or(0);
            let mut series = series.to_vec();
            for s in &mut series {
                s.2.resize(n, 0.0);
                if let Some(e) = s.3.as_mut() {
                    e.resize(n, 0.0);
                }
            }
            let cats: Vec<String> = (0..n).map(|i| i.to_string()).collect();
            plot::bars(
                c,
                r,
                title,
                "initial state",
                "share of episodes",
                &cats,
                &series,
            );
        },
    )
}

/// Fig. 4: novelty of the rule-based agent's states across the map, per task, for the first
/// `ours` run that recorded maps.
fn novelty_maps(records: &[RunRecord], out: &Path) -> Result<Vec<PathBuf>, ActorError> {
    let mut written = Vec::new();
    for t in Task::ALL {
        let Some(cv) = records
            .iter()
            .filter(|r| r.task == t.name() && r.method == "ours")
            .filter_map(curves)
            .find(|c| !c.novelty_maps.is_empty())
        else {
            continue;
        };
        let maps = &cv.novelty_maps;
        let mut all: Vec<f32> = maps
            .iter()
            .flat_map(|m| m.points.iter().map(|p| p.2))
            .collect();
        all.sort_by(f32::total_cmp);
        let hi = all
            .get(all.len() * 95 / 100)
            .copied()
            .unwrap_or(1.0)
            .max(1e-3);
        let n = maps.len() as i32;
        let mut c = Canvas::new((n * PANEL_W + 120) as u32, PANEL_H as u32);
        for (k, m) in maps.iter().enumerate() {
            let r = Rect {
                x: k as i32 * PANEL_W,
                y: 0,
                w: PANEL_W,
                h: PANEL_H,
            };
            plot::scatter_map(
                &mut c,
                r,
                &format!("{}: after episode {}", t.name(), m.episode),
                &m.points,
                (0.0, hi),
            );
        }
        plot::colorbar(
            &mut c,
            Rect {
                x: n * PANEL_W,
                y: 0,
                w: 120,
                h: PANEL_H,
            },
            "novelty (calibrated)",
            (0.0, hi),
        );
        let p = out.join(format!("novelty_map_{}.png", t.name()));
        c.save_png(&p)?;
        written.push(p);
    }
    Ok(written)
}

/// Writes every figure into `out` and returns the files.
pub fn write_all(records: &[RunRecord], out: &Path) -> Result<Vec<PathBuf>, ActorError> {
    std::fs::create_dir_all(out).map_err(|e| ActorError::Io(format!("{}: {e}", out.display())))?;
    let g = grouped(records);
    let mut v = vec![
        forward_ratio(&g, out)?,
        as_curves(&g, out)?,
        visitation(&g, out)?,
    ];
    v.extend(novelty_maps(records, out)?);
    Ok(v)
}
