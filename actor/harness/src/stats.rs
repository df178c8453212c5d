//! Mean, sample standard deviation, the 95 % confidence interval of a mean, and the median
//! over seeds, for the tables and the figures.

/// Mean and sample standard deviation (n − 1; 0 for a single value) of `v`.
pub fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = if v.len() > 1 {
        v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (m, var.sqrt())
}

/// Half-width of the 95 % confidence interval of the mean of `v` (Student's t with
/// `n − 1` degrees of freedom; 0 for a single value).
pub fn ci95(v: &[f64]) -> f64 {
    // t_{0.975, k} for k = 1..=10, then the normal quantile as the floor.
    const T: [f64; 10] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
    ];
    let n = v.len();
    if n < 2 {
        return 0.0;
    }
    let t = T
        .get(n - 2)
        .copied()
        .unwrap_or(1.96 + 2.4 / (n as f64 - 1.0));
    t * mean_std(v).1 / (n as f64).sqrt()
}

/// Median of sorted, non-empty `v` (the mean of the middle two for an even count).
pub fn median_sorted(v: &[f64]) -> f64 {
    let mid = v.len() / 2;
    if v.len().is_multiple_of(2) {
        (v[mid - 1] + v[mid]) / 2.0
    } else {
        v[mid]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sample_std_and_both_medians() {
        let (m, s) = mean_std(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(m, 2.5);
        assert!((s - 1.290_994_448_7).abs() < 1e-9, "{s}");
        assert_eq!(mean_std(&[5.0]), (5.0, 0.0));
        assert_eq!(median_sorted(&[1.0, 2.0, 10.0]), 2.0);
        assert_eq!(median_sorted(&[1.0, 2.0, 4.0, 10.0]), 3.0);
    }
}
