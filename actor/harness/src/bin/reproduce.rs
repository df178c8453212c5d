//! `reproduce`: runs the (task, method, seed) training runs that are missing under `--out`,
//! then rebuilds `OUT/table.md` (Table II) from every run on disk.

use std::process::ExitCode;

use anyhow::{Context, Result};
use av_cli::bad_input;
use clap::Parser;
use std::path::PathBuf;

/// Reproduce the paper's Table II.
#[derive(Parser, Debug)]
#[command(name = "reproduce", version, about)]
struct Cli {
    /// `all` or a comma-separated list of tasks.
    #[arg(long, default_value = "all")]
    tasks: String,
    /// `all` or a comma-separated list of methods.
    #[arg(long, default_value = "all")]
    methods: String,
    /// Seeds per (task, method): 0..N.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u64).range(1..))]
    seeds: u64,
    /// Training profile: `cpu`, `paper` or `ablation` (read from
    /// `<config-dir>/profile-<name>.toml`).
    #[arg(long, default_value = "cpu")]
    profile: String,
    /// Folder of the profile files.
    #[arg(long, default_value = "deploy")]
    config_dir: PathBuf,
    /// Episodes per run (default: the paper's 600, 500 for the roundabout).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    episodes: Option<u64>,
    /// Output folder (`runs/`, `table.md`, `figures/`).
    #[arg(long, default_value = "results")]
    out: PathBuf,
    /// Only rebuild `table.md` and the figures from the runs on disk; train nothing.
    #[arg(long)]
    table_only: bool,
    /// Runs trained at once (one thread each); wall-clock per run is recorded with it.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=64))]
    jobs: u64,
}

fn list<T>(s: &str, all: &[T]) -> Result<Vec<T>>
where
    T: Copy + std::str::FromStr,
    T::Err: std::fmt::Display,
{
    if s == "all" {
        return Ok(all.to_vec());
    }
    s.split(',')
        .map(|x| x.trim().parse::<T>().map_err(|e| bad_input(e.to_string())))
        .collect()
}

fn main() -> ExitCode {
    av_cli::main("reproduce", run)
}

fn run(cli: Cli) -> Result<ExitCode> {
    let tasks = list(&cli.tasks, &proto::Task::ALL)?;
    let methods = list(&cli.methods, &actor::Method::ALL)?;
    let path = cli.config_dir.join(format!("profile-{}.toml", cli.profile));
    if !path.is_file() {
        return Err(bad_input(format!(
            "unknown profile '{}' (no {}; deploy/ has cpu, paper and ablation)",
            cli.profile,
            path.display()
        )));
    }
    let cfg = actor::LocalConfig::from_file(&path).map_err(bad_input)?;
    cfg.validate().map_err(bad_input)?;
    let t0 = std::time::Instant::now();
    let clock = || t0.elapsed().as_secs_f64();
    let plan = harness::reproduce::Plan {
        out: &cli.out,
        tasks: &tasks,
        methods: &methods,
        seeds: cli.seeds,
        profile: &cli.profile,
        cfg: &cfg,
        episodes: cli.episodes,
        jobs: usize::try_from(cli.jobs).unwrap_or(1),
    };
    let records = if cli.table_only {
        Vec::new()
    } else {
        harness::reproduce::run_missing(&plan, &clock, &|r, cached| {
            let how = if cached { "kept" } else { "ran " };
            eprintln!(
                "{how} {:>10} {:>12} seed {}: MR {:>4}  SR {:.2}  AS {:>6.1}  {:>6.0} s",
                r.task, r.method, r.seed, r.manual_resets, r.success_rate, r.avg_steps, r.wall_s
            );
        })?
    };
    // The table covers every run on disk trained under these settings, not only those
    // requested now; runs of another profile or of older settings are left out.
    let (all, other) = harness::reproduce::stored_runs(&plan)?;
    if other > 0 {
        eprintln!(
            "{other} run file(s) under {} are of another profile, older settings or another budget: not in the table",
            cli.out.join("runs").display()
        );
    }
    // The ablation's initial states are not Table II's: no paper value beside its runs.
    let paper_reference = cfg.env.non_informative.is_empty();
    let mut table = harness::tables::table(&all, &cli.profile, paper_reference);
    table.push('\n');
    table.push_str(&harness::tables::success_steps_table(&all));
    if !paper_reference {
        table.push('\n');
        table.push_str(&harness::tables::informative_table(
            &all,
            &cfg.env.non_informative,
        ));
    }
    table.push('\n');
    table.push_str(&harness::tables::time_table(&all, 0.85));
    table.push('\n');
    table.push_str(&harness::tables::run_table(&all));
    table.push('\n');
    table.push_str(&harness::tables::frontier_table(&all));
    let tpath = cli.out.join("table.md");
    std::fs::write(&tpath, &table).with_context(|| format!("cannot write {}", tpath.display()))?;
    let figs = harness::figures::write_all(&all, &cli.out.join("figures"))?;
    println!(
        "{} runs requested, {} on disk; wrote {} and {} figures in {}",
        records.len(),
        all.len(),
        tpath.display(),
        figs.len(),
        cli.out.join("figures").display()
    );
    Ok(ExitCode::SUCCESS)
}
