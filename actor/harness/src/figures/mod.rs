//! The paper's figures from the runs on disk (`reproduce` rebuilds them with the table):
//! forward-step ratio over training (Fig. 5), novelty of probe states across the map at
//! several points in training (Fig. 4), average-steps learning curves (Fig. 6) and
//! initial-state visitation (Fig. 7). Mean lines with shaded ±std over seeds.

/// The raster plotter.
pub mod plot;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use actor::method::{Driver, NextInitialState, WayBack};
use actor::{Method, MethodStrategies};
use plot::{Canvas, PALETTE, Rect, Series};
use proto::{Curves, RunRecord, Task};

use crate::error::HarnessError;
use crate::stats::mean_std;

const PANEL_W: i32 = 600;
const PANEL_H: i32 = 400;

/// A run's curves (the first runs recorded none).
fn curves(r: &RunRecord) -> Option<&Curves> {
    let c = &r.detail.curves;
    (!c.episodes.is_empty() || !c.evals.is_empty()).then_some(c)
}

/// Runs with curves grouped by (task, method), in the order of their names (the order
/// series are drawn and listed in).
fn grouped(records: &[RunRecord]) -> Grouped<'_> {
    let mut m: Grouped<'_> = BTreeMap::new();
    for r in records {
        if let Some(c) = curves(r) {
            m.entry((r.task.name(), r.method.name()))
                .or_insert_with(|| (r.task, r.method, Vec::new()))
                .2
                .push(c);
        }
    }
    m
}

/// A method's colour: its place in Table II's rows, then the ablations.
fn color_of(method: Method) -> plot::Rgb {
    let k = Method::ALL
        .into_iter()
        .chain(Method::ABLATIONS)
        .position(|m| m == method)
        .unwrap_or(5);
    PALETTE[k % PALETTE.len()]
}

/// Mean and std over seeds, per index, of equally long series (truncated to the shortest).
fn mean_std_per_index(runs: &[Vec<f64>]) -> (Vec<f64>, Vec<f64>) {
    let n = runs.iter().map(Vec::len).min().unwrap_or(0);
    (0..n)
        .map(|k| mean_std(&runs.iter().map(|r| r[k]).collect::<Vec<_>>()))
        .unzip()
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

type Grouped<'a> = BTreeMap<(&'static str, &'static str), (Task, Method, Vec<&'a Curves>)>;

/// One panel per task: `item(method, runs)` turns the runs of each (task, method) kept by
/// `keep` into something to draw (`None`: nothing), `draw` draws a panel's items; a panel
/// without items says so.
fn per_task<T>(
    g: &Grouped<'_>,
    out: &Path,
    file: &str,
    what: &str,
    keep: impl Fn(Method) -> bool,
    item: impl Fn(Method, &[&Curves]) -> Option<T>,
    draw: impl Fn(&mut Canvas, Rect, &str, &[T]),
) -> Result<PathBuf, HarnessError> {
    let (mut c, rects) = grid(Task::ALL.len());
    for (t, r) in Task::ALL.iter().zip(rects) {
        let items: Vec<T> = g
            .values()
            .filter(|(task, m, _)| task == t && keep(*m))
            .filter_map(|(_, m, runs)| item(*m, runs))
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

fn label(method: Method, runs: &[&Curves]) -> String {
    format!("{method} (n={})", runs.len())
}

/// Fig. 5: share of forward-policy steps per episode (smoothed over 25 episodes).
/// Methods that drive back (every episode of the others is a teleport: a ratio of 1).
fn forward_ratio(g: &Grouped<'_>, out: &Path) -> Result<PathBuf, HarnessError> {
    per_task(
        g,
        out,
        "forward_step_ratio.png",
        "forward-step ratio",
        |m| m.strategies().way_back != WayBack::Teleport,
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
            let (mean, std) = mean_std_per_index(&per);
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
/// Methods that learn a forward policy.
fn as_curves(g: &Grouped<'_>, out: &Path) -> Result<PathBuf, HarnessError> {
    per_task(
        g,
        out,
        "as_curves.png",
        "evaluation AS",
        |m| m.strategies().driver != Driver::Random,
        |method, runs| {
            let per: Vec<Vec<f64>> = runs
                .iter()
                .map(|c| c.evals.iter().map(|e| e.avg_steps).collect())
                .collect();
            let xs: Vec<f64> = runs
                .first()
                .map(|c| c.evals.iter().map(|e| e.episode as f64).collect())
                .unwrap_or_default();
            let (mean, std) = mean_std_per_index(&per);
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
fn visitation(g: &Grouped<'_>, out: &Path) -> Result<PathBuf, HarnessError> {
    per_task(
        g,
        out,
        "initial_state_visits.png",
        "initial states, 2nd half",
        |m| m.strategies().way_back == WayBack::RuleBased,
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
            let (mean, std) = mean_std_per_index(&shares);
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
/// run that recorded maps of a method drawing from the informative set (`ours`).
fn novelty_maps(records: &[RunRecord], out: &Path) -> Result<Vec<PathBuf>, HarnessError> {
    let mut written = Vec::new();
    for t in Task::ALL {
        let Some(cv) = records
            .iter()
            .filter(|r| r.task == t && r.method.strategies().next == NextInitialState::Informative)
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
pub fn write_all(records: &[RunRecord], out: &Path) -> Result<Vec<PathBuf>, HarnessError> {
    std::fs::create_dir_all(out).map_err(HarnessError::io("create", out))?;
    let g = grouped(records);
    let mut v = vec![
        forward_ratio(&g, out)?,
        as_curves(&g, out)?,
        visitation(&g, out)?,
    ];
    v.extend(novelty_maps(records, out)?);
    Ok(v)
}
