//! `learner-bench`: SAC update throughput and policy latency (`--json` for machines).

use clap::Parser;
use learner::bench::{BenchOptions, run};

/// Measures the learner's hot paths.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Cli {
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
    /// Policy observation length.
    #[arg(long, default_value_t = 128)]
    obs: usize,
    /// Repetitions (medians are reported).
    #[arg(long, default_value_t = 7)]
    reps: usize,
    /// SAC updates per repetition.
    #[arg(long, default_value_t = 10)]
    updates: usize,
    /// BEV channels for the RND predictor measurement.
    #[arg(long, default_value_t = 4)]
    bev_channels: usize,
}

fn main() -> std::process::ExitCode {
    av_cli::main("learner-bench", |cli: Cli| {
        let opts = BenchOptions {
            obs: cli.obs,
            reps: cli.reps,
            updates_per_rep: cli.updates,
            bev_channels: cli.bev_channels,
            ..BenchOptions::default()
        };
        let r = run(&opts)?;
        if cli.json {
            println!("{}", serde_json::to_string(&r)?);
        } else {
            println!(
                "SAC updates/s: {:.1} (1 thread), {:.1} (2 threads); policy batch-1: {:.1} us; RND predictor updates/s: {:.1} ({} channels, 2 threads)",
                r.sac_updates_per_s_t1,
                r.sac_updates_per_s_t2,
                r.policy_infer_us_b1,
                r.rnd_updates_per_s,
                r.rnd_bev_channels
            );
        }
        Ok(std::process::ExitCode::SUCCESS)
    })
}
