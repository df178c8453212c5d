//! `novelty-bench`: throughput of RND training and inference (see the crate README).

use clap::Parser;

#[global_allocator]
static ALLOC: novelty::bench::CountingAlloc = novelty::bench::CountingAlloc;

/// Measure RND predictor updates/s (targets cached, and with the normaliser still moving) and
/// novelty inference cost, at the shapes of Table I and of the cpu profile.
#[derive(Debug, Parser)]
#[command(version)]
struct Cli {
    /// Print one JSON object (`{"statistic": "median", "table1": {...}, "cpu": {...}}`)
    /// instead of tables.
    #[arg(long)]
    json: bool,
    /// Measure only this profile's shapes (`table1` or `cpu`; default: both).
    #[arg(long)]
    profile: Option<String>,
    /// Threads for training and batched inference instead of the profile's.
    #[arg(long)]
    threads: Option<usize>,
    /// Timed predictor updates per channel count (median reported).
    #[arg(long, default_value_t = 15)]
    updates: usize,
    /// Timed single-state inferences (median reported).
    #[arg(long, default_value_t = 300)]
    infer_reps: usize,
    /// Timed batch-256 inferences (median reported).
    #[arg(long, default_value_t = 15)]
    batch_reps: usize,
    /// States per inference chunk and thread.
    #[arg(long, default_value_t = novelty::RndConfig::default().infer_chunk)]
    infer_chunk: usize,
}

fn main() -> std::process::ExitCode {
    ALLOC.enable();
    av_cli::main("novelty-bench", |cli: Cli| {
        let shapes: Vec<_> = novelty::bench::SHAPES
            .into_iter()
            .filter(|s| cli.profile.as_deref().is_none_or(|p| p == s.profile))
            .map(|s| novelty::bench::RndShapes {
                threads: cli.threads.unwrap_or(s.threads),
                ..s
            })
            .collect();
        if shapes.is_empty() {
            return Err(av_cli::bad_input("--profile must be table1 or cpu"));
        }
        if shapes.iter().any(|s| s.threads == 0) {
            return Err(av_cli::bad_input("--threads must be at least 1"));
        }
        let mut json = serde_json::Map::new();
        json.insert("statistic".into(), "median".into());
        for s in shapes {
            let opts = novelty::bench::BenchOptions {
                shapes: s,
                updates: cli.updates,
                infer_reps: cli.infer_reps,
                batch_reps: cli.batch_reps,
                infer_chunk: cli.infer_chunk,
                ..Default::default()
            };
            let r = novelty::bench::run(&opts)?;
            if cli.json {
                json.insert(s.profile.into(), novelty::bench::to_json(&s, &r));
            } else {
                println!("{}", novelty::bench::to_table(&s, &r));
            }
        }
        if cli.json {
            println!("{}", serde_json::Value::Object(json));
        }
        Ok(std::process::ExitCode::SUCCESS)
    })
}
