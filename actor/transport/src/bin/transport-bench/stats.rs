//! Latency percentiles and rates.

/// p50 and p99 of `ns` in microseconds (nearest rank); zeros for no samples.
pub(crate) fn p50_p99_us(ns: &mut [u64]) -> (f64, f64) {
    if ns.is_empty() {
        return (0.0, 0.0);
    }
    ns.sort_unstable();
    let at = |q: f64| {
        let i = ((q * ns.len() as f64).ceil() as usize).clamp(1, ns.len()) - 1;
        ns[i] as f64 / 1e3
    };
    (at(0.50), at(0.99))
}

/// Throughput of `records` records of `record_bytes` in `ns` nanoseconds: (msgs/s, GB/s).
pub(crate) fn rates(records: u64, record_bytes: usize, ns: u64) -> (f64, f64) {
    let s = ns.max(1) as f64 / 1e9;
    let msgs = records as f64 / s;
    (msgs, msgs * record_bytes as f64 / 1e9)
}

#[cfg(test)]
mod tests {
    #[test]
    fn nearest_rank() {
        let mut v: Vec<u64> = (1..=100).map(|x| x * 1000).collect();
        assert_eq!(super::p50_p99_us(&mut v), (50.0, 99.0));
        assert_eq!(super::p50_p99_us(&mut []), (0.0, 0.0));
    }
}
