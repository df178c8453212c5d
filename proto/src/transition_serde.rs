//! serde for [`crate::Transition`], for the serialised path (the socket baseline of the transport
//! benchmark, recordings). serde's derives stop at 32-element arrays, so the arrays are
//! written by hand: policy vectors as fixed tuples of f32, the BEV mask as one byte string.
//! Fields travel in declaration order as a sequence; this suits the project's codec
//! (bincode, not self-describing), not map-based formats.

use serde::de::{self, SeqAccess, Visitor};
use serde::ser::{SerializeStruct, SerializeTuple};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::layout::{BEV_LEN, POLICY_OBS_LEN};
use crate::transition::{Transition, TransitionFlags};

const FIELDS: &[&str] = &[
    "obs",
    "next-obs",
    "reward",
    "step",
    "episode-id",
    "policy-version",
    "stamp-ns",
    "actor-id",
    "initial-state",
    "action",
    "flags",
    "bev",
];

struct Floats<'a>(&'a [f32; POLICY_OBS_LEN]);

impl Serialize for Floats<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut t = s.serialize_tuple(POLICY_OBS_LEN)?;
        for v in self.0 {
            t.serialize_element(v)?;
        }
        t.end()
    }
}

struct Bytes<'a>(&'a [u8]);

impl Serialize for Bytes<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_bytes(self.0)
    }
}

impl Serialize for Transition {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut st = s.serialize_struct("Transition", FIELDS.len())?;
        st.serialize_field("obs", &Floats(&self.obs))?;
        st.serialize_field("next-obs", &Floats(&self.next_obs))?;
        st.serialize_field("reward", &self.reward)?;
        st.serialize_field("step", &self.step)?;
        st.serialize_field("episode-id", &self.episode_id)?;
        st.serialize_field("policy-version", &self.policy_version)?;
        st.serialize_field("stamp-ns", &self.stamp_ns)?;
        st.serialize_field("actor-id", &self.actor_id)?;
        st.serialize_field("initial-state", &self.initial_state)?;
        st.serialize_field("action", &self.action)?;
        st.serialize_field("flags", &self.flags.0)?;
        st.serialize_field("bev", &Bytes(&self.bev))?;
        st.end()
    }
}

struct FloatsIn([f32; POLICY_OBS_LEN]);

impl<'de> Deserialize<'de> for FloatsIn {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = FloatsIn;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                write!(f, "{POLICY_OBS_LEN} f32")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<FloatsIn, A::Error> {
                let mut out = [0.0f32; POLICY_OBS_LEN];
                for (i, slot) in out.iter_mut().enumerate() {
                    *slot = seq
                        .next_element()?
                        .ok_or_else(|| de::Error::invalid_length(i, &self))?;
                }
                Ok(FloatsIn(out))
            }
        }
        d.deserialize_tuple(POLICY_OBS_LEN, V)
    }
}

/// The BEV mask, boxed so decoding does not move 28 KB through several stack frames.
struct BevIn(Box<[u8; BEV_LEN]>);

impl<'de> Deserialize<'de> for BevIn {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl V {
            fn take<E: de::Error>(self, v: &[u8]) -> Result<BevIn, E> {
                let arr: Box<[u8; BEV_LEN]> = v
                    .to_vec()
                    .into_boxed_slice()
                    .try_into()
                    .map_err(|_| E::invalid_length(v.len(), &self))?;
                Ok(BevIn(arr))
            }
        }
        impl<'de> Visitor<'de> for V {
            type Value = BevIn;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                write!(f, "{BEV_LEN} bytes")
            }
            fn visit_bytes<E: de::Error>(self, v: &[u8]) -> Result<BevIn, E> {
                self.take(v)
            }
            fn visit_byte_buf<E: de::Error>(self, v: Vec<u8>) -> Result<BevIn, E> {
                let len = v.len();
                v.into_boxed_slice()
                    .try_into()
                    .map(BevIn)
                    .map_err(|_| E::invalid_length(len, &self))
            }
        }
        d.deserialize_bytes(V)
    }
}

impl<'de> Deserialize<'de> for Transition {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Transition;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a transition record as a sequence of its fields")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Transition, A::Error> {
                fn next<'de, T: Deserialize<'de>, A: SeqAccess<'de>>(
                    seq: &mut A,
                    i: usize,
                ) -> Result<T, A::Error> {
                    seq.next_element()?
                        .ok_or_else(|| de::Error::invalid_length(i, &"12 transition fields"))
                }
                let obs: FloatsIn = next(&mut seq, 0)?;
                let next_obs: FloatsIn = next(&mut seq, 1)?;
                let reward = next(&mut seq, 2)?;
                let step = next(&mut seq, 3)?;
                let episode_id = next(&mut seq, 4)?;
                let policy_version = next(&mut seq, 5)?;
                let stamp_ns = next(&mut seq, 6)?;
                let actor_id = next(&mut seq, 7)?;
                let initial_state = next(&mut seq, 8)?;
                let action = next(&mut seq, 9)?;
                let flags = TransitionFlags(next(&mut seq, 10)?);
                let bev: BevIn = next(&mut seq, 11)?;
                Ok(Transition {
                    obs: obs.0,
                    next_obs: next_obs.0,
                    reward,
                    step,
                    episode_id,
                    policy_version,
                    stamp_ns,
                    actor_id,
                    initial_state,
                    action,
                    flags,
                    _reserved: [0; 2],
                    bev: *bev.0,
                })
            }
        }
        d.deserialize_struct("Transition", FIELDS, V)
    }
}
