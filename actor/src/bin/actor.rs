//! `actor`: runs the training loop. `actor local` trains one method on one task in this
//! process (learner and curriculum in the same address space) and writes a summary.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use av_cli::bad_input;
use clap::{Parser, Subcommand};

/// Reset-free training of a driving policy.
#[derive(Parser, Debug)]
#[command(name = "actor", version, about)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand, Debug)]
enum Cmd {
    /// Train one method on one task in this process, then evaluate.
    Local {
        #[arg(long)]
        task: sim::Task,
        #[arg(long)]
        method: actor::Method,
        #[arg(long, default_value_t = 50, value_parser = clap::value_parser!(u64).range(1..))]
        episodes: u64,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// A TOML file of `LocalConfig` keys (unknown keys are refused).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Folder for `summary.json` and `episodes.jsonl` (refused if it already holds a run).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Print the summary as one JSON object.
        #[arg(long)]
        json: bool,
    },
}

fn main() -> ExitCode {
    av_cli::main("actor", run)
}

fn run(cli: Cli) -> Result<ExitCode> {
    let Cmd::Local {
        task,
        method,
        episodes,
        seed,
        config,
        out,
        json,
    } = cli.cmd;
    let cfg = match &config {
        Some(p) => actor::LocalConfig::from_file(p).map_err(bad_input)?,
        None => actor::LocalConfig::default(),
    };
    cfg.check_run(actor::MethodStrategies::strategies(method))
        .map_err(bad_input)?;
    let mut log = match &out {
        Some(dir) => {
            // A folder that already holds a run (local or distributed) is never overwritten.
            if let Some(f) = ["episodes.jsonl", "summary.json", "manifest.json"]
                .iter()
                .find(|f| dir.join(f).exists())
            {
                return Err(bad_input(format!(
                    "{} already holds a run ({f}); choose another --out",
                    dir.display()
                )));
            }
            let f = std::fs::create_dir_all(dir)
                .and_then(|()| std::fs::File::create(dir.join("episodes.jsonl")))
                .with_context(|| format!("cannot write into {}", dir.display()))
                .map_err(bad_input)?;
            Some(std::io::BufWriter::new(f))
        }
        None => None,
    };
    let t0 = std::time::Instant::now();
    let mut io_err = None;
    let summary = actor::train_local(task, method, episodes, seed, &cfg, |c| {
        if let Some(w) = log.as_mut() {
            use std::io::Write;
            let line = proto::LocalEpisodeLine {
                episode: c.episodes,
                manual_resets: c.manual_resets,
                aborts: c.aborts,
                forward_steps: c.forward_steps,
                reset_steps: c.reset_steps,
                wall_s: t0.elapsed().as_secs_f64(),
            };
            let text = serde_json::to_string(&line).map_err(std::io::Error::other);
            if let Err(e) = text
                .and_then(|t| writeln!(w, "{t}"))
                .and_then(|()| w.flush())
            {
                io_err.get_or_insert(e);
            }
        }
        if !json {
            eprint!(
                "\repisode {:>5}  manual resets {:>5}  aborts {:>5}  steps {:>8}  {:.0} s ",
                c.episodes,
                c.manual_resets,
                c.aborts,
                c.forward_steps + c.reset_steps,
                t0.elapsed().as_secs_f64()
            );
        }
    })?;
    if let Some(e) = io_err {
        bail!("writing episodes.jsonl: {e}");
    }
    let summary = actor::LocalSummary {
        wall_s: Some(t0.elapsed().as_secs_f64()),
        ..summary
    };
    if let Some(dir) = &out {
        proto::json_file::write(&dir.join("summary.json"), &summary)?;
    }
    if json {
        println!("{}", serde_json::to_string(&summary)?);
    } else {
        eprintln!();
        println!(
            "{} on {}: {} episodes, {} manual resets, success rate {:.2}, avg steps {:.0}",
            summary.method,
            summary.task,
            summary.counters.episodes,
            summary.counters.manual_resets,
            summary.success_rate,
            summary.avg_steps
        );
    }
    Ok(ExitCode::SUCCESS)
}
