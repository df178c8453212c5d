//! Initial weights of both networks.
//!
//! - [`Init::Orthogonal`] (the default): every weight matrix orthogonal with gain √2 and
//!   zero biases, as Burda et al.'s RND initialises its target and predictor. With ReLU
//!   layers and a normalised input this keeps activations at unit scale through the stack,
//!   so `‖f̂ − f‖` starts large (the networks disagree on every state) and falls by orders of
//!   magnitude only where the predictor is trained: raw novelty itself has a scale on which
//!   fixed thresholds mean something.
//! - [`Init::Uniform`]: PyTorch's default for `Conv2d`/`Linear` (weights and biases uniform
//!   in `±1/√fan_in`), the first design; its raw errors start below 1 and are mostly a
//!   constant offset the predictor removes within a few updates.

use crate::config::Init;

use super::layout::Layout;
use kernels::rng::Rng64;

impl Layout {
    /// Fresh parameters of one network under `init`, in storage order.
    pub(crate) fn init_with(&self, init: Init, rng: &mut impl Rng64) -> Vec<f32> {
        match init {
            Init::Uniform => self.init(rng),
            Init::Orthogonal => {
                let mut p = Vec::with_capacity(self.param_count());
                for (name, rows, cols, _) in self.tensors() {
                    if name.ends_with(".bias") {
                        p.extend(std::iter::repeat_n(0.0, rows * cols));
                    } else {
                        p.extend(orthogonal(rows, cols, std::f64::consts::SQRT_2, rng));
                    }
                }
                p
            }
        }
    }
}

/// A `rows × cols` matrix (row-major) with orthonormal rows or columns — whichever are
/// fewer — times `gain`: Gram–Schmidt (twice, for accuracy) on Gaussian draws.
pub(crate) fn orthogonal(rows: usize, cols: usize, gain: f64, rng: &mut impl Rng64) -> Vec<f32> {
    // Orthonormalise the `k` shorter vectors of length `n`.
    let (k, n) = if rows <= cols {
        (rows, cols)
    } else {
        (cols, rows)
    };
    let mut v: Vec<f64> = (0..k * n).map(|_| gaussian(rng)).collect();
    for i in 0..k {
        for _pass in 0..2 {
            for j in 0..i {
                let dot: f64 = (0..n).map(|t| v[i * n + t] * v[j * n + t]).sum();
                for t in 0..n {
                    v[i * n + t] -= dot * v[j * n + t];
                }
            }
        }
        let norm = (0..n)
            .map(|t| v[i * n + t] * v[i * n + t])
            .sum::<f64>()
            .sqrt();
        for t in 0..n {
            v[i * n + t] /= norm.max(1e-12);
        }
    }
    let mut out = vec![0.0f32; rows * cols];
    for r in 0..rows {
        for c in 0..cols {
            let x = if rows <= cols {
                v[r * n + c]
            } else {
                v[c * n + r]
            };
            out[r * cols + c] = (x * gain) as f32;
        }
    }
    out
}

/// A standard normal draw (Box–Muller).
fn gaussian(rng: &mut impl Rng64) -> f64 {
    let u1 = (f64::from(rng.next_f32()) + 1e-9).min(1.0);
    let u2 = f64::from(rng.next_f32());
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

#[cfg(test)]
mod tests {
    use super::*;
    use kernels::rng::SplitMix64;

    #[test]
    fn orthogonal_matrices_have_orthonormal_short_side_times_gain() {
        let mut rng = SplitMix64::new(7);
        for (rows, cols) in [(64, 32), (32, 64), (16, 16)] {
            let m = orthogonal(rows, cols, 2.0, &mut rng);
            let (k, n) = if rows <= cols {
                (rows, cols)
            } else {
                (cols, rows)
            };
            let at = |i: usize, t: usize| {
                f64::from(if rows <= cols {
                    m[i * cols + t]
                } else {
                    m[t * cols + i]
                })
            };
            for i in 0..k {
                for j in 0..k {
                    let dot: f64 = (0..n).map(|t| at(i, t) * at(j, t)).sum();
                    let want = if i == j { 4.0 } else { 0.0 };
                    assert!((dot - want).abs() < 1e-3, "{rows}x{cols} ({i},{j}): {dot}");
                }
            }
        }
    }

    #[test]
    fn orthogonal_init_zeroes_biases_and_is_seeded() {
        let l = Layout::new(4).unwrap();
        let a = l.init_with(Init::Orthogonal, &mut SplitMix64::new(1));
        let b = l.init_with(Init::Orthogonal, &mut SplitMix64::new(1));
        assert_eq!(a, b);
        assert_eq!(a.len(), l.param_count());
        let p = l.split(&a);
        assert!(p.b1.iter().chain(p.b5).all(|&x| x == 0.0));
        assert!(p.w1.iter().any(|&x| x != 0.0));
    }
}
