//! Row-major f32 matrix products on the `gemm` crate, in the three shapes a dense layer needs:
//! forward `Y = X·Wᵀ`, input gradient `dX = dY·W`, weight gradient `dW = dYᵀ·X`.
//!
//! Every matrix is a row-major slice; the helpers check the sizes and then hand gemm the
//! strides, so no transpose is ever materialised. Single-row products (batch 1, the Actor at
//! run time) skip gemm: its setup costs more than the product itself.

use std::ops::Range;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Threads gemm may use (1 = `Parallelism::None`). Set once at start-up.
static THREADS: AtomicUsize = AtomicUsize::new(1);

/// Products smaller than this many multiply-adds run single-threaded: below it the
/// thread hand-off costs more than it saves (measured on the 2-core dev machine).
const PARALLEL_MIN_MACS: usize = 2_000_000;

/// Lets gemm use `threads` threads (through rayon's global pool) for large products.
///
/// Results do not depend on it: gemm splits the output between threads, never a reduction
/// (checked by `tests::thread_count_does_not_change_results`).
pub fn set_threads(threads: usize) {
    THREADS.store(threads.max(1), Ordering::Relaxed);
}

/// The thread count set by [`set_threads`] (default 1).
pub fn threads() -> usize {
    THREADS.load(Ordering::Relaxed)
}

fn parallelism(m: usize, n: usize, k: usize) -> gemm::Parallelism {
    let t = threads();
    if t > 1 && m * n * k >= PARALLEL_MIN_MACS {
        gemm::Parallelism::Rayon(t)
    } else {
        gemm::Parallelism::None
    }
}

/// A strided view: element `(i, j)` is `data[off + i*rs + j*cs]`.
#[derive(Clone, Copy)]
struct View {
    off: usize,
    rows: usize,
    cols: usize,
    rs: usize,
    cs: usize,
}

impl View {
    fn row_major(rows: usize, cols: usize) -> Self {
        View {
            off: 0,
            rows,
            cols,
            rs: cols,
            cs: 1,
        }
    }
    /// Columns `cols` of a row-major `[rows × row_len]` matrix; panics when they run past it.
    fn column_block(rows: usize, row_len: usize, cols: Range<usize>) -> Self {
        assert!(
            cols.end <= row_len,
            "matmul: column range outside the matrix"
        );
        View {
            off: cols.start,
            rows,
            cols: cols.len(),
            rs: row_len,
            cs: 1,
        }
    }
    fn transposed(self) -> Self {
        View {
            rows: self.cols,
            cols: self.rows,
            rs: self.cs,
            cs: self.rs,
            ..self
        }
    }
    /// Panics unless every element lies inside a slice of `len` values.
    fn check(&self, len: usize, what: &str) {
        if self.rows > 0 && self.cols > 0 {
            let last = self.off + (self.rows - 1) * self.rs + (self.cols - 1) * self.cs;
            assert!(
                last < len,
                "matmul: {what} needs {} values, slice has {len}",
                last + 1
            );
        }
    }
}

/// `c (+)= a·b` on views; `accumulate` adds to `c` instead of overwriting it.
fn gemm_views(c: &mut [f32], cv: View, a: &[f32], av: View, b: &[f32], bv: View, accumulate: bool) {
    let (m, k, n) = (av.rows, av.cols, bv.cols);
    assert_eq!(bv.rows, k, "matmul: inner dimensions differ");
    assert_eq!((cv.rows, cv.cols), (m, n), "matmul: output shape differs");
    cv.check(c.len(), "output");
    av.check(a.len(), "left operand");
    bv.check(b.len(), "right operand");
    if m == 0 || n == 0 {
        return;
    }
    if k == 0 {
        if !accumulate {
            for i in 0..m {
                for j in 0..n {
                    c[cv.off + i * cv.rs + j * cv.cs] = 0.0;
                }
            }
        }
        return;
    }
    // SAFETY: the views were bounds-checked above, `c` is borrowed mutably and so cannot
    // alias `a` or `b`, and gemm only reads `c` when `read_dst` is set.
    unsafe {
        gemm::gemm(
            m,
            n,
            k,
            c.as_mut_ptr().add(cv.off),
            cv.cs as isize,
            cv.rs as isize,
            accumulate,
            a.as_ptr().add(av.off),
            av.cs as isize,
            av.rs as isize,
            b.as_ptr().add(bv.off),
            bv.cs as isize,
            bv.rs as isize,
            1.0,
            1.0,
            false,
            false,
            false,
            parallelism(m, n, k),
        );
    }
}

/// `c (+)= a·bᵀ` with `a: [m×k]`, `b: [n×k]`, `c: [m×n]` (a layer's forward, `Y = X·Wᵀ`).
pub fn matmul_abt(
    c: &mut [f32],
    a: &[f32],
    b: &[f32],
    m: usize,
    n: usize,
    k: usize,
    accumulate: bool,
) {
    if m == 1 {
        assert!(
            a.len() >= k && b.len() >= n * k && c.len() >= n,
            "matmul: slice too short"
        );
        for (j, cj) in c[..n].iter_mut().enumerate() {
            let d = dot(&a[..k], &b[j * k..(j + 1) * k]);
            *cj = if accumulate { *cj + d } else { d };
        }
        return;
    }
    let bv = View::row_major(n, k).transposed();
    gemm_views(
        c,
        View::row_major(m, n),
        a,
        View::row_major(m, k),
        b,
        bv,
        accumulate,
    );
}

/// `c (+)= a·b` with `a: [m×k]`, `b: [k×n]`, `c: [m×n]` (input gradient, `dX = dY·W`).
pub fn matmul_ab(
    c: &mut [f32],
    a: &[f32],
    b: &[f32],
    m: usize,
    n: usize,
    k: usize,
    accumulate: bool,
) {
    gemm_views(
        c,
        View::row_major(m, n),
        a,
        View::row_major(m, k),
        b,
        View::row_major(k, n),
        accumulate,
    );
}

/// `c = a·b[:, cols]` with `a: [m×k]`, `b: [k×b_cols]` row-major, `c: [m×cols.len()]`:
/// the input gradient restricted to some input columns (the Critic's action input).
pub fn matmul_ab_cols(
    c: &mut [f32],
    a: &[f32],
    b: &[f32],
    m: usize,
    k: usize,
    b_cols: usize,
    cols: Range<usize>,
) {
    let n = cols.len();
    let bv = View::column_block(k, b_cols, cols);
    gemm_views(
        c,
        View::row_major(m, n),
        a,
        View::row_major(m, k),
        b,
        bv,
        false,
    );
}

/// `c (+)= aᵀ·b` with `a: [k×m]`, `b: [k×n]`, `c: [m×n]` (weight gradient, `dW = dYᵀ·X`).
pub fn matmul_atb(
    c: &mut [f32],
    a: &[f32],
    b: &[f32],
    m: usize,
    n: usize,
    k: usize,
    accumulate: bool,
) {
    let av = View::row_major(k, m).transposed();
    gemm_views(
        c,
        View::row_major(m, n),
        a,
        av,
        b,
        View::row_major(k, n),
        accumulate,
    );
}

/// `c = a[:, cols]ᵀ·b` with `a: [k×a_cols]`, `b: [k×n]` row-major, `c: [cols.len()×n]`:
/// the input gradient of some input features only, for feature-major batches (the Critic's
/// action input).
pub fn matmul_atb_cols(
    c: &mut [f32],
    a: &[f32],
    b: &[f32],
    k: usize,
    a_cols: usize,
    cols: Range<usize>,
    n: usize,
) {
    let m = cols.len();
    let av = View::column_block(k, a_cols, cols);
    gemm_views(
        c,
        View::row_major(m, n),
        a,
        av.transposed(),
        b,
        View::row_major(k, n),
        false,
    );
}

/// The lane count of [`dot`]'s accumulators, which [`crate::matvec`] follows.
pub(crate) const DOT_LANES: usize = 16;

/// Dot product with 16 independent accumulators so the compiler can vectorise it
/// (a single running sum is a serial dependency chain it may not reorder): lane sums
/// `acc[l] = Σ_c a[16c+l]·b[16c+l]`, then `((acc[0] + acc[1]) + … + acc[15]) + tail`.
/// [`crate::matvec::MatVec`] reproduces exactly this order. Always inlined, so that it is
/// compiled for the caller's target features (the SIMD variants of `matvec`).
#[inline(always)]
pub fn dot(a: &[f32], b: &[f32]) -> f32 {
    const LANES: usize = DOT_LANES;
    assert_eq!(a.len(), b.len());
    let mut acc = [0.0f32; LANES];
    let (ca, cb) = (a.chunks_exact(LANES), b.chunks_exact(LANES));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for l in 0..LANES {
            acc[l] += x[l] * y[l];
        }
    }
    let mut tail = 0.0;
    for (x, y) in ra.iter().zip(rb) {
        tail += x * y;
    }
    acc.iter().sum::<f32>() + tail
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Plain triple loop in f64, the reference for every shape.
    fn reference(
        a: &[f32],
        b: &[f32],
        m: usize,
        n: usize,
        k: usize,
        at: bool,
        bt: bool,
    ) -> Vec<f32> {
        let mut c = vec![0.0; m * n];
        for i in 0..m {
            for j in 0..n {
                let mut s = 0.0f64;
                for p in 0..k {
                    let x = if at { a[p * m + i] } else { a[i * k + p] };
                    let y = if bt { b[j * k + p] } else { b[p * n + j] };
                    s += x as f64 * y as f64;
                }
                c[i * n + j] = s as f32;
            }
        }
        c
    }

    fn data(len: usize, seed: u32) -> Vec<f32> {
        (0..len)
            .map(|i| (((i as u32).wrapping_mul(2654435761) ^ seed) % 1000) as f32 / 500.0 - 1.0)
            .collect()
    }

    fn close(x: &[f32], y: &[f32]) {
        for (p, q) in x.iter().zip(y) {
            assert!((p - q).abs() < 1e-4 * (1.0 + q.abs()), "{p} vs {q}");
        }
    }

    #[test]
    fn three_shapes_match_the_triple_loop() {
        for &(m, n, k) in &[(1, 5, 7), (3, 4, 5), (17, 9, 33), (64, 40, 24)] {
            let a = data(m * k, 1);
            let b = data(n * k, 2);
            let mut c = vec![0.0; m * n];
            matmul_abt(&mut c, &a, &b, m, n, k, false);
            close(&c, &reference(&a, &b, m, n, k, false, true));
            matmul_ab(&mut c, &a, &b, m, n, k, false);
            close(&c, &reference(&a, &b, m, n, k, false, false));
            matmul_atb(&mut c, &a, &b, m, n, k, false);
            close(&c, &reference(&a, &b, m, n, k, true, false));
            // accumulate = true adds to what is there
            let twice: Vec<f32> = reference(&a, &b, m, n, k, true, false)
                .iter()
                .map(|x| 2.0 * x)
                .collect();
            matmul_atb(&mut c, &a, &b, m, n, k, true);
            close(&c, &twice);
            let mut c = vec![1.0; m * n];
            matmul_abt(&mut c, &a, &b, m, n, k, true);
            let plus1: Vec<f32> = reference(&a, &b, m, n, k, false, true)
                .iter()
                .map(|x| x + 1.0)
                .collect();
            close(&c, &plus1);
            let mut c = vec![1.0; m * n];
            matmul_ab(&mut c, &a, &b, m, n, k, true);
            let plus1: Vec<f32> = reference(&a, &b, m, n, k, false, false)
                .iter()
                .map(|x| x + 1.0)
                .collect();
            close(&c, &plus1);
        }
    }

    #[test]
    fn column_slice_selects_columns() {
        let (m, k, bc) = (5, 6, 9);
        let a = data(m * k, 3);
        let b = data(k * bc, 4);
        let full = reference(&a, &b, m, bc, k, false, false);
        let mut c = vec![1.0; m * 2]; // overwritten
        matmul_ab_cols(&mut c, &a, &b, m, k, bc, 6..8);
        let want: Vec<f32> = (0..m)
            .flat_map(|i| [full[i * bc + 6], full[i * bc + 7]])
            .collect();
        close(&c, &want);
    }

    #[test]
    fn transposed_column_slice_selects_columns() {
        let (k, ac, n) = (6, 9, 5);
        let a = data(k * ac, 8);
        let b = data(k * n, 9);
        let full = reference(&a, &b, ac, n, k, true, false);
        let mut c = vec![1.0; 2 * n]; // overwritten
        matmul_atb_cols(&mut c, &a, &b, k, ac, 6..8, n);
        close(&c, &full[6 * n..8 * n]);
    }

    #[test]
    fn thread_count_does_not_change_results() {
        // The Critic's l2 at batch 256: forward, input gradient, weight gradient (k = batch,
        // where a split of the reduction would show).
        let (bt, o, i) = (256, 600, 802);
        let x = data(bt * i, 5);
        let w = data(o * i, 6);
        let dy = data(bt * o, 7);
        let run = |threads| {
            set_threads(threads);
            let mut y = vec![0.0; bt * o];
            let mut dx = vec![0.0; bt * i];
            let mut dw = vec![0.0; o * i];
            matmul_abt(&mut y, &x, &w, bt, o, i, false);
            matmul_ab(&mut dx, &dy, &w, bt, i, o, false);
            matmul_atb(&mut dw, &dy, &x, o, i, bt, false);
            set_threads(1);
            (y, dx, dw)
        };
        assert!(run(1) == run(2), "2 threads changed a result");
    }
}
