//! Patch extraction for conv1 and conv3 and the scatter-add (col2im) for conv3's input
//! gradient. conv2 needs none: its stride equals its kernel, and conv1's patch rows are ordered
//! so that conv1's output matrix *is* conv2's patch matrix.

use super::layout::{BEV_SIZE, C2, H2, H3, K1, K2, K3, P1, P2, P3, PATCH3, S1};

/// conv1 patches of `n` normalised NHWC states `xn` into `p1` (`n·400 × 64C`).
///
/// Row order is `(state, oy2, ox2, kh2, kw2)` where conv1's output pixel is
/// `(oy2·4 + kh2, ox2·4 + kw2)`: then conv1's output rows 16·r .. 16·r+16 are exactly the 4 × 4
/// × 32 window conv2's output `r` reads, in conv2's `(kh, kw, c)` patch order.
pub(crate) fn conv1_patches(xn: &[f32], channels: usize, n: usize, p1: &mut [f32]) {
    let row_len = K1 * channels; // one kernel row of a patch: 8 pixels × C, contiguous in xn
    let patch = K1 * row_len;
    let state_len = BEV_SIZE * BEV_SIZE * channels;
    let mut r = 0;
    for s in 0..n {
        let x = &xn[s * state_len..(s + 1) * state_len];
        for oy2 in 0..H2 {
            for ox2 in 0..H2 {
                for kh2 in 0..K2 {
                    for kw2 in 0..K2 {
                        let (h, w) = (oy2 * K2 + kh2, ox2 * K2 + kw2);
                        let dst = &mut p1[r * patch..(r + 1) * patch];
                        for kh in 0..K1 {
                            let src = ((h * S1 + kh) * BEV_SIZE + w * S1) * channels;
                            dst[kh * row_len..(kh + 1) * row_len]
                                .copy_from_slice(&x[src..src + row_len]);
                        }
                        r += 1;
                    }
                }
            }
        }
    }
    debug_assert_eq!(r, n * P1);
}

/// conv3 patches (3 × 3 × 64, stride 1) of `n` NHWC `5 × 5 × 64` maps `a2` into `p3`
/// (`n·9 × 576`).
pub(crate) fn conv3_patches(a2: &[f32], n: usize, p3: &mut [f32]) {
    let run = K3 * C2; // 3 pixels × 64 channels, contiguous in a2
    for s in 0..n {
        for oy in 0..H3 {
            for ox in 0..H3 {
                let r = (s * P3) + oy * H3 + ox;
                let dst = &mut p3[r * PATCH3..(r + 1) * PATCH3];
                for kh in 0..K3 {
                    let src = (s * P2 + (oy + kh) * H2 + ox) * C2;
                    dst[kh * run..(kh + 1) * run].copy_from_slice(&a2[src..src + run]);
                }
            }
        }
    }
}

/// The adjoint of [`conv3_patches`]: `ga2 = Σ` of patch gradients `gp3` scattered back onto
/// the `n × 5 × 5 × 64` map (overwrites `ga2`).
pub(crate) fn conv3_patches_adjoint(gp3: &[f32], n: usize, ga2: &mut [f32]) {
    let run = K3 * C2;
    ga2[..n * P2 * C2].fill(0.0);
    for s in 0..n {
        for oy in 0..H3 {
            for ox in 0..H3 {
                let r = (s * P3) + oy * H3 + ox;
                let src = &gp3[r * PATCH3..(r + 1) * PATCH3];
                for kh in 0..K3 {
                    let d = (s * P2 + (oy + kh) * H2 + ox) * C2;
                    for (g, v) in ga2[d..d + run]
                        .iter_mut()
                        .zip(&src[kh * run..(kh + 1) * run])
                    {
                        *g += v;
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conv3_adjoint_is_the_transpose() {
        // <P x, g> == <x, P^T g> for random x, g
        let n = 2;
        let x: Vec<f32> = (0..n * P2 * C2)
            .map(|i| ((i * 7919) % 101) as f32 / 50.0 - 1.0)
            .collect();
        let g: Vec<f32> = (0..n * P3 * PATCH3)
            .map(|i| ((i * 104_729) % 97) as f32 / 48.0 - 1.0)
            .collect();
        let mut px = vec![0.0; n * P3 * PATCH3];
        conv3_patches(&x, n, &mut px);
        let mut ptg = vec![0.0; n * P2 * C2];
        conv3_patches_adjoint(&g, n, &mut ptg);
        let lhs: f64 = px
            .iter()
            .zip(&g)
            .map(|(a, b)| f64::from(*a) * f64::from(*b))
            .sum();
        let rhs: f64 = x
            .iter()
            .zip(&ptg)
            .map(|(a, b)| f64::from(*a) * f64::from(*b))
            .sum();
        assert!(
            (lhs - rhs).abs() < 1e-6 * lhs.abs().max(1.0),
            "{lhs} vs {rhs}"
        );
    }

    #[test]
    fn conv1_patch_rows_cover_every_output_pixel_once() {
        // tag every input pixel with its (row, col); check patch (kh=0, kw=0) of each row
        let c = 1;
        let xn: Vec<f32> = (0..BEV_SIZE * BEV_SIZE).map(|i| i as f32).collect();
        let mut p1 = vec![0.0; P1 * K1 * K1 * c];
        conv1_patches(&xn, c, 1, &mut p1);
        let mut seen = vec![false; P1];
        for r in 0..P1 {
            let v = p1[r * K1 * K1] as usize;
            let (y, x) = (v / BEV_SIZE, v % BEV_SIZE);
            assert_eq!((y % S1, x % S1), (0, 0));
            let pix = (y / S1) * 20 + x / S1;
            assert!(!seen[pix]);
            seen[pix] = true;
        }
        assert!(seen.iter().all(|&s| s));
    }
}
