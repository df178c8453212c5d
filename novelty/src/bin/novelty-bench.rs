//! `novelty-bench`: throughput of RND training and inference (see the crate README).

use clap::Parser;

#[global_allocator]
static ALLOC: novelty::bench::CountingAlloc = novelty::bench::CountingAlloc;

/// Measure RND predictor updates/s (batch 256, targets cached) and novelty inference cost.
#[derive(Debug, Parser)]
#[command(version)]
struct Cli {
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
    /// Threads for training and batched inference.
    #[arg(long, default_value_t = 2)]
    threads: usize,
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
        let opts = novelty::bench::BenchOptions {
            threads: cli.threads,
            updates: cli.updates,
            infer_reps: cli.infer_reps,
            batch_reps: cli.batch_reps,
            infer_chunk: cli.infer_chunk,
            ..Default::default()
        };
        let r = novelty::bench::run(&opts)?;
        println!("{}", novelty::bench::render(&r, opts.threads, cli.json)?);
        Ok(std::process::ExitCode::SUCCESS)
    })
}
