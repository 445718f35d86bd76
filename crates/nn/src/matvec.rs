//! Batch-1 matrix-vector products `y = W·x (+ b)` for inference on one state, bit for bit
//! the numbers of [`crate::matmul::matmul_abt`] with one row (that is, of
//! [`crate::Dense::forward`] at batch 1), with no thread pool and no allocation per call.
//!
//! # Why it is exact
//!
//! `matmul_abt` at batch 1 computes every output as [`crate::matmul::dot`]: 16 lane sums
//! `acc[l] = Σ_c x[16c+l]·w[16c+l]` (c in order), a tail sum `t` over the last `k mod 16`
//! products (in order), and `((acc[0] + acc[1]) + … + acc[15]) + t`. [`MatVec`] keeps the
//! weights transposed in tiles of 64 outputs and performs exactly these operations, in this
//! order, for 16 to 64 outputs at once in SIMD registers: it vectorises across outputs, so no
//! horizontal reduction is needed. Rust never fuses a multiply and an add, so every
//! operation rounds as in `dot`.
//!
//! Zero inputs (most of a spike vector) are skipped. That is exact when every weight is
//! finite: a skipped product is ±0, and adding ±0 to an accumulator that started at +0 never
//! changes it (a sum that starts at +0 is never −0 under round-to-nearest). With a
//! non-finite weight (`0·∞` is NaN) nothing is skipped.
//!
//! Which SIMD instructions run is chosen at run time ([`simd_level`]); the numbers do not
//! depend on it.

use crate::dense::Dense;

/// Outputs per stored tile: the transposed weights are `[tiles][in][TILE]`.
const TILE: usize = 64;
/// Below this many outputs the plain row layout (one `dot` per output) is used.
const MIN_TILED: usize = 16;
/// Lane sums in [`crate::matmul::dot`].
const LANES: usize = crate::matmul::DOT_LANES;

/// The widest SIMD instruction set this CPU offers that the kernels use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SimdLevel {
    /// x86-64 with AVX-512F (16 f32 lanes).
    Avx512,
    /// x86-64 with AVX2 (8 f32 lanes).
    Avx2,
    /// Whatever the compile target guarantees (SSE2 on x86-64, NEON on aarch64).
    Baseline,
}

impl SimdLevel {
    /// A short name: `"avx512"`, `"avx2"`, or the target's baseline (`"sse2"`, `"neon"`,
    /// `"scalar"`).
    pub fn name(self) -> &'static str {
        match self {
            SimdLevel::Avx512 => "avx512",
            SimdLevel::Avx2 => "avx2",
            SimdLevel::Baseline if cfg!(target_arch = "x86_64") => "sse2",
            SimdLevel::Baseline if cfg!(target_arch = "aarch64") => "neon",
            SimdLevel::Baseline => "scalar",
        }
    }
}

/// The SIMD level the batch-1 kernels use on this CPU (detected at run time, cached).
pub fn simd_level() -> SimdLevel {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            return SimdLevel::Avx512;
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            return SimdLevel::Avx2;
        }
    }
    SimdLevel::Baseline
}

#[derive(Clone, Debug)]
enum Layout {
    /// `[out, in]` as stored by `Dense`: one `dot` per output (few outputs).
    Rows(Vec<f32>),
    /// `[tiles][in][TILE]`, outputs past `out` padded with zero weights.
    Tiles(Vec<f32>),
}

/// A dense layer prepared for batch-1 inference (a snapshot: later changes to the layer's
/// weights are not seen). See the module docs for why it equals `Dense::forward` exactly.
#[derive(Clone, Debug)]
pub struct MatVec {
    out_dim: usize,
    in_dim: usize,
    layout: Layout,
    bias: Option<Vec<f32>>,
    skip_zeros: bool,
    /// Nonzero input indices grouped by lane class (16 lane classes, then the tail).
    active: Vec<u32>,
    /// `starts[c]..starts[c + 1]`: the part of `active` in class `c`.
    starts: [usize; LANES + 2],
    /// Tile-padded output scratch.
    padded: Vec<f32>,
}

impl MatVec {
    /// Prepares `layer` (weights `[out, in]`, optional bias) for batch-1 products.
    pub fn new(layer: &Dense) -> Self {
        let (o, k) = (layer.out_dim(), layer.in_dim());
        let w = &layer.weight.value;
        let layout = if o < MIN_TILED {
            Layout::Rows(w.clone())
        } else {
            let tiles = o.div_ceil(TILE);
            let mut t = vec![0.0; tiles * k * TILE];
            for (j, row) in w.chunks_exact(k).enumerate() {
                let (tile, jj) = (j / TILE, j % TILE);
                for (i, &v) in row.iter().enumerate() {
                    t[(tile * k + i) * TILE + jj] = v;
                }
            }
            Layout::Tiles(t)
        };
        let padded = match layout {
            Layout::Rows(_) => Vec::new(),
            Layout::Tiles(_) => vec![0.0; o.div_ceil(TILE) * TILE],
        };
        MatVec {
            out_dim: o,
            in_dim: k,
            layout,
            bias: layer.bias.as_ref().map(|b| b.value.clone()),
            skip_zeros: w.iter().all(|v| v.is_finite()),
            active: Vec::with_capacity(k),
            starts: [0; LANES + 2],
            padded,
        }
    }

    /// Input width.
    pub fn in_dim(&self) -> usize {
        self.in_dim
    }

    /// Output width.
    pub fn out_dim(&self) -> usize {
        self.out_dim
    }

    /// `y = W·x + b` for one input `x` (`in` values) into `y` (`out` values, overwritten).
    ///
    /// # Panics
    /// If `x` or `y` has the wrong length.
    pub fn apply(&mut self, x: &[f32], y: &mut [f32]) {
        assert_eq!(x.len(), self.in_dim, "MatVec::apply: input is not [in]");
        assert_eq!(y.len(), self.out_dim, "MatVec::apply: output is not [out]");
        let level = simd_level();
        match &self.layout {
            Layout::Rows(w) => rows(level, w, x, y),
            Layout::Tiles(w) => {
                group_active(x, self.skip_zeros, &mut self.active, &mut self.starts);
                tiles(level, w, x, &self.active, &self.starts, &mut self.padded);
                y.copy_from_slice(&self.padded[..self.out_dim]);
            }
        }
        if let Some(b) = &self.bias {
            // Dense::forward starts from the bias and adds the product: b + d (IEEE addition
            // commutes, so `d += b` gives the same bits).
            for (v, b) in y.iter_mut().zip(b) {
                *v += b;
            }
        }
    }
}

/// Groups the input indices by `dot`'s summation: lane class `l` (indices `16c + l` of the
/// full chunks, in order), then the tail; zeros left out when `skip_zeros`.
fn group_active(x: &[f32], skip_zeros: bool, active: &mut Vec<u32>, starts: &mut [usize; 18]) {
    active.clear();
    let full = x.len() / LANES * LANES;
    for (l, start) in starts.iter_mut().enumerate().take(LANES) {
        *start = active.len();
        for i in (l..full).step_by(LANES) {
            if !skip_zeros || x[i] != 0.0 {
                active.push(i as u32);
            }
        }
    }
    starts[LANES] = active.len();
    for (i, &v) in x.iter().enumerate().skip(full) {
        if !skip_zeros || v != 0.0 {
            active.push(i as u32);
        }
    }
    starts[LANES + 1] = active.len();
}

fn rows(level: SimdLevel, w: &[f32], x: &[f32], y: &mut [f32]) {
    match level {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: simd_level() found AVX-512F on this CPU.
        SimdLevel::Avx512 => unsafe { rows_avx512(w, x, y) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: simd_level() found AVX2 on this CPU.
        SimdLevel::Avx2 => unsafe { rows_avx2(w, x, y) },
        _ => rows_generic(w, x, y),
    }
}

fn tiles(
    level: SimdLevel,
    w: &[f32],
    x: &[f32],
    active: &[u32],
    starts: &[usize; 18],
    y: &mut [f32],
) {
    match level {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: simd_level() found AVX-512F on this CPU.
        SimdLevel::Avx512 => unsafe { tiles_avx512(w, x, active, starts, y) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: simd_level() found AVX2 on this CPU.
        SimdLevel::Avx2 => unsafe { tiles_avx2(w, x, active, starts, y) },
        _ => tiles_generic::<16>(w, x, active, starts, y),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn rows_avx512(w: &[f32], x: &[f32], y: &mut [f32]) {
    rows_generic(w, x, y)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn rows_avx2(w: &[f32], x: &[f32], y: &mut [f32]) {
    rows_generic(w, x, y)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn tiles_avx512(w: &[f32], x: &[f32], active: &[u32], starts: &[usize; 18], y: &mut [f32]) {
    tiles_generic::<64>(w, x, active, starts, y)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn tiles_avx2(w: &[f32], x: &[f32], active: &[u32], starts: &[usize; 18], y: &mut [f32]) {
    tiles_generic::<32>(w, x, active, starts, y)
}

/// One `dot` per output row (the same code as `matmul::dot`, compiled for the caller's
/// instruction set).
#[inline(always)]
fn rows_generic(w: &[f32], x: &[f32], y: &mut [f32]) {
    let k = x.len();
    for (yj, row) in y.iter_mut().zip(w.chunks_exact(k)) {
        *yj = crate::matmul::dot(x, row);
    }
}

/// The tiled product, `S` outputs at a time (`S` divides `TILE`): for each class of
/// `active`, a fresh sum over its inputs, added to the running total (see the module docs).
#[inline(always)]
fn tiles_generic<const S: usize>(
    w: &[f32],
    x: &[f32],
    active: &[u32],
    starts: &[usize; 18],
    y: &mut [f32],
) {
    let k = x.len();
    for (wt, yt) in w.chunks_exact(k * TILE).zip(y.chunks_exact_mut(TILE)) {
        for (s, ys) in yt.chunks_exact_mut(S).enumerate() {
            let mut total = [-0.0f32; S];
            for class in 0..=LANES {
                let mut acc = [0.0f32; S];
                for &i in &active[starts[class]..starts[class + 1]] {
                    let i = i as usize;
                    let xi = x[i];
                    let row: &[f32; S] = wt[i * TILE + s * S..i * TILE + (s + 1) * S]
                        .try_into()
                        .expect("S divides TILE");
                    for j in 0..S {
                        acc[j] += xi * row[j];
                    }
                }
                for j in 0..S {
                    total[j] += acc[j];
                }
            }
            ys.copy_from_slice(&total);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::matmul::matmul_abt;
    use rand::{Rng, SeedableRng};

    /// `Dense::forward` at batch 1 and `MatVec::apply` on the same input, compared bit for bit.
    fn check(layer: &Dense, x: &[f32]) {
        let mut want = vec![0.0; layer.out_dim()];
        layer.forward(x, 1, &mut want);
        let mut got = vec![f32::NAN; layer.out_dim()];
        MatVec::new(layer).apply(x, &mut got);
        let bits = |v: &[f32]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            bits(&got),
            bits(&want),
            "in {} out {}",
            layer.in_dim(),
            layer.out_dim()
        );
    }

    #[test]
    fn equals_dense_forward_bit_for_bit_on_many_shapes() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for &(k, o) in &[
            (24, 128),
            (128, 128),
            (128, 2),
            (26, 128),
            (5, 3),
            (33, 70),
            (16, 16),
            (1, 200),
        ] {
            for bias in [false, true] {
                let layer = Dense::new(k, o, bias, &mut rng);
                for _ in 0..20 {
                    // Real inputs, spike-like inputs (0/1), and inputs with exact zeros.
                    let dense: Vec<f32> = (0..k).map(|_| rng.random_range(-3.0..3.0)).collect();
                    let spikes: Vec<f32> =
                        (0..k).map(|_| f32::from(rng.random::<bool>())).collect();
                    let sparse: Vec<f32> = dense
                        .iter()
                        .map(|&v| if v > 1.0 { v } else { 0.0 })
                        .collect();
                    for x in [&dense, &spikes, &sparse] {
                        check(&layer, x);
                    }
                }
            }
        }
    }

    #[test]
    fn non_finite_weights_propagate_as_in_the_row_product() {
        // 0·∞ = NaN in `dot`: the zero input must not be skipped then.
        let mut w = vec![1.0f32; 32 * 20];
        w[3] = f32::INFINITY; // output 0, input 3
        let layer = Dense::from_weights(w, 32, 20, None);
        let mut x = vec![1.0f32; 20];
        x[3] = 0.0;
        let mut got = vec![0.0; 32];
        MatVec::new(&layer).apply(&x, &mut got);
        assert!(got[0].is_nan(), "{}", got[0]);
        assert_eq!(got[1], 19.0);
        check(&layer, &x);
    }

    #[test]
    fn hand_computed_product() {
        // W = [[1, 2], [3, 4], ...] (20 outputs), x = [1, -1]: y_j = w_j0 − w_j1 = −1.
        let w: Vec<f32> = (0..40).map(|v| v as f32).collect();
        let layer = Dense::from_weights(w, 20, 2, Some(vec![0.5; 20]));
        let mut y = vec![0.0; 20];
        MatVec::new(&layer).apply(&[1.0, -1.0], &mut y);
        assert!(y.iter().all(|&v| v == -0.5), "{y:?}");
        let mut c = vec![0.0; 20];
        matmul_abt(&mut c, &[1.0, -1.0], &layer.weight.value, 1, 20, 2, false);
        assert!(c.iter().all(|&v| v == -1.0));
    }

    #[test]
    fn every_simd_level_gives_the_same_bits() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let layer = Dense::new(128, 128, false, &mut rng);
        let mv = MatVec::new(&layer);
        let Layout::Tiles(w) = &mv.layout else {
            panic!("128 outputs are tiled")
        };
        let x: Vec<f32> = (0..128).map(|_| f32::from(rng.random::<bool>())).collect();
        let (mut active, mut starts) = (Vec::new(), [0; 18]);
        group_active(&x, true, &mut active, &mut starts);
        let mut levels = vec![SimdLevel::Baseline];
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") {
                levels.push(SimdLevel::Avx2);
            }
            if std::arch::is_x86_feature_detected!("avx512f") {
                levels.push(SimdLevel::Avx512);
            }
        }
        let mut want = vec![0.0; 128];
        layer.forward(&x, 1, &mut want);
        for level in levels {
            let mut y = vec![0.0; 128];
            tiles(level, w, &x, &active, &starts, &mut y);
            assert!(y == want, "{level:?}");
            let mut r = vec![0.0; 128];
            rows(level, &layer.weight.value, &x, &mut r);
            assert!(r == want, "{level:?} rows");
        }
    }

    #[test]
    fn simd_level_has_a_name() {
        let n = simd_level().name();
        assert!(
            ["avx512", "avx2", "sse2", "neon", "scalar"].contains(&n),
            "{n}"
        );
    }
}
