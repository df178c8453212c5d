//! The iceoryx2 path between two processes: the library's slice publisher (`[Transition]`
//! with a `BatchHeader`) and, for comparison, a fixed-array payload (`TransitionBatch`).
//!
//! Flow control for a lossless measurement: the transport drops (and counts) a batch for a
//! full subscriber queue; the benchmark then waits for the receiver's "drained" event and
//! sends that batch again, so every record arrives exactly once and nothing spins.

use std::mem::MaybeUninit;
use std::time::Duration;

use anyhow::{Context, Result, bail};
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::prelude::*;
use proto::{BATCH_K, ServiceNames, Transition, TransitionBatch};
use serde::{Deserialize, Serialize};

use crate::child::ChildProc;
use crate::record::{checksum, fill, source};
use crate::stats::p50_p99_us;
use transport::monotonic_ns;
use transport::{TransitionPublisher, TransitionSubscriber, TransportSizing};

/// Which payload shape.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Variant {
    /// `[Transition]` slices with a `BatchHeader` (the transport's hot path).
    Slice,
    /// A fixed `TransitionBatch` of `BATCH_K` records.
    Array,
}

/// What the receiving child reports.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub(crate) struct ChildReport {
    pub records: u64,
    pub checksum: u64,
    pub lost_batches: u64,
    pub p50_us: f64,
    pub p99_us: f64,
}

/// What the parent measured.
#[derive(Clone, Debug, Default)]
pub(crate) struct PathResult {
    pub throughput_ns: u64,
    pub resends: u64,
    pub child: ChildReport,
}

/// One actor with `window` batches in flight (its subscriber queue depth).
pub(crate) fn sizing(batch: usize, window: usize) -> TransportSizing {
    TransportSizing::new(1, batch, window, 4 << 20)
}

fn array_name(names: &ServiceNames) -> Result<ServiceName> {
    ServiceName::new(&format!("{}/bench-array", names.run_id())).context("service name")
}

fn ack_ports(
    node: &Node<ipc::Service>,
    names: &ServiceNames,
) -> Result<iceoryx2::service::port_factory::event::PortFactory<ipc::Service>> {
    let name = ServiceName::new(&names.events("bench-ack"))?;
    node.service_builder(&name)
        .event()
        .open_or_create()
        .context("ack event service")
}

fn array_service(
    node: &Node<ipc::Service>,
    names: &ServiceNames,
    buffer: usize,
) -> Result<
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<
        ipc::Service,
        TransitionBatch,
        (),
    >,
> {
    node.service_builder(&array_name(names)?)
        .publish_subscribe::<TransitionBatch>()
        .enable_safe_overflow(false)
        .subscriber_max_buffer_size(buffer)
        .subscriber_max_borrowed_samples(2)
        .open_or_create()
        .context("array service")
}

fn array_events(
    node: &Node<ipc::Service>,
    names: &ServiceNames,
) -> Result<iceoryx2::service::port_factory::event::PortFactory<ipc::Service>> {
    let name = ServiceName::new(&names.events("bench-array"))?;
    node.service_builder(&name)
        .event()
        .open_or_create()
        .context("array event service")
}

fn wait(l: &Listener<ipc::Service>, d: Duration) -> Result<()> {
    l.timed_wait(|_| {}, d).context("wait")?;
    Ok(())
}

/// Sender side: runs the child, streams `n` records, then `m` paced latency samples.
pub(crate) fn run(
    variant: Variant,
    n: u64,
    m: u64,
    batch: usize,
    window: usize,
    timeout: Duration,
) -> Result<PathResult> {
    let batch = match variant {
        Variant::Slice => batch,
        Variant::Array => BATCH_K,
    };
    let run_id = format!(
        "bench-{}-{}",
        std::process::id(),
        monotonic_ns() % 1_000_000_007
    );
    let names = ServiceNames::new(&run_id)?;
    let node = NodeBuilder::new()
        .create::<ipc::Service>()
        .context("node")?;
    let ack = ack_ports(&node, &names)?
        .listener_builder()
        .create()
        .context("ack listener")?;
    let sz = sizing(batch, window);
    let src = source();

    // Ports first, so the child opens existing services.
    let mut slice_pub = match variant {
        Variant::Slice => Some(TransitionPublisher::<ipc::Service>::open(
            &node, &names, &sz, 0,
        )?),
        Variant::Array => None,
    };
    let array_ports = match variant {
        Variant::Array => {
            let svc = array_service(&node, &names, sz.subscriber_buffer_batches)?;
            let publ = svc
                .publisher_builder()
                .backpressure_strategy(BackpressureStrategy::DiscardData)
                .max_loaned_samples(2)
                .create()
                .context("array publisher")?;
            let notifier = array_events(&node, &names)?
                .notifier_builder()
                .create()
                .context("array notifier")?;
            Some((publ, notifier))
        }
        Variant::Slice => None,
    };

    let v = match variant {
        Variant::Slice => "slice",
        Variant::Array => "array",
    };
    let args: Vec<String> = [
        "child-iceoryx",
        "--run-id",
        &run_id,
        "--variant",
        v,
        "--messages",
        &n.to_string(),
        "--latency-samples",
        &m.to_string(),
        "--batch",
        &batch.to_string(),
        "--window",
        &window.to_string(),
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let mut child = ChildProc::spawn(&args, timeout)?;
    child.expect("ready")?;

    // Sends records `first..first+k`; returns whether the subscriber took them.
    let mut send = |first: u64, k: usize| -> Result<bool> {
        match (&mut slice_pub, &array_ports) {
            (Some(p), _) => {
                let d = p.publish_with(k, |i, r| fill(r, &src, (first + i as u64) as u32))?;
                Ok(d.delivered_to > 0)
            }
            (None, Some((p, notifier))) => {
                let mut s = p.loan_uninit().context("loan")?;
                let b = zeroed_batch(s.payload_mut());
                b.count = k as u32;
                for (i, r) in b.records[..k].iter_mut().enumerate() {
                    fill(r, &src, (first + i as u64) as u32);
                }
                // SAFETY: initialised in place by `zeroed_batch`.
                let s = unsafe { s.assume_init() };
                let delivered = s.send().context("send")? > 0;
                if delivered {
                    notifier.notify().context("notify")?;
                }
                Ok(delivered)
            }
            (None, None) => bail!("no publisher"),
        }
    };

    let mut resends = 0u64;
    let t0 = monotonic_ns();
    let mut sent = 0u64;
    while sent < n {
        let k = (batch as u64).min(n - sent) as usize;
        if send(sent, k)? {
            sent += k as u64;
        } else {
            resends += 1;
            wait(&ack, timeout)?;
        }
    }
    child.expect("phase1")?;
    let throughput_ns = monotonic_ns() - t0;

    ack.try_wait(|_| {})?;
    for i in 0..m {
        while !send(i, 1)? {
            wait(&ack, timeout)?;
        }
        let got = ack.timed_wait(|_| {}, timeout).context("ack")?;
        if got == 0 {
            bail!("no ack for latency sample {i} within {timeout:?}");
        }
    }
    let report: ChildReport =
        serde_json::from_str(&child.line()?).context("parsing the child's report")?;
    child.finish()?;
    Ok(PathResult {
        throughput_ns,
        resends,
        child: report,
    })
}

fn zeroed_batch(slot: &mut MaybeUninit<TransitionBatch>) -> &mut TransitionBatch {
    // SAFETY: valid for writes; all-zero bytes are a valid `TransitionBatch` (plain numbers).
    unsafe {
        slot.as_mut_ptr().write_bytes(0, 1);
        slot.assume_init_mut()
    }
}

/// Drains what is queued, calling back per record.
type Drain<'a> = dyn FnMut(&mut dyn FnMut(&Transition)) -> Result<()> + 'a;

/// Receiver side (the hidden child subcommand).
pub(crate) fn child(
    run_id: &str,
    variant: Variant,
    (n, m): (u64, u64),
    batch: usize,
    window: usize,
) -> Result<()> {
    let sz = sizing(batch, window);
    let names = ServiceNames::new(run_id)?;
    let node = NodeBuilder::new()
        .create::<ipc::Service>()
        .context("node")?;
    let ack: Notifier<ipc::Service> = ack_ports(&node, &names)?
        .notifier_builder()
        .create()
        .context("ack notifier")?;
    let tick = Duration::from_secs(1);
    let mut report = ChildReport::default();
    let mut lat = Vec::with_capacity(m as usize);

    let mut run_phases = |wait_fn: &dyn Fn() -> Result<()>, drain: &mut Drain<'_>| -> Result<()> {
        let mut got = 0u64;
        while got < n {
            wait_fn()?;
            drain(&mut |r| {
                report.checksum = report.checksum.wrapping_add(checksum(r));
                got += 1;
            })?;
            ack.notify()?;
        }
        report.records = got;
        println!("phase1");
        while (lat.len() as u64) < m {
            wait_fn()?;
            drain(&mut |r| lat.push(monotonic_ns().saturating_sub(r.stamp_ns)))?;
            ack.notify()?;
        }
        Ok(())
    };

    match variant {
        Variant::Slice => {
            let sub = std::cell::RefCell::new(TransitionSubscriber::<ipc::Service>::open(
                &node, &names, &sz,
            )?);
            println!("ready");
            run_phases(
                &|| {
                    sub.borrow().wait(tick)?;
                    Ok(())
                },
                &mut |f| {
                    sub.borrow_mut()
                        .drain(|_, recs| recs.iter().for_each(&mut *f))?;
                    Ok(())
                },
            )?;
            report.lost_batches = sub.borrow().stats().lost_batches;
        }
        Variant::Array => {
            let svc = array_service(&node, &names, sz.subscriber_buffer_batches)?;
            let sub = svc
                .subscriber_builder()
                .create()
                .context("array subscriber")?;
            let listener = array_events(&node, &names)?
                .listener_builder()
                .create()
                .context("array listener")?;
            println!("ready");
            run_phases(&|| wait(&listener, tick), &mut |f| {
                while let Some(s) = sub.receive()? {
                    s.payload().valid().iter().for_each(&mut *f);
                }
                Ok(())
            })?;
        }
    }
    let (p50, p99) = p50_p99_us(&mut lat);
    report.p50_us = p50;
    report.p99_us = p99;
    println!("{}", serde_json::to_string(&report)?);
    Ok(())
}
