//! A trainable tensor: its values and the gradient accumulated for them.

/// A trainable tensor (row-major) with a gradient buffer of the same length.
///
/// Backward passes *add* into `grad`; call [`Param::zero_grad`] before each new loss.
#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    /// Values, row-major.
    pub value: Vec<f32>,
    /// Accumulated gradient of the loss with respect to `value`.
    pub grad: Vec<f32>,
    /// Shape, outermost first (`[out, in]` for a weight matrix, as PyTorch stores it).
    pub shape: Vec<usize>,
}

impl Param {
    /// A parameter holding `value` with the given shape and a zero gradient.
    ///
    /// # Panics
    /// If `value.len()` is not the product of `shape`.
    pub fn new(value: Vec<f32>, shape: &[usize]) -> Self {
        assert_eq!(
            value.len(),
            shape.iter().product::<usize>(),
            "Param: value does not fit shape {shape:?}"
        );
        let grad = vec![0.0; value.len()];
        Param {
            value,
            grad,
            shape: shape.to_vec(),
        }
    }

    /// Number of scalars.
    pub fn len(&self) -> usize {
        self.value.len()
    }

    /// True when the parameter holds no scalar.
    pub fn is_empty(&self) -> bool {
        self.value.is_empty()
    }

    /// Sets the gradient to zero.
    pub fn zero_grad(&mut self) {
        self.grad.fill(0.0);
    }

    /// Projects onto `value ≥ 0` (the photonic hardware constraint): negative entries become 0.
    pub fn project_nonnegative(&mut self) {
        for w in &mut self.value {
            *w = w.max(0.0);
        }
    }
}
