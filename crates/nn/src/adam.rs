//! Adam, fused: one pass over each tensor updates both moments and the value.

use crate::param::Param;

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
            for (((w, &g), m), v) in p
                .value
                .iter_mut()
                .zip(&p.grad)
                .zip(m.iter_mut())
                .zip(v.iter_mut())
            {
                *m = b1 * *m + (1.0 - b1) * g;
                *v = b2 * *v + (1.0 - b2) * g * g;
                *w -= step_size * *m / (v.sqrt() * inv_sqrt_bc2 + self.eps);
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
