//! `transport-bench`'s command line.

use std::path::PathBuf;

use clap::{Parser, Subcommand};

use crate::iceoryx::Variant;

/// Training's queue depth: `runtime.window-batches` by default.
const DEFAULT_WINDOW: usize = 4;
/// The deepest queue the benchmark sizes shared memory for.
const MAX_WINDOW: usize = 256;

/// Measures transition-record transport: iceoryx2 zero-copy between two processes, serde +
/// bincode over a Unix socket, a crossbeam channel, and memcpy.
#[derive(Debug, Parser)]
#[command(name = "transport-bench")]
pub struct Cli {
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Records per throughput measurement.
    #[arg(long, default_value_t = 100_000)]
    pub messages: u64,
    /// Records per iceoryx2 sample (1 to proto::BATCH_K).
    #[arg(long, default_value_t = proto::BATCH_K)]
    pub batch: usize,
    /// Paced one-record messages for the latency percentiles.
    #[arg(long, default_value_t = 2_000)]
    pub latency_samples: u64,
    /// Batches in flight between the two processes (the subscriber's queue depth); the
    /// default is training's (`runtime.window-batches`).
    #[arg(long, default_value_t = DEFAULT_WINDOW)]
    pub window: usize,
    /// Repetitions of every path (every figure reported is the median repetition's).
    #[arg(long, default_value_t = 3)]
    pub repeat: u32,
    /// Seconds to wait on the receiving child before killing it.
    #[arg(long, default_value_t = 60)]
    pub child_timeout_s: u64,
    /// Internal: the receiving side.
    #[command(subcommand)]
    pub child: Option<ChildCmd>,
}

/// The receiving roles (hidden).
#[derive(Debug, Subcommand)]
pub enum ChildCmd {
    /// Receive over iceoryx2.
    #[command(hide = true)]
    ChildIceoryx {
        #[arg(long)]
        run_id: String,
        #[arg(long, value_enum)]
        variant: Variant,
        #[arg(long)]
        messages: u64,
        #[arg(long)]
        latency_samples: u64,
        #[arg(long)]
        batch: usize,
        #[arg(long)]
        window: usize,
    },
    /// Receive over the Unix socket.
    #[command(hide = true)]
    ChildSocket {
        #[arg(long)]
        path: PathBuf,
        #[arg(long)]
        messages: u64,
        #[arg(long)]
        latency_samples: u64,
    },
}

impl Cli {
    /// Checks values clap cannot.
    pub fn validate(&self) -> Result<(), String> {
        if self.messages == 0 || self.messages > u32::MAX as u64 {
            return Err(format!("--messages must be in 1..={}", u32::MAX));
        }
        if self.batch == 0 || self.batch > proto::BATCH_K {
            return Err(format!("--batch must be in 1..={}", proto::BATCH_K));
        }
        if self.window == 0 || self.window > MAX_WINDOW {
            return Err(format!("--window must be in 1..={MAX_WINDOW}"));
        }
        if self.latency_samples == 0 {
            return Err("--latency-samples must be at least 1".to_owned());
        }
        if self.repeat == 0 {
            return Err("--repeat must be at least 1".to_owned());
        }
        if self.child_timeout_s == 0 {
            return Err("--child-timeout-s must be at least 1".to_owned());
        }
        Ok(())
    }
}
