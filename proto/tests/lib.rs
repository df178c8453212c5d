//! Wire-message round trips (proptest) and control-plane parsing rules.

use proptest::prelude::*;
use proto::{
    ActorEntry, BEV_LEN, EpisodeOutcome, EpisodeRecord, LearnerMode, ManualReset, Method,
    POLICY_OBS_LEN, RunConfig, RunKind, RunManifest, Task, Transition, TransitionFlags, codec,
};

fn method() -> impl Strategy<Value = Method> {
    prop_oneof![
        Just(Method::Random),
        Just(Method::Oracle),
        Just(Method::Lnt),
        Just(Method::OursWoCurr),
        Just(Method::Ours),
    ]
}

prop_compose! {
    fn run_config()(
        run_id in "[a-z0-9][a-z0-9_-]{0,20}",
        task in prop::sample::select(Task::ALL.to_vec()),
        method in prop::option::of(method()),
        actors in any::<u16>(),
        seed in any::<u64>(),
        total_steps in any::<u64>(),
        episodes in any::<u64>(),
        ingest in any::<bool>(),
        ingest_inference in any::<bool>(),
        lossless in any::<bool>(),
        batch_records in any::<u32>(),
        window_batches in any::<u32>(),
        max_weight_bytes in any::<u64>(),
        training in "[ -~]{0,40}",
    ) -> RunConfig {
        let mode = if ingest { LearnerMode::IngestOnly } else { LearnerMode::Train };
        RunConfig { run_id, task, method, actors, remote_actors: actors / 2, seed, episodes,
                    total_steps, mode,
                    ingest_inference, lossless,
                    batch_records, window_batches, max_weight_bytes,
                    out_dir: "/tmp/x".into(), training }
    }
}

prop_compose! {
    fn transition()(
        obs in prop::collection::vec(any::<f32>(), POLICY_OBS_LEN),
        next_obs in prop::collection::vec(any::<f32>(), POLICY_OBS_LEN),
        bev_seed in any::<u64>(),
        reward in any::<f32>(),
        step in any::<u32>(),
        episode_id in any::<u64>(),
        policy_version in any::<u64>(),
        stamp_ns in any::<u64>(),
        actor_id in any::<u16>(),
        initial_state in any::<u16>(),
        action in 0u8..3,
        flags in any::<u8>(),
    ) -> Box<Transition> {
        let mut t = Transition::boxed_zero();
        t.obs.copy_from_slice(&obs);
        t.next_obs.copy_from_slice(&next_obs);
        let mut x = bev_seed | 1;
        for b in t.bev.iter_mut() {
            x ^= x << 13; x ^= x >> 7; x ^= x << 17;
            *b = x as u8;
        }
        t.reward = reward; t.step = step; t.episode_id = episode_id;
        t.policy_version = policy_version; t.stamp_ns = stamp_ns; t.actor_id = actor_id;
        t.initial_state = initial_state; t.action = action; t.flags = TransitionFlags(flags);
        t
    }
}

/// Bitwise equality (NaN payloads included), which is what a wire round trip must keep.
fn same_bits(a: &Transition, b: &Transition) -> bool {
    a.obs
        .iter()
        .zip(&b.obs)
        .all(|(x, y)| x.to_bits() == y.to_bits())
        && a.next_obs
            .iter()
            .zip(&b.next_obs)
            .all(|(x, y)| x.to_bits() == y.to_bits())
        && a.reward.to_bits() == b.reward.to_bits()
        && (a.step, a.episode_id, a.policy_version, a.stamp_ns)
            == (b.step, b.episode_id, b.policy_version, b.stamp_ns)
        && (a.actor_id, a.initial_state, a.action, a.flags)
            == (b.actor_id, b.initial_state, b.action, b.flags)
        && a.bev[..] == b.bev[..]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn transition_round_trips(t in transition()) {
        let bytes = codec::encode(&*t).unwrap();
        let back: Transition = codec::decode(&bytes).unwrap();
        prop_assert!(same_bits(&t, &back));
        prop_assert!(bytes.len() >= BEV_LEN);
    }

    #[test]
    fn run_config_round_trips(c in run_config()) {
        let back: RunConfig = codec::decode(&codec::encode(&c).unwrap()).unwrap();
        prop_assert_eq!(back, c);
    }

    #[test]
    fn run_manifest_round_trips(
        config in run_config(),
        protocol_version in any::<u32>(),
        layout_hash in any::<u64>(),
        actors in prop::collection::vec((any::<u16>(), any::<u64>()), 0..8),
        created_unix_ms in any::<u64>(),
    ) {
        let m = RunManifest {
            protocol_version, layout_hash, config, created_unix_ms,
            actors: actors.into_iter().map(|(id, seed)| ActorEntry { id, seed }).collect(),
        };
        let back: RunManifest = codec::decode(&codec::encode(&m).unwrap()).unwrap();
        prop_assert_eq!(back, m);
    }

    #[test]
    fn episode_record_round_trips(
        actor in any::<u16>(), incarnation in any::<u16>(), episode in any::<u64>(),
        initial_state in 0usize..64, forward_steps in any::<u32>(), reset_steps in any::<u32>(),
        reached_goal in any::<bool>(), aborted in any::<bool>(),
        manual_reset in prop::option::of(prop::sample::select(vec![
            ManualReset::Teleport, ManualReset::Collision, ManualReset::GoalFailure,
            ManualReset::ReturnFailure, ManualReset::Lost,
        ])),
    ) {
        let outcome = EpisodeOutcome { initial_state, forward_steps, reset_steps, reached_goal,
            aborted, manual_reset, next_initial_state: 3, handover_escapable: aborted.then_some(reached_goal),
            handover_speed: aborted.then_some(forward_steps as f32 / 8.0), preview_abort: aborted && reached_goal,
            reset_crash_bearing: manual_reset.filter(|&m| m == ManualReset::Collision).map(|_| -170.0) };
        let e = EpisodeRecord { actor, incarnation, episode, outcome, policy_version: 9 };
        let line = serde_json::to_string(&e).unwrap();
        prop_assert!(!line.contains('\n'), "one line per record");
        let back: EpisodeRecord = serde_json::from_str(&line).unwrap();
        prop_assert_eq!(back, e);
    }

    #[test]
    fn truncated_bytes_never_panic(c in run_config(), cut in 0usize..64) {
        let bytes = codec::encode(&c).unwrap();
        let cut = cut.min(bytes.len().saturating_sub(1));
        prop_assert!(codec::decode::<RunConfig>(&bytes[..cut]).is_err());
    }
}

#[test]
fn config_keys_are_kebab_case_defaulted_and_closed() {
    let c: RunConfig = serde_json::from_str(r#"{"run-id":"x","batch-records":8}"#).unwrap();
    assert_eq!((c.run_id.as_str(), c.batch_records), ("x", 8));
    assert_eq!(c.actors, RunConfig::default().actors);
    assert!(serde_json::from_str::<RunConfig>(r#"{"batch_records":8}"#).is_err());
    assert!(serde_json::from_str::<RunConfig>(r#"{"colour":"red"}"#).is_err());
    let m: RunManifest = serde_json::from_str(r#"{"config":{"method":"ours-wo-curr"}}"#).unwrap();
    assert_eq!(m.config.kind(), Ok(RunKind::Train(Method::OursWoCurr)));
    assert_eq!(m.config.task, Task::FourWay);
    // An ingest-only manifest written before that mode stood on its own named `random`.
    let old: RunConfig =
        serde_json::from_str(r#"{"method":"random","mode":"ingest-only","task":"detour"}"#)
            .unwrap();
    assert_eq!(
        (old.kind(), old.task),
        (Ok(RunKind::IngestOnly), Task::Detour)
    );
    let with: RunConfig =
        serde_json::from_str(r#"{"mode":"ingest-only","ingest-inference":true}"#).unwrap();
    assert_eq!(with.kind(), Ok(RunKind::IngestInference));
    assert!(with.kind().unwrap().is_ingest() && RunKind::IngestOnly.is_ingest());
    let train: RunConfig = serde_json::from_str(r#"{"ingest-inference":true}"#).unwrap();
    assert_eq!(
        train.kind(),
        Ok(RunKind::Train(Method::Ours)),
        "only with ingest-only"
    );
    let none: RunConfig = serde_json::from_str(r#"{"method":null}"#).unwrap();
    assert!(none.kind().is_err(), "training without a method");
    assert!(serde_json::from_str::<RunConfig>(r#"{"task":"five-ways"}"#).is_err());
    assert!(m.check().is_ok());
    assert!(
        RunManifest {
            protocol_version: 0,
            ..m
        }
        .check()
        .is_err()
    );
}

#[test]
fn wire_sizes_are_fixed() {
    use std::mem::{align_of, size_of};
    assert_eq!(size_of::<proto::Handshake>(), 16);
    assert_eq!(size_of::<proto::BatchHeader>(), 40);
    assert_eq!(size_of::<proto::WeightBlobHeader>(), 48);
    assert_eq!(size_of::<proto::InitialStateSet>(), 144);
    assert_eq!(size_of::<proto::LearnerStatus>(), 720);
    assert_eq!(
        size_of::<proto::TransitionBatch>(),
        8 + proto::BATCH_K * size_of::<Transition>()
    );
    for a in [
        align_of::<Transition>(),
        align_of::<proto::BatchHeader>(),
        align_of::<proto::LearnerStatus>(),
    ] {
        assert_eq!(a, 8);
    }
}

/// Guards the typed episode log against renamed causes: the lines actors wrote before the
/// enum existed still read, and a lost episode is the string `lost`.
#[test]
fn episode_lines_keep_their_spelling() {
    let old = r#"{"actor":3,"incarnation":2,"episode":7,"initial_state":4,"forward_steps":50,"reset_steps":120,"reached_goal":false,"aborted":true,"manual_reset":"goal-failure","next_initial_state":1,"policy_version":40}"#;
    let r: EpisodeRecord = serde_json::from_str(old).unwrap();
    assert_eq!(r.outcome.manual_reset, Some(ManualReset::GoalFailure));
    assert_eq!((r.outcome.initial_state, r.policy_version), (4, 40));
    assert_eq!(
        serde_json::to_string(&r).unwrap(),
        old,
        "same keys, same order"
    );
    let lost = serde_json::to_value(EpisodeRecord::lost(1, 2, 3)).unwrap();
    assert_eq!(lost["manual_reset"], "lost");
    assert!(serde_json::from_str::<EpisodeRecord>(r#"{"manual_reset":"crash"}"#).is_err());
}
