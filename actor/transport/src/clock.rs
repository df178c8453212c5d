//! A host-wide monotonic clock: `CLOCK_MONOTONIC` nanoseconds, comparable between processes
//! (unlike `std::time::Instant`, which cannot be sent).

/// `CLOCK_MONOTONIC` now, in nanoseconds.
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; CLOCK_MONOTONIC is always supported on
    // Linux, so the call cannot fail and only writes `ts`.
    unsafe {
        libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts);
    }
    (ts.tv_sec as u64)
        .wrapping_mul(1_000_000_000)
        .wrapping_add(ts.tv_nsec as u64)
}

#[cfg(test)]
mod tests {
    /// The clock runs at the rate of real time, in nanoseconds: a 30 ms sleep measures
    /// between 30 ms and a generous 2 s (a clock in other units, or one that stalls or goes
    /// back, fails), and it agrees with `Instant` (the same `CLOCK_MONOTONIC`) to within 5 ms.
    #[test]
    fn counts_real_nanoseconds_and_never_goes_back() {
        let (a, i0) = (super::monotonic_ns(), std::time::Instant::now());
        std::thread::sleep(std::time::Duration::from_millis(30));
        let (b, di) = (super::monotonic_ns(), i0.elapsed().as_nanos() as u64);
        let dt = b.checked_sub(a).expect("went back");
        assert!((30_000_000..2_000_000_000).contains(&dt), "{dt} ns");
        assert!(dt.abs_diff(di) < 5_000_000, "{dt} vs Instant's {di}");
    }
}
