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
    /// The fused update of one contiguous piece of a tensor.
    fn apply(&self, w: &mut [f32], g: &[f32], m: &mut [f32], v: &mut [f32]) {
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
