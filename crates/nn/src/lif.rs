//! Leaky integrate-and-fire neurons over `T` time steps, with surrogate-gradient BPTT.
//!
//! Forward, per neuron, from `v₀ = 0`:
//!
//! ```text
//! u_t = β·v_{t−1} + I_t          membrane before the spike decision
//! s_t = H(u_t − V_th)            spike (H(x) = 1 for x > 0, else 0)
//! v_t = u_t − V_th·s_t           reset by subtraction
//! ```
//!
//! Backward replaces `H'` by a [`Surrogate`] `σ'(x)`, `x = u − V_th`, and runs back in time:
//!
//! ```text
//! du_t = ds_t·σ'(x_t) + dv_t·(1 − V_th·σ'(x_t)·[reset not detached])
//! dI_t = du_t,   dv_{t−1} = β·du_t,   dv_{T−1} = 0
//! ```
//!
//! Sequences are stored time-major: `[T, rows]` with `rows = batch × neurons`, so the next
//! layer can process all `T·batch` rows in one matrix product.

/// A surrogate derivative for the Heaviside spike function; `slope` is α, `x = u − V_th`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Surrogate {
    /// `σ'(x) = (α/2) / (1 + (π·α·x/2)²)`, the derivative of `σ(x) = atan(π·α·x/2)/π + ½`.
    ArcTan {
        /// α; larger is sharper.
        slope: f32,
    },
    /// `σ'(x) = 1 / (1 + α·|x|)²`, the derivative of `σ(x) = x / (1 + α·|x|) + ½`.
    FastSigmoid {
        /// α; larger is sharper.
        slope: f32,
    },
}

impl Surrogate {
    /// The surrogate derivative `σ'(x)`.
    pub fn grad(&self, x: f32) -> f32 {
        match *self {
            Surrogate::ArcTan { slope } => {
                let z = std::f32::consts::FRAC_PI_2 * slope * x;
                0.5 * slope / (1.0 + z * z)
            }
            Surrogate::FastSigmoid { slope } => {
                let d = 1.0 + slope * x.abs();
                1.0 / (d * d)
            }
        }
    }

    /// The smooth function `σ(x)` whose derivative is [`Surrogate::grad`]. Used as the spike
    /// function only in gradient checks, where the forward pass must be differentiable.
    pub fn smooth(&self, x: f32) -> f32 {
        match *self {
            Surrogate::ArcTan { slope } => {
                (std::f32::consts::FRAC_PI_2 * slope * x).atan() / std::f32::consts::PI + 0.5
            }
            Surrogate::FastSigmoid { slope } => x / (1.0 + slope * x.abs()) + 0.5,
        }
    }

    /// A short name for files and logs: `"arctan"` or `"fast-sigmoid"`.
    pub fn name(&self) -> &'static str {
        match self {
            Surrogate::ArcTan { .. } => "arctan",
            Surrogate::FastSigmoid { .. } => "fast-sigmoid",
        }
    }

    /// The slope α.
    pub fn slope(&self) -> f32 {
        match *self {
            Surrogate::ArcTan { slope } | Surrogate::FastSigmoid { slope } => slope,
        }
    }

    /// The surrogate called `name` (see [`Surrogate::name`]) with slope α, if the name is known.
    pub fn from_name(name: &str, slope: f32) -> Option<Self> {
        match name {
            "arctan" => Some(Surrogate::ArcTan { slope }),
            "fast-sigmoid" => Some(Surrogate::FastSigmoid { slope }),
            _ => None,
        }
    }
}

/// A layer of LIF neurons (no parameters of its own: the currents come from a dense layer).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lif {
    /// Membrane decay β per step.
    pub beta: f32,
    /// Firing threshold V_th.
    pub v_th: f32,
    /// Surrogate used for the spike derivative.
    pub surrogate: Surrogate,
    /// Treat the reset term `V_th·s_t` as a constant in backward (snnTorch's and the PyTorch
    /// reference's choice). Default `true`.
    pub detach_reset: bool,
    /// Use the smooth `σ` instead of `H` as the spike function in forward. Only for gradient
    /// checks against finite differences; `false` for real use.
    pub smooth_forward: bool,
}

impl Lif {
    /// LIF neurons with reset detached and Heaviside spikes.
    pub fn new(beta: f32, v_th: f32, surrogate: Surrogate) -> Self {
        Lif {
            beta,
            v_th,
            surrogate,
            detach_reset: true,
            smooth_forward: false,
        }
    }

    fn spike(&self, x: f32) -> f32 {
        if self.smooth_forward {
            self.surrogate.smooth(x)
        } else if x > 0.0 {
            1.0
        } else {
            0.0
        }
    }

    /// Runs `steps` steps. `current` is `[steps, rows]`, or `[rows]` to feed the same current at
    /// every step (direct encoding). Writes the spikes and the pre-reset membrane `u`, both
    /// `[steps, rows]` (backward needs `u`).
    pub fn forward(&self, current: &[f32], steps: usize, spikes: &mut [f32], membrane: &mut [f32]) {
        let rows = check_sizes(current, steps, spikes.len(), membrane.len());
        let repeated = current.len() == rows;
        for t in 0..steps {
            let i_t = if repeated {
                current
            } else {
                &current[t * rows..(t + 1) * rows]
            };
            for (r, &i) in i_t.iter().enumerate() {
                let k = t * rows + r;
                // v_{t−1} = u_{t−1} − V_th·s_{t−1}: rebuilt from what is stored anyway.
                let v_prev = if t == 0 {
                    0.0
                } else {
                    membrane[k - rows] - self.v_th * spikes[k - rows]
                };
                let u = self.beta * v_prev + i;
                membrane[k] = u;
                spikes[k] = self.spike(u - self.v_th);
            }
        }
    }

    /// Backpropagation through time. `membrane` is the `u` written by [`Lif::forward`],
    /// `d_spikes` the loss gradient for the spikes (`[steps, rows]`). Writes the current
    /// gradient: `[steps, rows]`, or `[rows]` summed over steps when the current was repeated.
    pub fn backward(
        &self,
        membrane: &[f32],
        d_spikes: &[f32],
        steps: usize,
        d_current: &mut [f32],
    ) {
        let rows = check_sizes(d_current, steps, d_spikes.len(), membrane.len());
        let repeated = d_current.len() == rows;
        if repeated {
            d_current.fill(0.0);
        }
        let reset_grad = if self.detach_reset { 0.0 } else { self.v_th };
        for r in 0..rows {
            let mut dv = 0.0; // dL/dv_t, flowing back from step t+1
            for t in (0..steps).rev() {
                let k = t * rows + r;
                let g = self.surrogate.grad(membrane[k] - self.v_th);
                let du = d_spikes[k] * g + dv * (1.0 - reset_grad * g);
                if repeated {
                    d_current[r] += du;
                } else {
                    d_current[k] = du;
                }
                dv = self.beta * du;
            }
        }
    }
}

/// Checks `[steps, rows]` sizes and returns `rows`.
fn check_sizes(current: &[f32], steps: usize, spikes: usize, membrane: usize) -> usize {
    assert!(steps > 0, "Lif: zero steps");
    let rows = spikes / steps;
    assert_eq!(spikes, steps * rows, "Lif: spikes are not [steps, rows]");
    assert_eq!(membrane, steps * rows, "Lif: membrane is not [steps, rows]");
    assert!(
        current.len() == rows || current.len() == steps * rows,
        "Lif: current is neither [rows] nor [steps, rows]"
    );
    rows
}
