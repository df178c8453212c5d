//! The physical limit: copying the same record bytes into a ring of destination records as
//! large as the shared-memory pool the iceoryx2 path cycles through.

use proto::Transition;

use crate::record::{fill, source};
use transport::monotonic_ns;

/// Copies `n` records into a ring of `ring` slots; returns elapsed nanoseconds.
pub(crate) fn run(n: u64, ring: usize) -> u64 {
    let src = source();
    let mut slots: Vec<Box<Transition>> =
        (0..ring.max(1)).map(|_| Transition::boxed_zero()).collect();
    let len = slots.len();
    let t0 = monotonic_ns();
    for i in 0..n {
        fill(&mut slots[i as usize % len], &src, i as u32);
    }
    let dt = monotonic_ns() - t0;
    // Keep the copies observable so they are not optimised away.
    let sink: u64 = slots.iter().map(|s| s.stamp_ns & 1).sum();
    std::hint::black_box(sink);
    dt
}
