//! Runs every path and assembles the report.

use std::time::Duration;

use anyhow::{Result, bail};
use serde::Serialize;

use crate::cli::{ChildCmd, Cli};
use crate::iceoryx::{PathResult, Variant};
use crate::stats::rates;
use crate::{channel, iceoryx, memcpy, record, socket};

/// The measured numbers (`--json` prints this object).
#[derive(Clone, Debug, Default, Serialize)]
pub struct Report {
    pub record_bytes: usize,
    pub messages: u64,
    pub batch: usize,
    pub window_batches: usize,
    pub latency_samples: u64,
    pub repeat: u32,
    /// How the repetitions are summarised: every rate and percentile below is the median.
    pub statistic: &'static str,
    pub memcpy_gbps: f64,
    pub memcpy_msgs_per_s: f64,
    pub iceoryx2_gbps: f64,
    pub iceoryx2_msgs_per_s: f64,
    pub iceoryx2_p50_us: f64,
    pub iceoryx2_p99_us: f64,
    pub iceoryx2_resends: u64,
    pub iceoryx2_lost_batches: u64,
    pub iceoryx2_array_gbps: f64,
    pub iceoryx2_array_msgs_per_s: f64,
    pub iceoryx2_array_p50_us: f64,
    pub iceoryx2_array_p99_us: f64,
    pub socket_gbps: f64,
    pub socket_msgs_per_s: f64,
    pub socket_p50_us: f64,
    pub socket_p99_us: f64,
    pub crossbeam_gbps: f64,
    pub crossbeam_msgs_per_s: f64,
    pub crossbeam_p50_us: f64,
    pub crossbeam_p99_us: f64,
    pub iceoryx2_over_memcpy: f64,
    pub iceoryx2_over_socket: f64,
    pub faster_batch_payload: &'static str,
}

fn verified(name: &str, r: &PathResult, n: u64) -> Result<()> {
    let want = record::expected(&record::source(), n);
    if r.child.records != n || r.child.checksum != want {
        bail!(
            "{name}: receiver counted {} records with checksum {:#x}, expected {n} with {want:#x}",
            r.child.records,
            r.child.checksum
        );
    }
    Ok(())
}

/// Median throughput time and latency percentiles, summed resends and losses over repetitions.
fn summarise(runs: &[PathResult]) -> PathResult {
    let med = |f: &dyn Fn(&PathResult) -> f64| {
        av_cli::stats::median(&mut runs.iter().map(f).collect::<Vec<_>>())
    };
    let mut out = PathResult {
        throughput_ns: med(&|r| r.throughput_ns as f64).round() as u64,
        resends: runs.iter().map(|r| r.resends).sum(),
        child: runs.first().map(|r| r.child.clone()).unwrap_or_default(),
    };
    out.child.lost_batches = runs.iter().map(|r| r.child.lost_batches).sum();
    out.child.p50_us = med(&|r| r.child.p50_us);
    out.child.p99_us = med(&|r| r.child.p99_us);
    out
}

/// Runs every path and returns the report.
pub fn measure(cli: &Cli) -> Result<Report> {
    let bytes = std::mem::size_of::<proto::Transition>();
    let (n, m) = (cli.messages, cli.latency_samples);
    let timeout = Duration::from_secs(cli.child_timeout_s);
    transport::remove_dead_nodes::<iceoryx2::prelude::ipc::Service>();

    let (batch, window) = (cli.batch, cli.window);
    let ring = window * batch;
    // Each repetition runs every path back to back, so all see the same background load;
    // every figure is the median repetition's.
    let mut runs: [Vec<PathResult>; 4] = Default::default();
    let mut memcpy_ns = Vec::new();
    for _ in 0..cli.repeat {
        memcpy_ns.push(memcpy::run(n, ring) as f64);
        let ice = iceoryx::run(Variant::Slice, n, m, batch, window, timeout)?;
        verified("iceoryx2", &ice, n)?;
        runs[0].push(ice);
        let arr = iceoryx::run(Variant::Array, n, m, batch, window, timeout)?;
        verified("iceoryx2 array", &arr, n)?;
        runs[1].push(arr);
        let sock = socket::run(n, m, timeout)?;
        verified("socket", &sock, n)?;
        runs[2].push(sock);
        let chan = channel::run(n, m)?;
        verified("crossbeam", &chan, n)?;
        runs[3].push(chan);
    }
    let [ice, arr, sock, chan] = runs.map(|r| summarise(&r));

    let memcpy_ns = av_cli::stats::median(&mut memcpy_ns).round() as u64;
    let (memcpy_msgs, memcpy_gbps) = rates(n, bytes, memcpy_ns);
    let (ice_msgs, ice_gbps) = rates(n, bytes, ice.throughput_ns);
    let (arr_msgs, arr_gbps) = rates(n, bytes, arr.throughput_ns);
    let (sock_msgs, sock_gbps) = rates(n, bytes, sock.throughput_ns);
    let (chan_msgs, chan_gbps) = rates(n, bytes, chan.throughput_ns);
    Ok(Report {
        record_bytes: bytes,
        messages: n,
        batch: cli.batch,
        window_batches: window,
        latency_samples: m,
        statistic: "median",
        memcpy_gbps,
        memcpy_msgs_per_s: memcpy_msgs,
        iceoryx2_gbps: ice_gbps,
        iceoryx2_msgs_per_s: ice_msgs,
        iceoryx2_p50_us: ice.child.p50_us,
        iceoryx2_p99_us: ice.child.p99_us,
        iceoryx2_resends: ice.resends,
        iceoryx2_lost_batches: ice.child.lost_batches,
        repeat: cli.repeat,
        iceoryx2_array_gbps: arr_gbps,
        iceoryx2_array_msgs_per_s: arr_msgs,
        iceoryx2_array_p50_us: arr.child.p50_us,
        iceoryx2_array_p99_us: arr.child.p99_us,
        socket_gbps: sock_gbps,
        socket_msgs_per_s: sock_msgs,
        socket_p50_us: sock.child.p50_us,
        socket_p99_us: sock.child.p99_us,
        crossbeam_gbps: chan_gbps,
        crossbeam_msgs_per_s: chan_msgs,
        crossbeam_p50_us: chan.child.p50_us,
        crossbeam_p99_us: chan.child.p99_us,
        iceoryx2_over_memcpy: ice_gbps / memcpy_gbps.max(1e-12),
        iceoryx2_over_socket: ice_gbps / sock_gbps.max(1e-12),
        faster_batch_payload: if ice_gbps >= arr_gbps {
            "slice"
        } else {
            "array"
        },
    })
}

/// The binary's body: a child role, or the whole measurement printed as JSON or a table.
pub fn run(cli: &Cli) -> Result<()> {
    iceoryx2::prelude::set_log_level(iceoryx2::prelude::LogLevel::Error);
    match &cli.child {
        Some(ChildCmd::ChildIceoryx {
            run_id,
            variant,
            messages,
            latency_samples,
            batch,
            window,
        }) => {
            return iceoryx::child(
                run_id,
                *variant,
                (*messages, *latency_samples),
                *batch,
                *window,
            );
        }
        Some(ChildCmd::ChildSocket {
            path,
            messages,
            latency_samples,
        }) => return socket::child(path, *messages, *latency_samples),
        None => {}
    }
    let r = measure(cli)?;
    if cli.json {
        println!("{}", serde_json::to_string(&r)?);
        return Ok(());
    }
    println!(
        "{} records of {} bytes, batches of {}, {} in flight, {} latency samples, median of {} repetitions",
        r.messages, r.record_bytes, r.batch, r.window_batches, r.latency_samples, r.repeat
    );
    println!(
        "{:<18} {:>12} {:>9} {:>9} {:>9}",
        "path", "msgs/s", "GB/s", "p50 µs", "p99 µs"
    );
    let rows = [
        (
            "memcpy",
            r.memcpy_msgs_per_s,
            r.memcpy_gbps,
            f64::NAN,
            f64::NAN,
        ),
        (
            "iceoryx2 slice",
            r.iceoryx2_msgs_per_s,
            r.iceoryx2_gbps,
            r.iceoryx2_p50_us,
            r.iceoryx2_p99_us,
        ),
        (
            "iceoryx2 array",
            r.iceoryx2_array_msgs_per_s,
            r.iceoryx2_array_gbps,
            r.iceoryx2_array_p50_us,
            r.iceoryx2_array_p99_us,
        ),
        (
            "socket+bincode",
            r.socket_msgs_per_s,
            r.socket_gbps,
            r.socket_p50_us,
            r.socket_p99_us,
        ),
        (
            "crossbeam",
            r.crossbeam_msgs_per_s,
            r.crossbeam_gbps,
            r.crossbeam_p50_us,
            r.crossbeam_p99_us,
        ),
    ];
    for (name, msgs, gbps, p50, p99) in rows {
        println!("{name:<18} {msgs:>12.0} {gbps:>9.2} {p50:>9.1} {p99:>9.1}");
    }
    println!(
        "iceoryx2 = {:.0} % of memcpy, {:.1}x the socket path; faster batch payload: {}",
        100.0 * r.iceoryx2_over_memcpy,
        r.iceoryx2_over_socket,
        r.faster_batch_payload
    );
    Ok(())
}
