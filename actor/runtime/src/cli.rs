//! The `spawn-actors` command line: a distributed training run on this host — the learner,
//! the curriculum daemon and N actor processes over shared memory — with live progress,
//! restarts, and a summary at the end. The hidden subcommands are the child processes it
//! starts (it re-executes itself), so any binary that calls `main` is a complete runtime.

use std::process::ExitCode;

use anyhow::{Context, Result};
use av_cli::bad_input;
use clap::{Parser, Subcommand};
use proto::RunKind;
use std::path::PathBuf;

/// Reset-free training with N actor processes, a learner and a curriculum daemon.
#[derive(Parser, Debug)]
#[command(name = "spawn-actors", version, about, subcommand_negates_reqs = true)]
struct Cli {
    #[command(subcommand)]
    role: Option<Role>,
    /// Actor processes [default: 8].
    #[arg(short = 'n', long = "actors")]
    n: Option<u16>,
    /// Task (detour, three-way, four-way, five-way, roundabout).
    #[arg(long, required_unless_present_any = ["resume", "connect"])]
    task: Option<sim::Task>,
    /// Method (random, oracle, ours-wo-curr, ours, ours-uniform; lnt runs only in
    /// `actor local` and `reproduce`).
    #[arg(long)]
    method: Option<actor::Method>,
    /// Episodes over all actors [default: 600].
    #[arg(long)]
    episodes: Option<u64>,
    /// Base seed [default: 0].
    #[arg(long)]
    seed: Option<u64>,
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
    /// With --ingest-only: actors choose every action by the policy's inference and compute
    /// every rendered state's RND novelty, as `ours` does (untrained networks, no aborts).
    #[arg(long, requires = "ingest_only")]
    inference: bool,
    /// Forward steps over all actors (with --ingest-only).
    #[arg(long)]
    steps: Option<u64>,
    /// Let the transport drop (and count) what the learner has no room for, instead of
    /// throttling actors.
    #[arg(long)]
    lossy: bool,
    /// Continue the interrupted run in --out as its manifest says (the learner from its
    /// checkpoint); flags that would change the run are refused.
    #[arg(long)]
    resume: bool,
    /// Print the result as one JSON object (no terminal progress).
    #[arg(long)]
    json: bool,
    /// Learner host: listen for actor hosts on this endpoint (`tcp/ADDRESS:PORT`; overrides
    /// the remote config's `listen`).
    #[arg(long, value_name = "ENDPOINT", conflicts_with = "connect")]
    listen: Option<String>,
    /// Learner host: actor slots for hosts that join (after the `-n` actors of this host).
    #[arg(long, value_name = "M", requires = "listen")]
    remote_actors: Option<u16>,
    /// Actor host: join the run of the learner host at this endpoint (`tcp/HOST:PORT`) and
    /// run `-n` of its actor slots here.
    #[arg(long, value_name = "ENDPOINT", conflicts_with_all = ["task", "method", "episodes", "seed", "config", "resume", "ingest_only"])]
    connect: Option<String>,
    /// The network settings of this host (credentials, lease, grace; see deploy/remote/).
    #[arg(long, value_name = "FILE")]
    remote_config: Option<PathBuf>,
    /// Actor host: its name in the run (default: the remote config's `host`, else the
    /// system host name).
    #[arg(long, requires = "connect")]
    host: Option<String>,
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

/// Parses the command line and runs: exit status 0, 130 when interrupted by Ctrl-C, 2 for
/// bad input (nothing started), 1 for a failure of the run ([`av_cli`]'s convention).
pub fn main() -> ExitCode {
    iceoryx2::prelude::set_log_level(iceoryx2::prelude::LogLevel::Error);
    av_cli::main("spawn-actors", run)
}

fn run(cli: Cli) -> Result<ExitCode> {
    use crate::RunSpec;
    if let Some(role) = cli.role {
        match role {
            Role::Learner { manifest, resume } => {
                crate::run_learner(&RunSpec::load(&manifest)?, resume)?;
            }
            Role::Curriculum { manifest } => {
                crate::run_curriculum(&RunSpec::load(&manifest)?)?;
            }
            Role::Actor {
                manifest,
                id,
                incarnation,
            } => {
                crate::run_actor(&RunSpec::load(&manifest)?, id, incarnation)?;
            }
        }
        return Ok(ExitCode::SUCCESS);
    }
    let remote = remote_config(&cli)?;
    if let Some(endpoint) = &cli.connect {
        return join(&cli, endpoint, remote.unwrap_or_default());
    }
    let resumed = match (&cli.out, cli.resume) {
        (Some(out), true) => {
            Some(RunSpec::load(&out.join(crate::spec::MANIFEST)).map_err(bad_input)?)
        }
        (None, true) => {
            return Err(bad_input(
                "--resume needs --out (the folder of the run to continue)",
            ));
        }
        _ => None,
    };
    if let (Some(spec), Some(out)) = (&resumed, &cli.out) {
        refuse_changes(&cli)?;
        let summary = out.join("summary.json");
        if summary.is_file() {
            let s: proto::SpawnSummary = proto::json_file::read(&summary).map_err(bad_input)?;
            if !s.interrupted && s.failed.is_none() {
                return Err(bad_input(format!(
                    "{} already finished its budget of {} episodes ({}); nothing to resume",
                    out.display(),
                    spec.manifest.config.episodes,
                    summary.display()
                )));
            }
        }
    }
    let Some(task) = cli.task.or(resumed.as_ref().map(|s| s.task)) else {
        return Err(bad_input("--task is required (or --resume --out DIR)"));
    };
    let kind = match (cli.ingest_only, cli.method, &resumed) {
        (true, _, _) if cli.inference => RunKind::IngestInference,
        (true, _, _) => RunKind::IngestOnly,
        (false, Some(m), _) => RunKind::Train(m),
        (false, None, Some(s)) => s.kind,
        (false, None, None) => {
            return Err(bad_input(
                "--method is required (random, oracle, ours-wo-curr, ours, ours-uniform)",
            ));
        }
    };
    let mut config = match &cli.config {
        Some(p) => actor::LocalConfig::from_file(p).map_err(bad_input)?,
        None => actor::LocalConfig::default(),
    };
    if cli.lossy {
        config.runtime.lossless = false;
    }
    if resumed.is_none() {
        // Every value checked before a folder or a child exists (a resume runs the
        // configuration its manifest holds, checked when the run was made).
        let s = crate::spec::strategies_of(kind).map_err(bad_input)?;
        config.check_run(s).map_err(bad_input)?;
    }
    let (out, scratch) = match (&cli.out, cli.ingest_only) {
        (Some(o), _) => (o.clone(), false),
        (None, true) => (
            std::env::temp_dir().join(format!("spawn-actors-ingest-{}", std::process::id())),
            true,
        ),
        (None, false) => return Err(bad_input("--out is required (the run folder)")),
    };
    let opts = crate::SpawnOptions {
        actors: cli.n.unwrap_or(8),
        task,
        kind,
        episodes: cli.episodes.unwrap_or(600),
        steps: cli.steps.unwrap_or(0),
        seed: cli.seed.unwrap_or(0),
        out: out.clone(),
        config,
        resume: cli.resume,
        quiet: cli.json,
        exe: std::env::current_exe()?,
        remote_actors: cli.remote_actors.unwrap_or(0),
        remote: match (remote, &cli.listen) {
            (r, Some(l)) => Some(net::RemoteConfig {
                listen: vec![l.clone()],
                ..r.unwrap_or_default()
            }),
            (r, None) => r,
        },
    };
    if cli.listen.is_some() && opts.remote_actors == 0 {
        return Err(bad_input(
            "--listen needs --remote-actors M (the actor slots hosts may join)",
        ));
    }
    let (spec, _lock) = crate::prepare(&opts).map_err(bad_input)?;
    let summary = crate::spawn_actors(&opts, &spec)
        .with_context(|| format!("run folder {}", out.display()))?;
    if cli.ingest_only {
        let r = crate::ingest_result(&spec, &summary)?;
        if cli.json {
            println!("{}", serde_json::to_string(&r)?);
        } else {
            println!(
                "ingest-only{}, {} actors: {} env steps at {:.0} steps/s, {} dropped",
                if cli.inference {
                    " with inference and novelty"
                } else {
                    ""
                },
                r.n,
                r.env_steps,
                r.env_steps_per_s,
                r.dropped_samples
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
            spec.method().map_or("ingest", |m| m.name()),
            spec.task,
            summary.n,
            summary.counters.episodes,
            summary.counters.manual_resets,
            summary
                .success_rate
                .map_or("n/a".to_owned(), |s| format!("{s:.2}")),
            summary.wall_s,
            out.join("summary.json").display()
        );
    }
    Ok(if summary.interrupted {
        ExitCode::from(av_cli::INTERRUPTED)
    } else {
        ExitCode::SUCCESS
    })
}

/// The network settings named by `--remote-config`, if any (bad input when unreadable).
fn remote_config(cli: &Cli) -> Result<Option<net::RemoteConfig>> {
    cli.remote_config
        .as_ref()
        .map(|p| net::RemoteConfig::from_file(p).map_err(bad_input))
        .transpose()
}

/// `spawn-actors --connect`: this host joins a learner host's run with `-n` actors.
fn join(cli: &Cli, endpoint: &str, mut remote: net::RemoteConfig) -> Result<ExitCode> {
    remote.connect = vec![endpoint.to_owned()];
    if let Some(h) = &cli.host {
        remote.host = Some(h.clone());
    }
    remote.check(net::Side::Actors).map_err(bad_input)?;
    let Some(out) = cli.out.clone() else {
        return Err(bad_input("--connect needs --out (this host's run folder)"));
    };
    let opts = crate::bridge::actor_host::JoinOptions {
        actors: cli.n.unwrap_or(8),
        out,
        remote,
        quiet: cli.json,
        exe: std::env::current_exe()?,
    };
    let s = crate::bridge::actor_host::join_run(&opts)?;
    if cli.json {
        println!("{}", serde_json::to_string(&s)?);
    } else {
        println!(
            "{} in run {}: actor slots {:?}, {} episodes, {} transitions forwarded, {:.0} s",
            s.host, s.run_id, s.actors, s.episodes, s.forwarded, s.wall_s
        );
    }
    Ok(if crate::signals::stop_requested() {
        ExitCode::from(av_cli::INTERRUPTED)
    } else {
        ExitCode::SUCCESS
    })
}

/// A resumed run is the run its manifest describes: a flag that would change it is refused
/// (all of them named) rather than silently ignored.
fn refuse_changes(cli: &Cli) -> Result<()> {
    let given: Vec<&str> = [
        ("--task", cli.task.is_some()),
        ("--method", cli.method.is_some()),
        ("-n", cli.n.is_some()),
        ("--episodes", cli.episodes.is_some()),
        ("--seed", cli.seed.is_some()),
        ("--config", cli.config.is_some()),
        ("--ingest-only", cli.ingest_only),
        ("--inference", cli.inference),
        ("--steps", cli.steps.is_some()),
        ("--lossy", cli.lossy),
    ]
    .into_iter()
    .filter_map(|(flag, set)| set.then_some(flag))
    .collect();
    if given.is_empty() {
        return Ok(());
    }
    Err(bad_input(format!(
        "--resume continues the run as its manifest says; {} would change it (start a new run \
         in another --out instead)",
        given.join(", ")
    )))
}
