//! Adam, fused: one pass over each tensor updates both moments and the value.

use crate::param::Param;
use rayon::prelude::*;

/// Tensors at least this long are updated on all threads (see `matmul::set_threads`).
const PARALLEL_MIN_LEN: usize = 1 << 16;

/// The per-step constants of the update.
#[derive(Clone, Copy)]
struct Hyper {
    b1: f32,
    b2: f32,
    step_size: f32,
    inv_sqrt_bc2: f32,
    eps: f32,
}

impl Hyper {
    /// The fused update of one contiguous piece of a tensor, compiled for the widest SIMD
    /// level of this CPU ([`crate::simd_level`]). The loop is memory- and `sqrt`/`div`-bound
    /// (a million Critic weights per update) and the baseline x86-64 build runs it 4 lanes
    /// wide. Every operation is IEEE-rounded at every width and nothing is fused, so the
    /// numbers do not depend on the level.
    fn apply(&self, w: &mut [f32], g: &[f32], m: &mut [f32], v: &mut [f32]) {
        #[cfg(target_arch = "x86_64")]
        match crate::simd_level() {
            // SAFETY: the level says this CPU has the instructions the function is built for.
            crate::SimdLevel::Avx512 => return unsafe { self.apply_avx512(w, g, m, v) },
            crate::SimdLevel::Avx2 => return unsafe { self.apply_avx2(w, g, m, v) },
            crate::SimdLevel::Baseline => {}
        }
        self.apply_generic(w, g, m, v)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    fn apply_avx512(&self, w: &mut [f32], g: &[f32], m: &mut [f32], v: &mut [f32]) {
        self.apply_generic(w, g, m, v)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn apply_avx2(&self, w: &mut [f32], g: &[f32], m: &mut [f32], v: &mut [f32]) {
        self.apply_generic(w, g, m, v)
    }

    #[inline(always)]
    fn apply_generic(&self, w: &mut [f32], g: &[f32], m: &mut [f32], v: &mut [f32]) {
        for (((w, &g), m), v) in w.iter_mut().zip(g).zip(m.iter_mut()).zip(v.iter_mut()) {
            // A weight whose gradient stays 0 (a dead unit) has m shrink by β₁ each step into
            // subnormal floats after ~800 steps, and subnormal arithmetic is ~100× slower on
            // x86: flush such moments to 0 (a change below 1e-38, far under f32 resolution).
            *m = flush_subnormal(self.b1 * *m + (1.0 - self.b1) * g);
            *v = flush_subnormal(self.b2 * *v + (1.0 - self.b2) * g * g);
            *w -= self.step_size * *m / (v.sqrt() * self.inv_sqrt_bc2 + self.eps);
        }
    }
}

/// Adam (Kingma & Ba) with PyTorch's defaults and update formula:
/// `m ← β₁m + (1−β₁)g`, `v ← β₂v + (1−β₂)g²`,
/// `w ← w − (lr / (1−β₁ᵗ)) · m / (√v / √(1−β₂ᵗ) + ε)`.
#[derive(Clone, Debug)]
pub struct Adam {
    /// Learning rate.
    pub lr: f32,
    /// First-moment decay β₁ (0.9).
    pub beta1: f32,
    /// Second-moment decay β₂ (0.999).
    pub beta2: f32,
    /// ε (1e-8).
    pub eps: f32,
    step: u64,
    m: Vec<Vec<f32>>,
    v: Vec<Vec<f32>>,
}

impl Adam {
    /// Adam for tensors of the given lengths (in the order `step` will receive them).
    pub fn new<'a>(params: impl IntoIterator<Item = &'a Param>, lr: f32) -> Self {
        let lens: Vec<usize> = params.into_iter().map(Param::len).collect();
        Adam {
            lr,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
            step: 0,
            m: lens.iter().map(|&n| vec![0.0; n]).collect(),
            v: lens.iter().map(|&n| vec![0.0; n]).collect(),
        }
    }

    /// Steps taken so far.
    pub fn steps(&self) -> u64 {
        self.step
    }

    /// The optimizer state: steps taken and the first and second moments per tensor
    /// (for checkpoints).
    pub fn state(&self) -> (u64, &[Vec<f32>], &[Vec<f32>]) {
        (self.step, &self.m, &self.v)
    }

    /// Restores a state from [`Adam::state`]; `false` (and no change) if the tensor count or
    /// any length differs from this optimizer's.
    pub fn set_state(&mut self, step: u64, m: Vec<Vec<f32>>, v: Vec<Vec<f32>>) -> bool {
        let fits = |x: &[Vec<f32>]| {
            x.len() == self.m.len() && x.iter().zip(&self.m).all(|(a, b)| a.len() == b.len())
        };
        if !fits(&m) || !fits(&v) {
            return false;
        }
        (self.step, self.m, self.v) = (step, m, v);
        true
    }

    /// One update of every tensor from its `grad` (the gradients are left as they are).
    ///
    /// # Panics
    /// If the tensors differ in number or length from those given to [`Adam::new`].
    pub fn step<'a>(&mut self, params: impl IntoIterator<Item = &'a mut Param>) {
        self.step += 1;
        let t = self.step as i32;
        let (b1, b2) = (self.beta1, self.beta2);
        let step_size = self.lr / (1.0 - b1.powi(t));
        let inv_sqrt_bc2 = 1.0 / (1.0 - b2.powi(t)).sqrt();
        let mut count = 0;
        for (i, p) in params.into_iter().enumerate() {
            count += 1;
            let (m, v) = (&mut self.m[i], &mut self.v[i]);
            assert_eq!(m.len(), p.len(), "Adam: tensor {i} changed length");
            let h = Hyper {
                b1,
                b2,
                step_size,
                inv_sqrt_bc2,
                eps: self.eps,
            };
            // Large tensors are memory-bound: split them over the threads (element-wise, so
            // the result does not depend on the split).
            let threads = crate::matmul::threads();
            if threads > 1 && p.len() >= PARALLEL_MIN_LEN {
                let chunk = p.len().div_ceil(threads);
                p.value
                    .par_chunks_mut(chunk)
                    .zip(p.grad.par_chunks(chunk))
                    .zip(m.par_chunks_mut(chunk))
                    .zip(v.par_chunks_mut(chunk))
                    .for_each(|(((w, g), m), v)| h.apply(w, g, m, v));
            } else {
                h.apply(&mut p.value, &p.grad, m, v);
            }
        }
        assert_eq!(
            count,
            self.m.len(),
            "Adam: got {count} tensors, built for {}",
            self.m.len()
        );
    }
}

/// `x`, or 0 when `x` is subnormal (|x| < `f32::MIN_POSITIVE`).
#[inline]
fn flush_subnormal(x: f32) -> f32 {
    if x.abs() < f32::MIN_POSITIVE { 0.0 } else { x }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The SIMD build of the update gives the scalar loop's bits (no fused multiply-add, no
    /// approximate square root), on lengths with and without a vector tail.
    #[test]
    fn simd_update_matches_the_plain_loop_bit_for_bit() {
        let h = Hyper {
            b1: 0.9,
            b2: 0.999,
            step_size: 1e-3 / (1.0 - 0.9f32.powi(3)),
            inv_sqrt_bc2: 1.0 / (1.0 - 0.999f32.powi(3)).sqrt(),
            eps: 1e-8,
        };
        for n in [1, 15, 16, 17, 1000] {
            let wave = |k: usize, f: f32| ((k + 1) as f32 * f).sin() * 0.3;
            let g: Vec<f32> = (0..n).map(|k| wave(k, 1.7)).collect();
            let start = |f: f32| -> Vec<f32> { (0..n).map(|k| wave(k, f).abs()).collect() };
            let (mut w1, mut m1, mut v1) = (start(0.3), start(0.5), start(0.9));
            let (mut w2, mut m2, mut v2) = (w1.clone(), m1.clone(), v1.clone());
            h.apply(&mut w1, &g, &mut m1, &mut v1);
            h.apply_generic(&mut w2, &g, &mut m2, &mut v2);
            let bits = |x: &[f32]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&w1), bits(&w2), "n = {n}");
            assert_eq!(bits(&m1), bits(&m2));
            assert_eq!(bits(&v1), bits(&v2));
            assert_ne!(bits(&w1), bits(&start(0.3)), "the update moved nothing");
        }
    }
}
