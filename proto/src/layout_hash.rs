//! The layout hash: FNV-1a (64 bit) over a textual description of every payload's size,
//! alignment and field offsets, computed at compile time. Two builds agree on it only if
//! every shared-memory type has the same layout; [`layout_description`] prints the text.

use std::mem::{align_of, offset_of, size_of};

use crate::actor_to_learner::{BatchHeader, TransitionBatch};
use crate::curriculum_to_actor::InitialStateSet;
use crate::error::HandshakeError;
use crate::handshake::{Handshake, PROTOCOL_VERSION};
use crate::learner_status::LearnerStatus;
use crate::learner_to_actor::WeightBlobHeader;
use crate::transition::Transition;

struct TypeLayout {
    name: &'static str,
    size: usize,
    align: usize,
    fields: &'static [(&'static str, usize)],
}

macro_rules! layout {
    ($t:ty, $name:literal, [$($f:ident),* $(,)?]) => {
        TypeLayout {
            name: $name,
            size: size_of::<$t>(),
            align: align_of::<$t>(),
            fields: &[$((stringify!($f), offset_of!($t, $f))),*],
        }
    };
}

const LAYOUTS: &[TypeLayout] = &[
    layout!(
        Transition,
        "Transition",
        [
            obs,
            next_obs,
            reward,
            step,
            episode_id,
            policy_version,
            stamp_ns,
            actor_id,
            initial_state,
            action,
            flags,
            _reserved,
            bev
        ]
    ),
    layout!(
        Handshake,
        "Handshake",
        [protocol_version, _reserved, layout_hash]
    ),
    layout!(
        BatchHeader,
        "BatchHeader",
        [handshake, seq, stamp_ns, count, actor_id, incarnation]
    ),
    layout!(
        TransitionBatch,
        "TransitionBatch",
        [count, _reserved, records]
    ),
    layout!(
        WeightBlobHeader,
        "WeightBlobHeader",
        [handshake, version, blob_layout_hash, byte_len, stamp_ns]
    ),
    layout!(
        LearnerStatus,
        "LearnerStatus",
        [
            handshake,
            incarnation,
            updates,
            predictor_updates,
            received,
            lost,
            replay_len,
            policy_version,
            stamp_ns,
            acked,
            acked_incarnation
        ]
    ),
    layout!(
        InitialStateSet,
        "InitialStateSet",
        [version, count, scale_bits, ids]
    ),
];

const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const FNV_PRIME: u64 = 0x0000_0100_0000_01b3;

const fn feed_bytes(mut h: u64, bytes: &[u8]) -> u64 {
    let mut i = 0;
    while i < bytes.len() {
        h ^= bytes[i] as u64;
        h = h.wrapping_mul(FNV_PRIME);
        i += 1;
    }
    h
}

/// Feeds the decimal text of `n`.
const fn feed_decimal(mut h: u64, n: usize) -> u64 {
    let mut digits = [0u8; 20];
    let mut len = 0;
    let mut v = n;
    loop {
        digits[len] = b'0' + (v % 10) as u8;
        len += 1;
        v /= 10;
        if v == 0 {
            break;
        }
    }
    while len > 0 {
        len -= 1;
        h ^= digits[len] as u64;
        h = h.wrapping_mul(FNV_PRIME);
    }
    h
}

const fn compute() -> u64 {
    let mut h = FNV_OFFSET;
    let mut t = 0;
    while t < LAYOUTS.len() {
        let l = &LAYOUTS[t];
        h = feed_bytes(h, l.name.as_bytes());
        h = feed_bytes(h, b" size=");
        h = feed_decimal(h, l.size);
        h = feed_bytes(h, b" align=");
        h = feed_decimal(h, l.align);
        let mut f = 0;
        while f < l.fields.len() {
            h = feed_bytes(h, b" ");
            h = feed_bytes(h, l.fields[f].0.as_bytes());
            h = feed_bytes(h, b"@");
            h = feed_decimal(h, l.fields[f].1);
            f += 1;
        }
        h = feed_bytes(h, b"\n");
        t += 1;
    }
    h
}

/// The layout hash of this build (see the module doc).
pub const LAYOUT_HASH: u64 = compute();

/// The layout hash of this build.
pub const fn layout_hash() -> u64 {
    LAYOUT_HASH
}

/// The text the layout hash is computed over, one line per payload type:
/// `Name size=S align=A field@offset ...`.
pub fn layout_description() -> String {
    let mut s = String::new();
    for l in LAYOUTS {
        s.push_str(&format!("{} size={} align={}", l.name, l.size, l.align));
        for (f, off) in l.fields {
            s.push_str(&format!(" {f}@{off}"));
        }
        s.push('\n');
    }
    s
}

/// FNV-1a (64 bit) of `bytes`.
pub const fn fnv1a(bytes: &[u8]) -> u64 {
    feed_bytes(FNV_OFFSET, bytes)
}

impl Handshake {
    /// This build's handshake.
    pub const CURRENT: Handshake = Handshake {
        protocol_version: PROTOCOL_VERSION,
        _reserved: 0,
        layout_hash: LAYOUT_HASH,
    };

    /// Checks a peer's handshake against this build's.
    pub const fn check(&self) -> Result<(), HandshakeError> {
        self.check_against(&Handshake::CURRENT)
    }
}

impl Default for Handshake {
    /// This build's handshake, so a loaned sample's header is valid before it is touched.
    fn default() -> Self {
        Handshake::CURRENT
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn const_hash_is_the_hash_of_the_description() {
        assert_eq!(fnv1a(layout_description().as_bytes()), LAYOUT_HASH);
    }

    #[test]
    fn fnv1a_known_vectors() {
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a(b"foobar"), 0x8594_4171_f739_67e8);
    }

    /// Guards against an unnoticed layout change: if this fails, the wire layout changed.
    /// Bump `PROTOCOL_VERSION`, then update both pinned values here.
    #[test]
    fn layout_hash_is_pinned() {
        assert_eq!(crate::PROTOCOL_VERSION, 4);
        let expected = "Transition size=29288 align=8 obs@0 next_obs@512 reward@1024 step@1028 \
episode_id@1032 policy_version@1040 stamp_ns@1048 actor_id@1056 initial_state@1058 action@1060 \
flags@1061 _reserved@1062 bev@1064\n";
        assert!(
            layout_description().starts_with(expected),
            "{}",
            layout_description()
        );
        assert_eq!(
            LAYOUT_HASH,
            PINNED,
            "layout changed:\n{}",
            layout_description()
        );
    }

    const PINNED: u64 = 0x2f7b_c58a_92d0_cef7;
}
