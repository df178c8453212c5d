//! `learner-bench`: SAC update throughput, RND predictor updates and policy latency at the
//! shapes of Table I and of the cpu profile (`--json` for machines).

use clap::Parser;
use learner::bench::{BenchOptions, SHAPES, run};

/// Measures the learner's hot paths.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Cli {
    /// Print one JSON object (`{"statistic": "median", "table1": {...}, "cpu": {...}}`)
    /// instead of text.
    #[arg(long)]
    json: bool,
    /// Measure only this profile's shapes (`table1` or `cpu`; default: both).
    #[arg(long)]
    profile: Option<String>,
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
        let shapes: Vec<_> = SHAPES
            .into_iter()
            .filter(|s| cli.profile.as_deref().is_none_or(|p| p == s.profile))
            .collect();
        if shapes.is_empty() {
            return Err(av_cli::bad_input("--profile must be table1 or cpu"));
        }
        if cli.reps == 0 || cli.updates == 0 || cli.obs == 0 || cli.bev_channels == 0 {
            return Err(av_cli::bad_input(
                "--reps, --updates, --obs and --bev-channels must be at least 1",
            ));
        }
        let mut json = serde_json::Map::new();
        json.insert("statistic".into(), "median".into());
        for shapes in shapes {
            let opts = BenchOptions {
                obs: cli.obs,
                shapes,
                reps: cli.reps,
                updates_per_rep: cli.updates,
                bev_channels: cli.bev_channels,
                ..BenchOptions::default()
            };
            let r = run(&opts)?;
            if cli.json {
                json.insert(shapes.profile.into(), serde_json::to_value(&r)?);
            } else {
                let s = &r.shapes;
                println!(
                    "profile {} (hidden {}, batch {}; RND batch {}, {} thread(s)), medians:\n  SAC updates/s: {:.1} (1 thread), {:.1} (2 threads); policy batch-1: {:.1} us\n  RND predictor updates/s ({} channels): {:.1} (targets cached), {:.1} (normaliser moving)",
                    s.profile,
                    s.hidden,
                    s.batch,
                    s.rnd.batch,
                    s.rnd.threads,
                    r.sac_updates_per_s_t1,
                    r.sac_updates_per_s_t2,
                    r.policy_infer_us_b1,
                    r.rnd_bev_channels,
                    r.rnd_updates_per_s,
                    r.rnd_updates_per_s_moving_normaliser,
                );
            }
        }
        if cli.json {
            println!("{}", serde_json::Value::Object(json));
        }
        Ok(std::process::ExitCode::SUCCESS)
    })
}
