//! The benchmark's records: a realistic source record, an in-place fill and a checksum that
//! reads every byte, with a closed form for the expected total so a lost or corrupt record
//! shows.

use proto::Transition;

use transport::monotonic_ns;

/// A source record with a non-trivial pattern in every field.
pub(crate) fn source() -> Box<Transition> {
    let mut t = Transition::boxed_zero();
    for (i, v) in t.obs.iter_mut().enumerate() {
        *v = i as f32 * 0.25 - 3.0;
    }
    for (i, v) in t.next_obs.iter_mut().enumerate() {
        *v = i as f32 * -0.5 + 1.0;
    }
    let mut x = 0x9e37_79b9_7f4a_7c15u64;
    for b in t.bev.iter_mut() {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        *b = x as u8;
    }
    t.reward = 0.5;
    t.episode_id = 11;
    t.policy_version = 3;
    t.actor_id = 1;
    t.initial_state = 2;
    t.action = 1;
    t
}

/// Writes record `step` into `dst` as an actor would: observations, mask and scalars, then
/// the send stamp (last, so latency covers the whole write).
#[inline]
pub(crate) fn fill(dst: &mut Transition, src: &Transition, step: u32) {
    dst.obs = src.obs;
    dst.next_obs = src.next_obs;
    dst.bev.copy_from_slice(&src.bev);
    dst.reward = src.reward;
    dst.episode_id = src.episode_id;
    dst.policy_version = src.policy_version;
    dst.actor_id = src.actor_id;
    dst.initial_state = src.initial_state;
    dst.action = src.action;
    dst.flags = src.flags;
    dst.step = step;
    dst.stamp_ns = monotonic_ns();
}

/// Sums every byte of a record except the send stamp (which differs per run); linear in
/// `step`, so the total over steps `0..n` has a closed form ([`expected`]).
#[inline]
pub(crate) fn checksum(t: &Transition) -> u64 {
    let mut s = 0u64;
    for v in t.obs.iter().chain(t.next_obs.iter()) {
        s = s.wrapping_add(v.to_bits() as u64);
    }
    // One add per 8-byte word: vectorises, and any changed byte changes the sum.
    let mut words = 0u64;
    let mut chunks = t.bev.chunks_exact(8);
    for c in &mut chunks {
        let mut w = [0u8; 8];
        w.copy_from_slice(c);
        words = words.wrapping_add(u64::from_le_bytes(w));
    }
    for &b in chunks.remainder() {
        words = words.wrapping_add(b as u64);
    }
    s = s.wrapping_add(words);
    s.wrapping_add(t.reward.to_bits() as u64)
        .wrapping_add(t.step as u64)
        .wrapping_add(t.episode_id)
        .wrapping_add(t.policy_version)
        .wrapping_add(t.actor_id as u64)
        .wrapping_add(t.initial_state as u64)
        .wrapping_add(t.action as u64)
        .wrapping_add(t.flags.0 as u64)
}

/// The checksum total of records `0..n` filled from `src`.
pub(crate) fn expected(src: &Transition, n: u64) -> u64 {
    let mut zero_step = src.clone();
    zero_step.step = 0;
    let base = checksum(&zero_step);
    base.wrapping_mul(n)
        .wrapping_add(n.wrapping_mul(n.wrapping_sub(1)) / 2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn total_matches_the_closed_form_and_sees_every_byte() {
        let src = source();
        let mut dst = Transition::boxed_zero();
        let mut total = 0u64;
        for i in 0..5 {
            fill(&mut dst, &src, i);
            total = total.wrapping_add(checksum(&dst));
        }
        assert_eq!(total, expected(&src, 5));
        let before = checksum(&dst);
        dst.bev[proto::BEV_LEN - 1] ^= 1;
        assert_ne!(checksum(&dst), before);
    }
}
