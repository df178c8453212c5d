//! Transport integration tests over `local::Service` (same generic code as `ipc::Service`),
//! each on its own run id so tests never share a service.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use std::sync::atomic::{AtomicU32, Ordering};
use std::time::Duration;

use iceoryx2::prelude::*;
use iceoryx2::service::attribute::{AttributeKey, AttributeValue};
use proto::{BatchHeader, Handshake, HandshakeError, InitialStateSet, ServiceNames, Transition};
use transport::TransportError;
use transport::{
    EventLoop, InitialStatesPublisher, InitialStatesSubscriber, TransitionPublisher,
    TransitionSubscriber, TransportSizing, Wake, Weights, WeightsPublisher, WeightsSubscriber,
};

fn names(test: &str) -> ServiceNames {
    static N: AtomicU32 = AtomicU32::new(0);
    let id = format!(
        "{test}-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    );
    ServiceNames::new(&id).unwrap()
}

fn node() -> Node<local::Service> {
    NodeBuilder::new().create::<local::Service>().unwrap()
}

/// Guards against records being mangled or reordered between loan and receive.
#[test]
fn batches_arrive_in_place_and_in_order() {
    let (node, names, sizing) = (node(), names("order"), TransportSizing::for_actors(2));
    let mut sub = TransitionSubscriber::open(&node, &names, &sizing).unwrap();
    let mut a = TransitionPublisher::open(&node, &names, &sizing, 3).unwrap();
    let d = a
        .publish_with(4, |i, r| {
            r.step = i as u32;
            r.actor_id = 3;
            r.bev[i] = 7;
            r.obs[127] = i as f32;
        })
        .unwrap();
    assert_eq!(
        (d.delivered_to, d.subscribers, d.dropped_records),
        (1, 1, 0)
    );
    let mut seen = vec![];
    let n = sub
        .drain(|h, recs| {
            assert_eq!((h.actor_id, h.count, h.seq), (3, 4, 0));
            h.handshake.check().unwrap();
            for r in recs {
                assert_eq!(r.bev[r.step as usize], 7);
                assert_eq!(r.bev.iter().map(|&b| b as u32).sum::<u32>(), 7);
                seen.push((r.step, r.obs[127]));
            }
        })
        .unwrap();
    assert_eq!(n, 1);
    assert_eq!(seen, [(0, 0.0), (1, 1.0), (2, 2.0), (3, 3.0)]);
    assert!(matches!(
        a.publish_with(sizing.max_batch_records + 1, |_, _| {}),
        Err(TransportError::BatchTooLarge { .. })
    ));
}

/// Guards against a slow consumer silently losing data or stalling the actor: with safe
/// overflow off the publisher discards new batches for a full queue and both ends count them.
#[test]
fn overflow_drops_are_counted_on_both_ends() {
    let node = node();
    let names = names("drops");
    let sizing = TransportSizing {
        subscriber_buffer_batches: 2,
        ..TransportSizing::for_actors(1)
    };
    let mut sub = TransitionSubscriber::open(&node, &names, &sizing).unwrap();
    let mut p = TransitionPublisher::open(&node, &names, &sizing, 0).unwrap();
    let mut dropped = 0;
    for _ in 0..5 {
        dropped += p.publish_with(3, |_, _| {}).unwrap().dropped_records;
    }
    assert_eq!(
        dropped, 9,
        "three batches of three records found the queue full"
    );
    assert_eq!(p.stats().dropped_batches, 3);
    let mut seqs = vec![];
    sub.drain(|h, _| seqs.push(h.seq)).unwrap();
    assert_eq!(seqs, [0, 1], "the oldest are kept, the newest refused");
    p.publish_with(1, |_, _| {}).unwrap();
    sub.drain(|h, _| seqs.push(h.seq)).unwrap();
    assert_eq!(seqs, [0, 1, 5]);
    assert_eq!(sub.stats().lost_batches, 3);
    assert_eq!(sub.stats().records, 7);
}

/// Guards against a peer of another build opening the service and misreading memory.
#[test]
fn another_protocol_version_is_a_typed_error() {
    let node = node();
    let names = names("version");
    let sizing = TransportSizing::for_actors(1);
    let spec = AttributeSpecifier::new()
        .define(
            &AttributeKey::try_from("proto-version").unwrap(),
            &AttributeValue::try_from("999").unwrap(),
        )
        .unwrap()
        .define(
            &AttributeKey::try_from("layout-hash").unwrap(),
            &AttributeValue::try_from("0").unwrap(),
        )
        .unwrap();
    let _foreign = node
        .service_builder(&ServiceName::new(&names.transitions()).unwrap())
        .publish_subscribe::<[Transition]>()
        .user_header::<BatchHeader>()
        .create_with_attributes(&spec)
        .unwrap();
    match TransitionSubscriber::open(&node, &names, &sizing) {
        Err(TransportError::Handshake {
            source: HandshakeError::ProtocolVersion { theirs: 999, .. },
            ..
        }) => {}
        other => panic!("expected a protocol-version mismatch, got {other:?}"),
    }
}

/// Guards against a sample written by another build (a header with a foreign handshake).
#[test]
fn foreign_sample_header_is_refused() {
    let node = node();
    let names = names("sample");
    let sizing = TransportSizing::for_actors(1);
    let mut sub = TransitionSubscriber::open(&node, &names, &sizing).unwrap();
    let raw = node
        .service_builder(&ServiceName::new(&names.transitions()).unwrap())
        .publish_subscribe::<[Transition]>()
        .user_header::<BatchHeader>()
        .open()
        .unwrap()
        .publisher_builder()
        .create()
        .unwrap();
    let mut s = raw.loan_slice(1).unwrap();
    s.user_header_mut().handshake = Handshake {
        layout_hash: 1,
        ..Handshake::CURRENT
    };
    s.send().unwrap();
    assert!(matches!(
        sub.drain(|_, _| {}),
        Err(TransportError::SampleHandshake {
            source: HandshakeError::LayoutHash { .. },
            ..
        })
    ));
}

/// Guards against late joiners missing the current weights or set, and readers acting on
/// stale values.
#[test]
fn latest_value_reaches_late_joiners() {
    let node = node();
    let names = names("latest");
    let sizing = TransportSizing {
        max_weight_bytes: 64,
        ..TransportSizing::for_actors(2)
    };
    let w = WeightsPublisher::open(&node, &names, &sizing, Weights::Policy).unwrap();
    let s = InitialStatesPublisher::open(&node, &names, &sizing).unwrap();
    w.publish(1, 0xabc, &[1; 10]).unwrap();
    w.publish(2, 0xabc, &[2; 100]).unwrap(); // grows past the initial size
    s.publish(&InitialStateSet::new(1, &[0, 1]).unwrap())
        .unwrap();
    s.publish(&InitialStateSet::new(2, &[4, 5, 6]).unwrap())
        .unwrap();

    let wsub = WeightsSubscriber::open(&node, &names, &sizing, Weights::Policy).unwrap();
    let ssub = InitialStatesSubscriber::open(&node, &names, &sizing).unwrap();
    w.refresh().unwrap();
    s.refresh().unwrap();
    let mut got = vec![];
    let v = wsub
        .take_latest(|h, bytes| {
            assert_eq!((h.byte_len, h.blob_layout_hash), (100, 0xabc));
            got.extend_from_slice(bytes);
        })
        .unwrap();
    assert_eq!(v, Some(2));
    assert_eq!(got, vec![2; 100]);
    assert_eq!(
        ssub.take_latest()
            .unwrap()
            .map(|s| (s.version, s.ids().to_vec())),
        Some((2, vec![4, 5, 6]))
    );
    assert_eq!(wsub.take_latest(|_, _| {}).unwrap(), None, "nothing new");

    w.publish(3, 0xabc, &[3; 8]).unwrap();
    w.publish(4, 0xabc, &[4; 8]).unwrap();
    assert_eq!(
        wsub.take_latest(|_, b| assert_eq!(b, [4; 8])).unwrap(),
        Some(4),
        "only the newest"
    );
}

/// Guards the newest-only read of a late joiner that missed several publishes and
/// refreshes (the reader releases each blob that has a newer one behind it before taking
/// the next).
#[test]
fn a_late_joiner_with_several_queued_blobs_reads_the_newest() {
    let node = node();
    let names = names("queued");
    let sizing = TransportSizing {
        max_weight_bytes: 64,
        ..TransportSizing::for_actors(2)
    };
    let w = WeightsPublisher::open(&node, &names, &sizing, Weights::Policy).unwrap();
    w.publish(1, 0xabc, &[1; 8]).unwrap();
    let wsub = WeightsSubscriber::open(&node, &names, &sizing, Weights::Policy).unwrap();
    for v in 2..6u8 {
        w.refresh().unwrap();
        w.publish(u64::from(v), 0xabc, &[v; 8]).unwrap();
    }
    w.refresh().unwrap();
    assert_eq!(
        wsub.take_latest(|_, b| assert_eq!(b, [5; 8])).unwrap(),
        Some(5)
    );
}

/// Guards against a consumer that sleeps through a notification (or must poll).
#[test]
fn event_loop_wakes_on_publish_and_ticks_otherwise() {
    let node = node();
    let names = names("wake");
    let sizing = TransportSizing::for_actors(1);
    let mut sub = TransitionSubscriber::open(&node, &names, &sizing).unwrap();
    let mut p = TransitionPublisher::open(&node, &names, &sizing, 0).unwrap();
    let ev = EventLoop::<local::Service>::new().unwrap();
    let mut wakes = vec![];
    ev.run(&[sub.listener()], Duration::from_millis(20), |w| {
        wakes.push(w);
        std::ops::ControlFlow::Break(())
    })
    .unwrap();
    assert_eq!(wakes, [Wake::Tick]);
    p.publish_with(1, |_, _| {}).unwrap();
    wakes.clear();
    ev.run(&[sub.listener()], Duration::from_secs(60), |w| {
        wakes.push(w);
        std::ops::ControlFlow::Break(())
    })
    .unwrap();
    assert_eq!(wakes, [Wake::Source(0)]);
    assert_eq!(sub.drain(|_, _| {}).unwrap(), 1);
    assert!(
        !sub.wait(Duration::from_millis(1)).unwrap(),
        "notification already consumed"
    );
}

/// Guards the benchmark's cross-process path end to end over `ipc::Service`: the child is
/// spawned, every record arrives with the right checksum (the binary fails otherwise), the
/// report is internally consistent (rates agree with each other, percentiles are ordered,
/// the queue depth asked for is the one reported) and names its statistic. Also: bad input
/// exits with status 2.
#[test]
fn transport_bench_runs_across_processes() {
    let exe = env!("CARGO_BIN_EXE_transport-bench");
    let out = std::process::Command::new(exe)
        .args([
            "--json",
            "--messages",
            "300",
            "--latency-samples",
            "20",
            "--window",
            "2",
            "--child-timeout-s",
            "30",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let num = |k: &str| {
        v[k].as_f64()
            .unwrap_or_else(|| panic!("{k} missing or not a number: {v}"))
    };
    assert_eq!(v["record_bytes"], std::mem::size_of::<Transition>());
    assert_eq!(v["messages"], 300);
    assert_eq!(v["window_batches"], 2, "the queue depth asked for");
    assert_eq!(v["statistic"], "median");
    let bytes = num("record_bytes");
    for path in [
        "memcpy",
        "iceoryx2",
        "iceoryx2_array",
        "socket",
        "crossbeam",
    ] {
        let (gbps, msgs) = (
            num(&format!("{path}_gbps")),
            num(&format!("{path}_msgs_per_s")),
        );
        assert!(
            gbps > 0.0 && msgs > 0.0,
            "{path}: {gbps} GB/s, {msgs} msgs/s"
        );
        let implied = msgs * bytes / 1e9;
        assert!(
            (implied - gbps).abs() <= 1e-9 * gbps.max(1.0) + 1e-6 * gbps,
            "{path}: {implied} vs {gbps}"
        );
        if path != "memcpy" {
            let (p50, p99) = (
                num(&format!("{path}_p50_us")),
                num(&format!("{path}_p99_us")),
            );
            assert!(0.0 < p50 && p50 <= p99, "{path}: p50 {p50} p99 {p99}");
        }
    }
    let ratio = num("iceoryx2_gbps") / num("memcpy_gbps");
    assert!((num("iceoryx2_over_memcpy") - ratio).abs() < 1e-9 * ratio.max(1.0));
    let bad = std::process::Command::new(exe)
        .args(["--batch", "0"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert_eq!(String::from_utf8_lossy(&bad.stderr).lines().count(), 1);
    let deep = std::process::Command::new(exe)
        .args(["--window", "0"])
        .output()
        .unwrap();
    assert_eq!(deep.status.code(), Some(2));
}

/// Guards against the longest valid run id producing a service name iceoryx2 refuses.
#[test]
fn longest_run_id_opens_every_service() {
    let node = node();
    let id = format!("{:a<64}", format!("long-{}-", std::process::id()));
    let names = ServiceNames::new(&id).unwrap();
    let sizing = TransportSizing::for_actors(2);
    TransitionSubscriber::open(&node, &names, &sizing).unwrap();
    TransitionPublisher::open(&node, &names, &sizing, 0).unwrap();
    WeightsPublisher::open(&node, &names, &sizing, Weights::Policy).unwrap();
    WeightsSubscriber::open(&node, &names, &sizing, Weights::Policy).unwrap();
    InitialStatesPublisher::open(&node, &names, &sizing).unwrap();
    InitialStatesSubscriber::open(&node, &names, &sizing).unwrap();
}

/// Guards against one busy actor starving the others: iceoryx2 scans publisher connections
/// in a fixed order, the subscriber must still hand out the oldest batch of any actor.
#[test]
fn consumers_take_the_oldest_batch_of_any_actor() {
    let (node, names, sizing) = (node(), names("fair"), TransportSizing::for_actors(2));
    let mut sub = TransitionSubscriber::open(&node, &names, &sizing).unwrap();
    let mut a = TransitionPublisher::open(&node, &names, &sizing, 0).unwrap();
    let mut b = TransitionPublisher::open(&node, &names, &sizing, 1).unwrap();
    for _ in 0..3 {
        a.publish_with(1, |_, _| {}).unwrap();
        b.publish_with(1, |_, _| {}).unwrap();
    }
    let mut order = Vec::new();
    while sub
        .receive_one(|h, _| order.push((h.actor_id, h.seq)))
        .unwrap()
    {}
    assert_eq!(order, [(0, 0), (1, 0), (0, 1), (1, 1), (0, 2), (1, 2)]);
    let per: Vec<_> = {
        let mut v: Vec<_> = sub.sources().map(|s| (s.actor_id, s.records)).collect();
        v.sort();
        v
    };
    assert_eq!(per, [(0, 3), (1, 3)]);
}
