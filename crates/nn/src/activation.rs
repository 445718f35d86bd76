//! Element-wise activations, forward in place and backward from the saved output.

/// `x ← max(x, 0)`.
pub fn relu(x: &mut [f32]) {
    for v in x {
        *v = v.max(0.0);
    }
}

/// `d ← d · [y > 0]`, with `y` the ReLU *output* (ReLU'(0) taken as 0, as PyTorch does).
pub fn relu_backward(y: &[f32], d: &mut [f32]) {
    assert_eq!(y.len(), d.len());
    for (g, &v) in d.iter_mut().zip(y) {
        if v <= 0.0 {
            *g = 0.0;
        }
    }
}

/// `x ← tanh(x)`.
pub fn tanh(x: &mut [f32]) {
    for v in x {
        *v = v.tanh();
    }
}

/// `d ← d · (1 − y²)`, with `y` the tanh *output*.
pub fn tanh_backward(y: &[f32], d: &mut [f32]) {
    assert_eq!(y.len(), d.len());
    for (g, &v) in d.iter_mut().zip(y) {
        *g *= 1.0 - v * v;
    }
}
