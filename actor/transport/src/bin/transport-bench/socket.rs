//! The serialised baseline: the same records encoded with serde + bincode (through
//! `proto::codec`) and sent length-prefixed over a Unix domain socket to a child process.

use std::io::{BufReader, BufWriter, Read, Write};
use std::os::unix::net::{UnixListener, UnixStream};
use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::{Context, Result, bail};
use proto::{Transition, codec};

use crate::child::ChildProc;
use crate::iceoryx::{ChildReport, PathResult};
use crate::record::{checksum, fill, source};
use crate::stats::p50_p99_us;
use transport::monotonic_ns;

fn write_frame<W: Write>(w: &mut W, rec: &Transition, buf: &mut Vec<u8>) -> Result<()> {
    buf.clear();
    codec::encode_into(rec, buf)?;
    w.write_all(&(buf.len() as u32).to_le_bytes())?;
    w.write_all(buf)?;
    Ok(())
}

fn read_frame<R: Read>(r: &mut R, buf: &mut Vec<u8>) -> Result<Transition> {
    let mut len = [0u8; 4];
    r.read_exact(&mut len)?;
    buf.resize(u32::from_le_bytes(len) as usize, 0);
    r.read_exact(buf)?;
    Ok(codec::decode(buf)?)
}

fn socket_path() -> PathBuf {
    std::env::temp_dir().join(format!(
        "transport-bench-{}-{}.sock",
        std::process::id(),
        monotonic_ns() % 1_000_000_007
    ))
}

/// Sender side.
pub(crate) fn run(n: u64, m: u64, timeout: Duration) -> Result<PathResult> {
    let path = socket_path();
    let args: Vec<String> = [
        "child-socket",
        "--path",
        &path.to_string_lossy(),
        "--messages",
        &n.to_string(),
        "--latency-samples",
        &m.to_string(),
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let mut child = ChildProc::spawn(&args, timeout)?;
    child.expect("ready")?;
    let result = drive(&path, n, m, timeout, &mut child);
    let _ = std::fs::remove_file(&path);
    let throughput_ns = result?;
    let report: ChildReport =
        serde_json::from_str(&child.line()?).context("parsing the child's report")?;
    child.finish()?;
    Ok(PathResult {
        throughput_ns,
        resends: 0,
        child: report,
    })
}

fn drive(path: &Path, n: u64, m: u64, timeout: Duration, child: &mut ChildProc) -> Result<u64> {
    let stream = UnixStream::connect(path).context("connecting to the child's socket")?;
    stream.set_read_timeout(Some(timeout))?;
    let mut ack_side = stream.try_clone()?;
    let mut w = BufWriter::with_capacity(1 << 16, stream);
    let src = source();
    let mut rec = Transition::boxed_zero();
    let mut buf = Vec::with_capacity(64 << 10);
    let t0 = monotonic_ns();
    for i in 0..n {
        fill(&mut rec, &src, i as u32);
        write_frame(&mut w, &rec, &mut buf)?;
    }
    w.flush()?;
    child.expect("phase1")?;
    let dt = monotonic_ns() - t0;
    let mut ack = [0u8; 1];
    for i in 0..m {
        fill(&mut rec, &src, i as u32);
        write_frame(&mut w, &rec, &mut buf)?;
        w.flush()?;
        ack_side.read_exact(&mut ack)?;
    }
    Ok(dt)
}

/// Receiver side (the hidden child subcommand).
pub(crate) fn child(path: &Path, n: u64, m: u64) -> Result<()> {
    let listener = UnixListener::bind(path).context("binding the socket")?;
    println!("ready");
    let (stream, _) = listener.accept()?;
    let mut ack_side = stream.try_clone()?;
    let mut r = BufReader::with_capacity(1 << 16, stream);
    let mut buf = Vec::with_capacity(64 << 10);
    let mut report = ChildReport::default();
    for _ in 0..n {
        let t = read_frame(&mut r, &mut buf)?;
        report.checksum = report.checksum.wrapping_add(checksum(&t));
        report.records += 1;
    }
    println!("phase1");
    let mut lat = Vec::with_capacity(m as usize);
    for _ in 0..m {
        let t = read_frame(&mut r, &mut buf)?;
        lat.push(monotonic_ns().saturating_sub(t.stamp_ns));
        ack_side.write_all(&[1])?;
    }
    if lat.len() as u64 != m {
        bail!("short latency phase");
    }
    (report.p50_us, report.p99_us) = p50_p99_us(&mut lat);
    println!("{}", serde_json::to_string(&report)?);
    Ok(())
}
