//! The `spawn-actors` command line: a distributed training run on this host — the learner,
//! the curriculum daemon and N actor processes over shared memory — with live progress,
//! restarts, and a summary at the end. The hidden subcommands are the child processes it
//! starts (it re-executes itself), so any binary that calls [`main`] is a complete runtime.

use anyhow::{Result, bail};
use clap::{Parser, Subcommand};
use std::path::PathBuf;

/// Reset-free training with N actor processes, a learner and a curriculum daemon.
#[derive(Parser, Debug)]
#[command(name = "spawn-actors", version, about, subcommand_negates_reqs = true)]
struct Cli {
    #[command(subcommand)]
    role: Option<Role>,
    /// Actor processes.
    #[arg(short = 'n', long = "actors", default_value_t = 8)]
    n: u16,
    /// Task (detour, three-way, four-way, five-way, roundabout).
    #[arg(long, required_unless_present = "resume")]
    task: Option<sim::Task>,
    /// Method (random, oracle, ours-wo-curr, ours; lnt runs only in `actor local` and
    /// `reproduce`).
    #[arg(long)]
    method: Option<crate::Method>,
    /// Episodes over all actors.
    #[arg(long, default_value_t = 600)]
    episodes: u64,
    /// Base seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Run folder (summary.json, metrics.jsonl, episode logs, checkpoints, logs/).
    #[arg(long)]
    out: Option<PathBuf>,
    /// A TOML file of training keys (see deploy/); unknown keys are refused.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Benchmark: the learner only receives (no training); actors drive randomly and render
    /// every BEV, for `--steps` forward steps over all actors.
    #[arg(long)]
    ingest_only: bool,
    /// Forward steps over all actors (with --ingest-only).
    #[arg(long, default_value_t = 0)]
    steps: u64,
    /// Let the transport drop (and count) what the learner has no room for, instead of
    /// throttling actors.
    #[arg(long)]
    lossy: bool,
    /// Continue the run already in --out (its manifest; the learner from its checkpoint).
    #[arg(long)]
    resume: bool,
    /// Print the result as one JSON object (no terminal progress).
    #[arg(long)]
    json: bool,
}

#[derive(Subcommand, Debug)]
enum Role {
    /// (child) The learner process.
    #[command(hide = true)]
    Learner {
        #[arg(long)]
        manifest: PathBuf,
        #[arg(long)]
        resume: bool,
    },
    /// (child) The curriculum daemon.
    #[command(hide = true)]
    Curriculum {
        #[arg(long)]
        manifest: PathBuf,
    },
    /// (child) One actor process.
    #[command(hide = true)]
    Actor {
        #[arg(long)]
        manifest: PathBuf,
        #[arg(long)]
        id: u16,
        #[arg(long, default_value_t = 1)]
        incarnation: u16,
    },
}

/// Parses the command line, runs, and exits (2 on bad input or failure, 130 when
/// interrupted).
pub fn main() {
    iceoryx2::prelude::set_log_level(iceoryx2::prelude::LogLevel::Error);
    let cli: Cli = crate::cli::parse_or_exit("spawn-actors");
    match run(cli) {
        Ok(code) => std::process::exit(code),
        Err(e) => {
            eprintln!("spawn-actors: {e:#}");
            std::process::exit(2);
        }
    }
}

fn run(cli: Cli) -> Result<i32> {
    use crate::runtime::{self, RunSpec};
    if let Some(role) = cli.role {
        match role {
            Role::Learner { manifest, resume } => {
                runtime::run_learner(&RunSpec::load(&manifest)?, resume)?;
            }
            Role::Curriculum { manifest } => {
                runtime::run_curriculum(&RunSpec::load(&manifest)?)?;
            }
            Role::Actor {
                manifest,
                id,
                incarnation,
            } => {
                runtime::run_actor(&RunSpec::load(&manifest)?, id, incarnation)?;
            }
        }
        return Ok(0);
    }
    let resumed = match (&cli.out, cli.resume) {
        (Some(out), true) => Some(RunSpec::load(&out.join(runtime::spec::MANIFEST))?),
        (None, true) => bail!("--resume needs --out (the folder of the run to continue)"),
        _ => None,
    };
    let Some(task) = cli.task.or(resumed.as_ref().map(|s| s.task)) else {
        bail!("--task is required");
    };
    let method = match (cli.method, cli.ingest_only, &resumed) {
        (Some(m), _, _) => m,
        (None, _, Some(s)) => s.method,
        (None, true, None) => crate::Method::Random,
        (None, false, None) => {
            bail!("--method is required (random, oracle, ours-wo-curr, ours, ours-uniform)")
        }
    };
    if method == crate::Method::Lnt {
        bail!(
            "the distributed runtime does not run lnt (its reset agent lives in-process): use `actor local` or `reproduce`"
        );
    }
    let mut config = match &cli.config {
        Some(p) => crate::cli::load_config(p)?,
        None => crate::LocalConfig::default(),
    };
    if cli.lossy {
        config.runtime.lossless = false;
    }
    let (out, scratch) = match (&cli.out, cli.ingest_only) {
        (Some(o), _) => (o.clone(), false),
        (None, true) => (
            std::env::temp_dir().join(format!("spawn-actors-ingest-{}", std::process::id())),
            true,
        ),
        (None, false) => bail!("--out is required (the run folder)"),
    };
    let opts = runtime::SpawnOptions {
        actors: cli.n,
        task,
        method,
        episodes: cli.episodes,
        steps: cli.steps,
        seed: cli.seed,
        out: out.clone(),
        config,
        ingest_only: cli.ingest_only,
        resume: cli.resume,
        quiet: cli.json,
        exe: std::env::current_exe()?,
    };
    let spec = runtime::prepare(&opts)?;
    let summary = runtime::spawn_actors(&opts, &spec);
    let summary = match summary {
        Ok(s) => s,
        Err(e) => bail!("{e} (run folder {})", out.display()),
    };
    if cli.ingest_only {
        let r = runtime::ingest_result(&spec, &summary)?;
        if cli.json {
            println!("{}", serde_json::to_string(&r)?);
        } else {
            println!(
                "ingest-only, {} actors: {} env steps at {:.0} steps/s, {} dropped",
                r.n, r.env_steps, r.env_steps_per_s, r.dropped_samples
            );
        }
        if scratch {
            let _ = std::fs::remove_dir_all(&out);
        }
    } else if cli.json {
        println!("{}", serde_json::to_string(&summary)?);
    } else {
        eprintln!();
        println!(
            "{} on {} with {} actors: {} episodes, {} manual resets, success rate {}, {:.0} s ({})",
            summary.method,
            summary.task,
            summary.n,
            summary.episodes,
            summary.manual_resets,
            summary
                .success_rate
                .map_or("n/a".to_owned(), |s| format!("{s:.2}")),
            summary.wall_s,
            out.join("summary.json").display()
        );
    }
    Ok(if summary.interrupted { 130 } else { 0 })
}
