//! What crosses between hosts when actor hosts join a run over the network: the join
//! handshake, transition batches, latest values (weights, initial-state sets, learner status)
//! and an actor host's books. Every message is encoded with [`crate::codec`]; the run files
//! a message carries (the manifest, episode records, actor reports) travel as their JSON
//! text, written and read through [`crate::json_file`], so a host writes exactly the file
//! the other one would have.
//!
//! Key expressions (one run per listening learner host): `av/join` (queryable), and under
//! `av/<run id>/`: `batch/<host>` (transition batches), `latest/<kind>` (latest values, also a
//! queryable for joiners), `host/<host>` (episode records and books), `done` (an actor host's
//! last word, a query), `hosts/<host>` and `learner` (liveliness tokens).

use serde::{Deserialize, Serialize};

use crate::actor_to_learner::BatchHeader;
use crate::curriculum_to_actor::InitialStateSet;
use crate::handshake::Handshake;
use crate::layout::MAX_INITIAL_STATES;
use crate::learner_status::{LearnerStatus, MAX_ACTORS};
use crate::learner_to_actor::WeightBlobHeader;
use crate::transition::Transition;

/// The key of the join queryable (run-independent: a host learns the run id from the grant).
pub const JOIN_KEY: &str = "av/join";

/// The key expressions of one run.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RemoteKeys {
    root: String,
}

impl RemoteKeys {
    /// The keys of run `run_id` (a validated [`crate::RunId`]: no `/`, `*` or `$`).
    pub fn new(run_id: &crate::RunId) -> Self {
        RemoteKeys {
            root: format!("av/{run_id}"),
        }
    }

    /// Transition batches of actor host `host` → learner host.
    pub fn batches(&self, host: &str) -> String {
        format!("{}/batch/{host}", self.root)
    }

    /// Transition batches of every actor host.
    pub fn batches_all(&self) -> String {
        format!("{}/batch/*", self.root)
    }

    /// Latest value `kind`, learner host → actor hosts.
    pub fn latest(&self, kind: LatestKind) -> String {
        format!("{}/latest/{}", self.root, kind.name())
    }

    /// Every latest value (subscriptions and the joiner's query).
    pub fn latest_all(&self) -> String {
        format!("{}/latest/*", self.root)
    }

    /// Episode records and books of actor host `host`.
    pub fn host(&self, host: &str) -> String {
        format!("{}/host/{host}", self.root)
    }

    /// Episode records and books of every actor host.
    pub fn host_all(&self) -> String {
        format!("{}/host/*", self.root)
    }

    /// An actor host's final message (a query the learner host answers once it has filed it).
    pub fn done(&self) -> String {
        format!("{}/done", self.root)
    }

    /// Liveliness token of actor host `host`.
    pub fn alive(&self, host: &str) -> String {
        format!("{}/hosts/{host}", self.root)
    }

    /// Liveliness tokens of every actor host.
    pub fn alive_all(&self) -> String {
        format!("{}/hosts/*", self.root)
    }

    /// Liveliness token of the learner host.
    pub fn learner(&self) -> String {
        format!("{}/learner", self.root)
    }
}

/// A host name usable in a key expression: 1–64 bytes of `[A-Za-z0-9_.-]`.
pub fn check_host_name(host: &str) -> Result<(), String> {
    if host.is_empty() || host.len() > 64 {
        return Err(format!("host name {host:?}: 1 to 64 characters"));
    }
    match host
        .chars()
        .find(|c| !(c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.')))
    {
        Some(c) => Err(format!(
            "host name {host:?}: {c:?} is not allowed (letters, digits, '_', '-', '.')"
        )),
        None => Ok(()),
    }
}

/// The protocol facts of a peer, checked at the join (the per-sample [`Handshake`]'s content).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct WireHandshake {
    /// [`crate::PROTOCOL_VERSION`] of the sender.
    pub protocol_version: u32,
    /// [`crate::layout_hash()`] of the sender.
    pub layout_hash: u64,
}

impl WireHandshake {
    /// This build's.
    pub const CURRENT: WireHandshake = WireHandshake {
        protocol_version: Handshake::CURRENT.protocol_version,
        layout_hash: Handshake::CURRENT.layout_hash,
    };

    /// Checks a peer's facts against this build's.
    pub fn check(&self) -> Result<(), crate::HandshakeError> {
        Handshake {
            protocol_version: self.protocol_version,
            _reserved: 0,
            layout_hash: self.layout_hash,
        }
        .check()
    }
}

/// An actor host asks to join: who it is, what it runs, how many actors it brings.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct JoinRequest {
    /// The host's protocol facts.
    pub handshake: WireHandshake,
    /// Its name (unique among the run's hosts; [`check_host_name`]).
    pub host: String,
    /// Actor processes it offers to run.
    pub actors: u16,
}

/// The learner host's answer to a [`JoinRequest`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum JoinReply {
    /// Welcome: run these actor slots.
    Granted(JoinGrant),
    /// Not welcome, and why (a protocol mismatch, no free slot, a name in use, …).
    Refused {
        /// The learner host's protocol facts (for the joiner's error message).
        handshake: WireHandshake,
        /// Why, in words.
        reason: String,
    },
}

/// The run an actor host joins and the actor slots it runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JoinGrant {
    /// The learner host's protocol facts.
    pub handshake: WireHandshake,
    /// The run id (the key prefix of every other message).
    pub run_id: String,
    /// The run manifest, as the learner host's `manifest.json` holds it (JSON text).
    pub manifest_json: String,
    /// The slots: actor ids with what their episode logs hold so far.
    pub slots: Vec<SlotGrant>,
}

/// One actor slot granted to a host.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SlotGrant {
    /// The actor id.
    pub actor: u16,
    /// Its episode log so far, one JSON record per line (the host continues it: episode
    /// numbers and incarnations go on from there).
    pub log_lines: Vec<String>,
}

/// Which transition stream a batch belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum WireStream {
    /// Forward transitions (to the learner).
    Forward,
    /// Reset-phase states (to the curriculum daemon).
    ResetStates,
}

/// One transition batch of one actor process, as its publisher sent it on its host.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WireBatch {
    /// Its stream.
    pub stream: WireStream,
    /// The publisher's batch sequence number (gaps are batches lost before the bridge).
    pub seq: u64,
    /// The actor.
    pub actor_id: u16,
    /// Its process.
    pub incarnation: u16,
    /// The records.
    pub records: Vec<Transition>,
}

impl WireBatch {
    /// The batch a subscriber received with `header` (its records: `records`).
    pub fn new(stream: WireStream, header: &BatchHeader, records: &[Transition]) -> Self {
        WireBatch {
            stream,
            seq: header.seq,
            actor_id: header.actor_id,
            incarnation: header.incarnation,
            records: records.to_vec(),
        }
    }
}

/// Which latest value.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum LatestKind {
    /// Policy weights.
    Policy,
    /// RND predictor weights.
    Predictor,
    /// The informative initial-state set.
    InitialStates,
    /// The learner's status (progress and per-actor credit).
    Status,
}

impl LatestKind {
    /// Every kind.
    pub const ALL: [LatestKind; 4] = [
        LatestKind::Policy,
        LatestKind::Predictor,
        LatestKind::InitialStates,
        LatestKind::Status,
    ];

    /// Its key segment.
    pub fn name(self) -> &'static str {
        match self {
            LatestKind::Policy => "policy",
            LatestKind::Predictor => "predictor",
            LatestKind::InitialStates => "initial-states",
            LatestKind::Status => "status",
        }
    }
}

/// A latest value on the wire.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum WireLatest {
    /// A weight blob (policy or predictor).
    Weights {
        /// Which.
        kind: LatestKind,
        /// The learner's weight version.
        version: u64,
        /// The blob's own layout hash.
        blob_layout_hash: u64,
        /// The blob.
        bytes: Vec<u8>,
    },
    /// An initial-state set.
    InitialStates {
        /// The daemon's version.
        version: u64,
        /// `f32::to_bits` of the novelty scale (0: unknown).
        scale_bits: u32,
        /// The ids.
        ids: Vec<u16>,
    },
    /// The learner's status; per actor id `(acked incarnation, acked batches)`.
    Status {
        /// The learner process.
        incarnation: u64,
        /// SAC updates.
        updates: u64,
        /// RND predictor updates.
        predictor_updates: u64,
        /// Forward transitions received.
        received: u64,
        /// Transitions lost before the learner.
        lost: u64,
        /// Replay length.
        replay_len: u64,
        /// Newest policy version.
        policy_version: u64,
        /// Per actor id: the incarnation the ack is for (0: none) and the batches acked.
        acked: Vec<(u16, u64)>,
    },
}

impl WireLatest {
    /// Its kind.
    pub fn kind(&self) -> LatestKind {
        match self {
            WireLatest::Weights { kind, .. } => *kind,
            WireLatest::InitialStates { .. } => LatestKind::InitialStates,
            WireLatest::Status { .. } => LatestKind::Status,
        }
    }

    /// A weight blob as the weights service delivered it.
    pub fn weights(kind: LatestKind, header: &WeightBlobHeader, bytes: &[u8]) -> Self {
        WireLatest::Weights {
            kind,
            version: header.version,
            blob_layout_hash: header.blob_layout_hash,
            bytes: bytes.to_vec(),
        }
    }

    /// A set as the daemon published it.
    pub fn initial_states(set: &InitialStateSet) -> Self {
        WireLatest::InitialStates {
            version: set.version,
            scale_bits: set.scale_bits,
            ids: set.ids().to_vec(),
        }
    }

    /// A status as the learner published it (the stamp is the sender's clock and is left
    /// behind: the receiver stamps it again).
    pub fn status(s: &LearnerStatus) -> Self {
        WireLatest::Status {
            incarnation: s.incarnation,
            updates: s.updates,
            predictor_updates: s.predictor_updates,
            received: s.received,
            lost: s.lost,
            replay_len: s.replay_len,
            policy_version: s.policy_version,
            acked: s
                .acked_incarnation
                .iter()
                .zip(s.acked.iter())
                .map(|(&i, &a)| (i, a))
                .collect(),
        }
    }

    /// The set this value carries, if it is one (too many ids: an error).
    pub fn to_initial_states(
        &self,
    ) -> Option<Result<InitialStateSet, crate::InitialStateSetError>> {
        match self {
            WireLatest::InitialStates {
                version,
                scale_bits,
                ids,
            } => Some(InitialStateSet::new(*version, ids).map(|mut s| {
                s.scale_bits = *scale_bits;
                s
            })),
            _ => None,
        }
    }

    /// The status this value carries, if it is one, stamped `stamp_ns` (more actor ids than
    /// this build knows are refused).
    pub fn to_status(&self, stamp_ns: u64) -> Option<Result<LearnerStatus, String>> {
        let WireLatest::Status {
            incarnation,
            updates,
            predictor_updates,
            received,
            lost,
            replay_len,
            policy_version,
            acked,
        } = self
        else {
            return None;
        };
        if acked.len() > MAX_ACTORS {
            return Some(Err(format!(
                "status for {} actors, this build knows {MAX_ACTORS}",
                acked.len()
            )));
        }
        let mut s = LearnerStatus {
            incarnation: *incarnation,
            updates: *updates,
            predictor_updates: *predictor_updates,
            received: *received,
            lost: *lost,
            replay_len: *replay_len,
            policy_version: *policy_version,
            stamp_ns,
            ..LearnerStatus::default()
        };
        for (i, &(inc, a)) in acked.iter().enumerate() {
            s.acked_incarnation[i] = inc;
            s.acked[i] = a;
        }
        Some(Ok(s))
    }
}

const _: () = assert!(MAX_INITIAL_STATES <= u16::MAX as usize);

/// What an actor host's bridge forwarded of one actor process.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ForwardedBooks {
    /// The actor.
    pub actor: u16,
    /// Its process.
    pub incarnation: u16,
    /// Forward transitions sent on to the learner host.
    pub records: u64,
    /// Forward batches sent on.
    pub batches: u64,
    /// Forward batches missing from the process's sequence at the bridge (dropped on the
    /// actor host before they left it).
    pub lost_batches: u64,
    /// Reset-phase states sent on.
    pub reset_records: u64,
}

/// An actor host's message on `host/<host>`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum HostMessage {
    /// Line `index` (from 0) of actor `actor`'s episode log (JSON text of the record).
    Episode {
        /// The actor.
        actor: u16,
        /// Its line number in the log.
        index: u64,
        /// The record, as the log holds it.
        line: String,
    },
    /// What the host's bridge has forwarded so far (a heartbeat, once a second or so).
    Books(Vec<ForwardedBooks>),
    /// The host is starting process `incarnation` of actor `actor` (sent before it starts,
    /// so that the learner host knows which process a lost host took with it).
    Started {
        /// The actor.
        actor: u16,
        /// The process.
        incarnation: u16,
    },
}

/// An actor host's final message: its last books and every actor process's report.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HostDone {
    /// The host.
    pub host: String,
    /// Its episode logs' lines not yet acknowledged, as `(actor, index, line)`.
    pub episodes: Vec<(u16, u64, String)>,
    /// Every actor process report it holds (JSON text of each `ActorReport`).
    pub reports: Vec<String>,
    /// What its bridge forwarded in all.
    pub books: Vec<ForwardedBooks>,
}

/// What an actor host did in a run (`DIR/host-summary.json` on that host, and its
/// `spawn-actors --connect --json` output).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ActorHostSummary {
    /// The host's name in the run.
    pub host: String,
    /// The learner host's run id.
    pub run_id: String,
    /// The actor slots it ran.
    pub actors: Vec<u16>,
    /// Episodes its processes finished (lost ones not counted).
    pub episodes: u64,
    /// Forward transitions its actor processes sent (their reports).
    pub published: u64,
    /// Of those, refused by this host's transport (their reports).
    pub dropped: u64,
    /// Forward transitions its bridge sent on to the learner host.
    pub forwarded: u64,
    /// Actor processes restarted on this host.
    pub restarts: u32,
    /// Whether the learner host filed its final books.
    pub filed: bool,
    /// Seconds from start to end.
    pub wall_s: f64,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec;

    #[test]
    fn status_and_sets_round_trip_through_the_wire() {
        let mut s = LearnerStatus {
            incarnation: 3,
            updates: 10,
            ..LearnerStatus::default()
        };
        s.acked[5] = 17;
        s.acked_incarnation[5] = 2;
        let w = WireLatest::status(&s);
        let back: WireLatest = codec::decode(&codec::encode(&w).unwrap()).unwrap();
        let got = back.to_status(99).unwrap().unwrap();
        assert_eq!(got.acked_for(5, 2), Some(17));
        assert_eq!(got.updates, 10);
        assert_eq!(got.stamp_ns, 99);
        let set = InitialStateSet::new(4, &[1, 3]).unwrap().with_scale(0.5);
        let w = WireLatest::initial_states(&set);
        assert_eq!(w.to_initial_states().unwrap().unwrap(), set);
        assert!(w.to_status(0).is_none());
    }

    #[test]
    fn batches_and_join_messages_round_trip() {
        let mut t = Transition::boxed_zero();
        t.step = 7;
        t.bev[3] = 9;
        let header = BatchHeader {
            seq: 4,
            actor_id: 2,
            incarnation: 1,
            count: 1,
            ..BatchHeader::default()
        };
        let b = WireBatch::new(WireStream::Forward, &header, std::slice::from_ref(&*t));
        let back: WireBatch = codec::decode(&codec::encode(&b).unwrap()).unwrap();
        assert_eq!(back.records[0].step, 7);
        assert_eq!(back.records[0].bev[3], 9);
        assert_eq!((back.seq, back.actor_id, back.incarnation), (4, 2, 1));
        let r = JoinReply::Refused {
            handshake: WireHandshake::CURRENT,
            reason: "no".into(),
        };
        assert_eq!(
            codec::decode::<JoinReply>(&codec::encode(&r).unwrap()).unwrap(),
            r
        );
    }

    #[test]
    fn another_build_is_told_apart() {
        assert!(WireHandshake::CURRENT.check().is_ok());
        let other = WireHandshake {
            protocol_version: WireHandshake::CURRENT.protocol_version + 1,
            ..WireHandshake::CURRENT
        };
        assert!(other.check().is_err());
    }

    #[test]
    fn host_names_are_key_safe() {
        assert!(check_host_name("actor-host.1").is_ok());
        assert!(check_host_name("a/b").is_err());
        assert!(check_host_name("*").is_err());
        assert!(check_host_name("").is_err());
    }

    #[test]
    fn keys_live_under_the_run() {
        let k = RemoteKeys::new(&crate::RunId::new("r1").unwrap());
        assert_eq!(k.batches("h"), "av/r1/batch/h");
        assert_eq!(k.latest(LatestKind::Status), "av/r1/latest/status");
        assert_eq!(k.alive("h"), "av/r1/hosts/h");
    }
}
