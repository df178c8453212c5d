//! `transport-bench`: transition-sized messages over iceoryx2 between two processes, against
//! serde + bincode over a Unix socket, an in-process crossbeam channel, and plain memcpy.
//! Every receiver checksums every byte it counts and the sender checks the total.

/// Running every path, the report.
mod bench;
/// The crossbeam-channel baseline.
mod channel;
/// Spawning and supervising the receiving child.
mod child;
/// The command line.
mod cli;
/// The iceoryx2 paths (slice and fixed-array payloads).
mod iceoryx;
/// The memcpy limit.
mod memcpy;
/// Source records, fill and checksum.
mod record;
/// The serialised Unix-socket baseline.
mod socket;
/// Percentiles and rates.
mod stats;

use std::process::ExitCode;

use crate::cli::Cli;

fn main() -> ExitCode {
    av_cli::main("transport-bench", |cli: Cli| {
        cli.validate().map_err(av_cli::bad_input)?;
        bench::run(&cli)?;
        Ok(ExitCode::SUCCESS)
    })
}
