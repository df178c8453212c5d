//! conv1 over the few pixels where a state differs from the normaliser's base image.
//!
//! A BEV is a mask of 0 / 255 values, and per pixel one of the two is far more frequent
//! (on rule-based drives 1.6–5.3 % of a state's values differ from the per-pixel majority,
//! mean per task: `cargo run --release -p novelty --example differing`). With `b` the base image
//! ([`Normaliser::base`]) and `n(·)` the per-pixel normalisation, the normalised input is
//! `n(b) + d` with `d = n(x) − n(b)` zero wherever `x = b`, and since conv1 is linear
//!
//! ```text
//! conv1(n(x)) = P(n(b)) · W1  +  Σ_{p : d_p ≠ 0} d_p · (row of W1 that pixel p meets, per output)
//! ```
//!
//! The first term is one `400 × 64C · 64C × 32` product per network and normalisation,
//! cached in the workspace under the generations of both; the second touches at most four
//! conv1 outputs per differing value (kernel 8, stride 4). conv1's weight gradient splits the
//! same way: `P(n(b))ᵀ · Σ_states ∂a1` once per shard plus the differing values' outer
//! products. Equal to the dense im2col product up to rounding (tests below); the scatter
//! adds without fused multiply-add, so it rounds alike on every CPU.

use std::sync::atomic::{AtomicU64, Ordering};

use super::im2col::conv1_patches;
use super::layout::{BEV_SIZE, C1, H1, H2, K1, K2, Layout, P1, S1};
use crate::normaliser::Normaliser;
use kernels::linalg::{Mat, matmul_into};

static GENERATION: AtomicU64 = AtomicU64::new(1);

/// A number no earlier call returned (process-wide): the generation of a normalisation or of
/// a network's weights, keying what is cached from them. Never 0 (0 is "nothing cached").
pub(crate) fn next_generation() -> u64 {
    GENERATION.fetch_add(1, Ordering::Relaxed)
}

/// Column blocks of 4 pixels per BEV row: a conv1 window (8 wide, stride 4) covers blocks
/// `w` and `w + 1` of each of its 8 rows.
const BLOCKS: usize = BEV_SIZE / S1;
/// Offsets per state: one per (row, block), and the end.
const CELLS: usize = BEV_SIZE * BLOCKS + 1;

/// The differing values of up to `cap` loaded states, and the cached base products.
#[derive(Debug)]
pub(crate) struct SparseInput {
    /// offset within its BEV row (`column · C + channel`) of every differing value, state
    /// after state, in pixel order
    pos: Vec<u32>,
    /// `n(x) − n(b)` there
    val: Vec<f32>,
    /// per state, `CELLS` offsets into `pos`: where the values of BEV row `r`, column block
    /// `k` begin (`r · BLOCKS + k`), then the state's end
    cells: Vec<u32>,
    /// column block of every offset within a BEV row (`offset / (S1 · C)`)
    block_of: Vec<u32>,
    /// states loaded
    loaded: usize,
    /// generation of the normalisation the states and `pbase` were loaded under (0: none)
    norm_gen: u64,
    /// conv1 patches of the normalised base image, `400 × 64C`
    pbase: Vec<f32>,
    /// `pbase · W1` of the target and of the predictor, `400 × 32` each, with the
    /// (normalisation, weights) generations they were computed under
    c0: [Vec<f32>; 2],
    c0_key: [(u64, u64); 2],
}

impl SparseInput {
    pub(crate) fn new(layout: &Layout, cap: usize) -> Self {
        let len = layout.bev_len();
        Self {
            pos: vec![0; cap * len],
            val: vec![0.0; cap * len],
            cells: vec![0; cap * CELLS],
            block_of: (0..BEV_SIZE * layout.channels())
                .map(|q| (q / (S1 * layout.channels())) as u32)
                .collect(),
            loaded: 0,
            norm_gen: 0,
            pbase: vec![0.0; P1 * layout.patch1()],
            c0: [vec![0.0; P1 * C1], vec![0.0; P1 * C1]],
            c0_key: [(0, 0); 2],
        }
    }

    /// Starts a new batch under `norm` (recomputing the base patches if it changed).
    pub(crate) fn begin(&mut self, layout: &Layout, norm: &Normaliser) {
        self.loaded = 0;
        if self.norm_gen != norm.generation() {
            conv1_patches(
                norm.base_normalised(),
                layout.channels(),
                1,
                &mut self.pbase,
            );
            self.norm_gen = norm.generation();
        }
    }

    /// Appends one state (after [`SparseInput::begin`] with the same `norm`; at most the
    /// capacity).
    pub(crate) fn push(&mut self, norm: &Normaliser, bev: &[u8]) {
        debug_assert_eq!(self.norm_gen, norm.generation());
        let s = self.loaded;
        let channels = bev.len() / (BEV_SIZE * BEV_SIZE);
        let base = norm.base();
        let mut cur = Cursor {
            k: if s == 0 {
                0
            } else {
                self.cells[s * CELLS - 1] as usize
            },
            cell: 0,
            cells: s * CELLS,
        };
        let row_len = BEV_SIZE * channels;
        for (r, (x, b)) in bev
            .chunks_exact(row_len)
            .zip(base.chunks_exact(row_len))
            .enumerate()
        {
            let (row_start, row_cell) = (r * row_len, r * BLOCKS);
            // Eight bytes at a time as one word: nearly every word equals the base's, and
            // the set bytes of `x ^ b` are the differing values, lowest address first.
            let words = x.chunks_exact(8).zip(b.chunks_exact(8));
            for (w, (xw, bw)) in words.enumerate() {
                let xv = u64::from_le_bytes(word(xw));
                let mut diff = xv ^ u64::from_le_bytes(word(bw));
                while diff != 0 {
                    let o = (diff.trailing_zeros() / 8) as usize;
                    diff &= !(0xff << (o * 8));
                    let q = w * 8 + o;
                    let cell = row_cell + self.block_of[q] as usize;
                    self.record(norm, row_start, q, cell, (xv >> (o * 8)) as u8, &mut cur);
                }
            }
            let tail = row_len - row_len % 8;
            for (q, (&xi, &bi)) in x.iter().zip(b).enumerate().skip(tail) {
                if xi != bi {
                    let cell = row_cell + self.block_of[q] as usize;
                    self.record(norm, row_start, q, cell, xi, &mut cur);
                }
            }
        }
        let end = cur.k as u32;
        self.cells[cur.cells + cur.cell..(s + 1) * CELLS].fill(end);
        self.loaded += 1;
    }

    /// Value `x` at offset `q` of the BEV row starting at `row_start`, in column block `cell`.
    #[inline]
    fn record(
        &mut self,
        norm: &Normaliser,
        row_start: usize,
        q: usize,
        cell: usize,
        x: u8,
        cur: &mut Cursor,
    ) {
        let p = row_start + q;
        let d = norm.normalise_at(p, x) - norm.base_normalised()[p];
        if d == 0.0 {
            return; // both ends of the clip
        }
        // the values arrive in pixel order, so cells only move forwards
        self.cells[cur.cells + cur.cell..cur.cells + cell + 1].fill(cur.k as u32);
        cur.cell = cell + 1;
        self.pos[cur.k] = q as u32;
        self.val[cur.k] = d;
        cur.k += 1;
    }

    /// Makes `c0[net]` equal `pbase · w1` for weights of generation `weights_gen`.
    fn ensure_c0(&mut self, layout: &Layout, net: usize, w1: &[f32], weights_gen: u64) {
        let key = (self.norm_gen, weights_gen);
        if self.c0_key[net] != key {
            matmul_into(
                &mut self.c0[net],
                Mat::rows(&self.pbase, P1, layout.patch1()),
                Mat::rows(w1, layout.patch1(), C1),
                false,
            );
            self.c0_key[net] = key;
        }
    }

    /// State `s`'s values: positions, values, and its cell offsets.
    fn state(&self, s: usize) -> State<'_> {
        State {
            pos: &self.pos,
            val: &self.val,
            cells: &self.cells[s * CELLS..(s + 1) * CELLS],
        }
    }
}

/// Eight bytes of a `chunks_exact(8)` chunk as an array.
#[inline]
fn word(c: &[u8]) -> [u8; 8] {
    let mut w = [0; 8];
    w.copy_from_slice(c);
    w
}

/// Where [`SparseInput::push`] is.
struct Cursor {
    /// next free value slot
    k: usize,
    /// next cell offset of this state to fill
    cell: usize,
    /// this state's first cell
    cells: usize,
}

#[derive(Clone, Copy)]
struct State<'a> {
    pos: &'a [u32],
    val: &'a [f32],
    cells: &'a [u32],
}

impl State<'_> {
    /// Values in BEV row `r` that conv1 window column `w` covers (blocks `w`, `w + 1`).
    #[inline(always)]
    fn window_row(&self, r: usize, w: usize) -> std::ops::Range<usize> {
        self.cells[r * BLOCKS + w] as usize..self.cells[r * BLOCKS + w + 2] as usize
    }
}

/// conv1's output row for output pixel `(h, w)`: conv2's `(oy2, ox2, kh2, kw2)` order, as
/// [`conv1_patches`] lays them out.
#[inline(always)]
fn out_row(h: usize, w: usize) -> usize {
    ((h / K2) * H2 + w / K2) * (K2 * K2) + (h % K2) * K2 + w % K2
}

/// conv1 before bias and ReLU of the first `n` loaded states into `a1` (`n·400 × 32`, rows in
/// [`conv1_patches`]' order), for the network `net` (0 target, 1 predictor) with weights
/// `w1` of generation `weights_gen`.
pub(crate) fn conv1_forward(
    layout: &Layout,
    sp: &mut SparseInput,
    net: usize,
    w1: &[f32],
    weights_gen: u64,
    n: usize,
    a1: &mut [f32],
) {
    debug_assert!(n <= sp.loaded);
    sp.ensure_c0(layout, net, w1, weights_gen);
    let channels = layout.channels();
    for s in 0..n {
        let out = &mut a1[s * P1 * C1..(s + 1) * P1 * C1];
        forward_rows(sp.state(s), channels, &sp.c0[net], w1, out);
    }
}

/// conv1's weight gradient over the first `n` loaded states into `gw1` (overwritten), from
/// `ga1` (`n·400 × 32`, the gradient at conv1's output after the ReLU mask); `sum` is
/// `400 × 32` scratch.
pub(crate) fn conv1_weight_grad(
    layout: &Layout,
    sp: &SparseInput,
    n: usize,
    ga1: &[f32],
    sum: &mut [f32],
    gw1: &mut [f32],
) {
    sum.fill(0.0);
    for g in ga1[..n * P1 * C1].chunks_exact(P1 * C1) {
        for (a, b) in sum.iter_mut().zip(g) {
            *a += b;
        }
    }
    matmul_into(
        gw1,
        Mat::rows(&sp.pbase, P1, layout.patch1()).t(),
        Mat::rows(sum, P1, C1),
        false,
    );
    let channels = layout.channels();
    for s in 0..n {
        let g = &ga1[s * P1 * C1..(s + 1) * P1 * C1];
        backward_rows(sp.state(s), channels, g, gw1);
    }
}

/// [`forward_body`] compiled for AVX-512 or AVX2 where the CPU has it (the same additions in
/// the same order either way — no fused multiply-add — so the same result).
fn forward_rows(st: State<'_>, channels: usize, c0: &[f32], w1: &[f32], out: &mut [f32]) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU supports the feature this function was compiled for.
            return unsafe { forward_avx512(st, channels, c0, w1, out) };
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports the feature this function was compiled for.
            return unsafe { forward_avx2(st, channels, c0, w1, out) };
        }
    }
    forward_body(st, channels, c0, w1, out);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn forward_avx512(st: State<'_>, channels: usize, c0: &[f32], w1: &[f32], out: &mut [f32]) {
    forward_body(st, channels, c0, w1, out);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn forward_avx2(st: State<'_>, channels: usize, c0: &[f32], w1: &[f32], out: &mut [f32]) {
    forward_body(st, channels, c0, w1, out);
}

/// [`backward_body`], dispatched like [`forward_rows`].
fn backward_rows(st: State<'_>, channels: usize, ga1: &[f32], gw1: &mut [f32]) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: as above.
            return unsafe { backward_avx512(st, channels, ga1, gw1) };
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: as above.
            return unsafe { backward_avx2(st, channels, ga1, gw1) };
        }
    }
    backward_body(st, channels, ga1, gw1);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn backward_avx512(st: State<'_>, channels: usize, ga1: &[f32], gw1: &mut [f32]) {
    backward_body(st, channels, ga1, gw1);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn backward_avx2(st: State<'_>, channels: usize, ga1: &[f32], gw1: &mut [f32]) {
    backward_body(st, channels, ga1, gw1);
}

#[inline(always)]
fn row(m: &[f32], i: usize) -> &[f32; C1] {
    m[i * C1..(i + 1) * C1]
        .try_into()
        .unwrap_or_else(|_| unreachable!("rows are C1 wide"))
}

#[inline(always)]
fn row_mut(m: &mut [f32], i: usize) -> &mut [f32; C1] {
    (&mut m[i * C1..(i + 1) * C1])
        .try_into()
        .unwrap_or_else(|_| unreachable!("rows are C1 wide"))
}

/// Per output pixel: its base product plus every covered value times its kernel row,
/// accumulated in registers and stored once.
#[inline(always)]
fn forward_body(st: State<'_>, channels: usize, c0: &[f32], w1: &[f32], out: &mut [f32]) {
    for h in 0..H1 {
        for w in 0..H1 {
            let o = out_row(h, w);
            let mut acc = *row(c0, o);
            // a value at row offset q meets kernel row kh·K1·C + q − S1·w·C
            let left = S1 * w * channels;
            for kh in 0..K1 {
                let top = kh * K1 * channels;
                for e in st.window_row(S1 * h + kh, w) {
                    let (q, v) = (st.pos[e] as usize, st.val[e]);
                    for (a, b) in acc.iter_mut().zip(row(w1, top + q - left)) {
                        *a += v * b;
                    }
                }
            }
            *row_mut(out, o) = acc;
        }
    }
}

/// Per output pixel with a non-zero gradient: every covered value times it, added to the
/// value's kernel row (distinct rows within one window).
#[inline(always)]
fn backward_body(st: State<'_>, channels: usize, ga1: &[f32], gw1: &mut [f32]) {
    for h in 0..H1 {
        for w in 0..H1 {
            let g = *row(ga1, out_row(h, w));
            if g.iter().all(|&x| x == 0.0) {
                continue; // a dead ReLU
            }
            let left = S1 * w * channels;
            for kh in 0..K1 {
                let top = kh * K1 * channels;
                for e in st.window_row(S1 * h + kh, w) {
                    let (q, v) = (st.pos[e] as usize, st.val[e]);
                    for (a, b) in row_mut(gw1, top + q - left).iter_mut().zip(&g) {
                        *a += v * b;
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use kernels::rng::{Rng64, SplitMix64};

    /// Masks with about `density` of their values set, a normaliser that has seen them.
    fn masks(layout: &Layout, n: usize, density: f32, seed: u64) -> (Vec<u8>, Normaliser) {
        let mut rng = SplitMix64::new(seed);
        let len = layout.bev_len();
        // a fixed "road" half set in most states, plus random sparse values
        let bevs: Vec<u8> = (0..n * len)
            .map(|i| {
                let p = i % len;
                let road = (p / (BEV_SIZE * layout.channels())) < 40
                    && p.is_multiple_of(layout.channels());
                let flip = rng.next_f32() < density;
                if road != flip { 255 } else { 0 }
            })
            .collect();
        let mut norm = Normaliser::new(len);
        for s in bevs.chunks_exact(len) {
            norm.update(s);
        }
        (bevs, norm)
    }

    fn rel(a: &[f32], b: &[f32]) -> f64 {
        let num: f64 = a.iter().zip(b).map(|(x, y)| f64::from(x - y).powi(2)).sum();
        let den: f64 = b.iter().map(|y| f64::from(*y).powi(2)).sum();
        (num / den.max(1e-300)).sqrt()
    }

    #[test]
    fn sparse_conv1_equals_the_dense_product() {
        for channels in [1, 4] {
            let layout = Layout::new(channels).unwrap();
            let n = 3;
            let (bevs, norm) = masks(&layout, n, 0.05, 7 + channels as u64);
            let len = layout.bev_len();
            let mut rng = SplitMix64::new(3);
            let w1: Vec<f32> = (0..layout.patch1() * C1)
                .map(|_| rng.next_f32() - 0.5)
                .collect();
            let mut sp = SparseInput::new(&layout, n);
            sp.begin(&layout, &norm);
            for s in bevs.chunks_exact(len) {
                sp.push(&norm, s);
            }
            let loaded = sp.cells[n * CELLS - 1] as usize;
            assert!(
                loaded < n * len / 5,
                "masks this sparse load sparsely: {loaded}"
            );
            let mut a1 = vec![0.0; n * P1 * C1];
            conv1_forward(&layout, &mut sp, 0, &w1, next_generation(), n, &mut a1);

            let mut xn = vec![0.0; n * len];
            for (x, o) in bevs.chunks_exact(len).zip(xn.chunks_exact_mut(len)) {
                norm.normalise(x, o);
            }
            let mut p1 = vec![0.0; n * P1 * layout.patch1()];
            conv1_patches(&xn, channels, n, &mut p1);
            let mut dense = vec![0.0; n * P1 * C1];
            matmul_into(
                &mut dense,
                Mat::rows(&p1, n * P1, layout.patch1()),
                Mat::rows(&w1, layout.patch1(), C1),
                false,
            );
            let e = rel(&a1, &dense);
            assert!(e < 1e-5, "C={channels}: conv1 relative error {e}");

            let ga1: Vec<f32> = (0..n * P1 * C1).map(|_| rng.next_f32() - 0.5).collect();
            let mut sum = vec![0.0; P1 * C1];
            let mut gw = vec![0.0; layout.patch1() * C1];
            conv1_weight_grad(&layout, &sp, n, &ga1, &mut sum, &mut gw);
            let mut gd = vec![0.0; layout.patch1() * C1];
            matmul_into(
                &mut gd,
                Mat::rows(&p1, n * P1, layout.patch1()).t(),
                Mat::rows(&ga1, n * P1, C1),
                false,
            );
            let e = rel(&gw, &gd);
            assert!(
                e < 1e-5,
                "C={channels}: conv1 weight gradient relative error {e}"
            );
        }
    }

    #[test]
    fn any_bytes_load_exactly_and_the_cache_follows_the_generations() {
        // not masks: every value differs somewhere; the result is still the dense product
        let layout = Layout::new(2).unwrap();
        let len = layout.bev_len();
        let mut rng = SplitMix64::new(5);
        let bev: Vec<u8> = (0..len).map(|_| (rng.next_u64() % 256) as u8).collect();
        let mut norm = Normaliser::new(len);
        norm.update(&bev);
        norm.update(&vec![17; len]);
        let w1: Vec<f32> = (0..layout.patch1() * C1)
            .map(|_| rng.next_f32() - 0.5)
            .collect();
        let mut w1b = w1.clone();
        w1b[0] += 1.0;
        let dense = |norm: &Normaliser, w: &[f32]| {
            let mut xn = vec![0.0; len];
            norm.normalise(&bev, &mut xn);
            let mut p1 = vec![0.0; P1 * layout.patch1()];
            conv1_patches(&xn, 2, 1, &mut p1);
            let mut out = vec![0.0; P1 * C1];
            matmul_into(
                &mut out,
                Mat::rows(&p1, P1, layout.patch1()),
                Mat::rows(w, layout.patch1(), C1),
                false,
            );
            out
        };
        let mut sp = SparseInput::new(&layout, 1);
        let mut a1 = vec![0.0; P1 * C1];
        let g1 = next_generation();
        sp.begin(&layout, &norm);
        sp.push(&norm, &bev);
        conv1_forward(&layout, &mut sp, 1, &w1, g1, 1, &mut a1);
        assert!(rel(&a1, &dense(&norm, &w1)) < 1e-5);
        // new weights under a new generation
        let g2 = next_generation();
        sp.begin(&layout, &norm);
        sp.push(&norm, &bev);
        conv1_forward(&layout, &mut sp, 1, &w1b, g2, 1, &mut a1);
        assert!(rel(&a1, &dense(&norm, &w1b)) < 1e-5);
        // a moved normaliser: new base patches and products
        norm.update(&vec![200; len]);
        sp.begin(&layout, &norm);
        sp.push(&norm, &bev);
        conv1_forward(&layout, &mut sp, 1, &w1b, g2, 1, &mut a1);
        assert!(rel(&a1, &dense(&norm, &w1b)) < 1e-5);
    }

    #[test]
    fn window_rows_hold_exactly_the_covered_values() {
        let layout = Layout::new(3).unwrap();
        let len = layout.bev_len();
        let (bevs, norm) = masks(&layout, 3, 0.1, 4);
        let mut sp = SparseInput::new(&layout, 1);
        sp.begin(&layout, &norm);
        sp.push(&norm, &bevs[..len]);
        let st = sp.state(0);
        let total = st.cells[CELLS - 1] as usize;
        assert!(total > 100, "{total} values");
        // each value's BEV row, from the row-start offsets
        let mut row_of = vec![usize::MAX; total];
        for q in 0..BEV_SIZE {
            let (a, b) = (st.cells[q * BLOCKS], st.cells[(q + 1) * BLOCKS]);
            for r in &mut row_of[a as usize..b as usize] {
                *r = q;
            }
        }
        assert!(row_of.iter().all(|&q| q < BEV_SIZE));
        for r in 0..BEV_SIZE {
            for w in 0..H1 {
                let inside: Vec<usize> = st.window_row(r, w).collect();
                let expect: Vec<usize> = (0..total)
                    .filter(|&e| {
                        let c = st.pos[e] as usize / 3; // 3 channels
                        row_of[e] == r && c >= S1 * w && c < S1 * w + K1
                    })
                    .collect();
                assert_eq!(inside, expect, "row {r}, window column {w}");
            }
        }
    }
}
