//! The in-process baseline: records moved by value through a bounded crossbeam channel
//! between two threads (each send and receive copies the record).

use anyhow::{Result, anyhow};
use crossbeam::channel::bounded;
use proto::Transition;

use crate::iceoryx::{ChildReport, PathResult};
use crate::record::{checksum, fill, source};
use crate::stats::p50_p99_us;
use transport::monotonic_ns;

/// Streams `n` records, then `m` acknowledged latency samples.
pub(crate) fn run(n: u64, m: u64) -> Result<PathResult> {
    let (tx, rx) = bounded::<Transition>(16);
    let (ack_tx, ack_rx) = bounded::<()>(1);
    let (done_tx, done_rx) = bounded::<()>(1);
    let receiver = std::thread::spawn(move || -> ChildReport {
        let mut report = ChildReport::default();
        for _ in 0..n {
            let Ok(t) = rx.recv() else { return report };
            report.checksum = report.checksum.wrapping_add(checksum(&t));
            report.records += 1;
        }
        let _ = done_tx.send(());
        let mut lat = Vec::with_capacity(m as usize);
        for _ in 0..m {
            let Ok(t) = rx.recv() else { break };
            lat.push(monotonic_ns().saturating_sub(t.stamp_ns));
            let _ = ack_tx.send(());
        }
        (report.p50_us, report.p99_us) = p50_p99_us(&mut lat);
        report
    });
    let src = source();
    let t0 = monotonic_ns();
    for i in 0..n {
        let mut rec = Transition::ZERO;
        fill(&mut rec, &src, i as u32);
        tx.send(rec).map_err(|_| anyhow!("receiver gone"))?;
    }
    done_rx.recv().map_err(|_| anyhow!("receiver gone"))?;
    let throughput_ns = monotonic_ns() - t0;
    for i in 0..m {
        let mut rec = Transition::ZERO;
        fill(&mut rec, &src, i as u32);
        tx.send(rec).map_err(|_| anyhow!("receiver gone"))?;
        ack_rx.recv().map_err(|_| anyhow!("receiver gone"))?;
    }
    let child = receiver.join().map_err(|_| anyhow!("receiver panicked"))?;
    Ok(PathResult {
        throughput_ns,
        resends: 0,
        child,
    })
}
