//! Re-fitting layer 2 for the laser array: the same spikes, farther from the threshold.
//!
//! A laser of the array decides a layer-2 spike like the software only when its input
//! current is clear of V_th (under `--noise paper` every mismatch measured lies within 0.85%
//! of V_th). With T = 1 a layer-2 neuron `j` spikes when `w_j · s₁ > V_th`, `s₁` the binary
//! layer-1 spikes, so each neuron is a linear classifier of `s₁` with a fixed threshold.
//! Given the layer-1 spikes of many states, [`fit_layer2`] moves `fc2` so that every neuron
//! keeps the decision it made on each state, with its current at least `margin · V_th` away
//! from V_th where it can: it minimises the squared hinge
//!
//! ```text
//! L = mean over states i and neurons j of max(0, m·V_th − y_ij·(u_ij − V_th))²
//!     + anchor · mean((W − W₀)²),        u = fc2(s₁), y = ±1 the original decision
//! ```
//!
//! by full-batch Adam, projected onto `W ≥ 0` when the Actor is constrained. `fc1` and `fc3`
//! do not change, so on every state where all 128 decisions are kept the action is exactly
//! the original one. Each neuron's problem is convex, and the original weights are a
//! feasible start (margin 0): the fit trades nothing of the policy for the margin, unlike a
//! margin term in the Actor loss, which competes with the Critic.
//!
//! **Weights on a grid.** A margin fitted on some states holds on those states; another
//! world brings other layer-1 spike patterns, and some of their currents land near V_th
//! again. With `quantize = k > 0` the fitted weights are whole multiples of
//! `q = V_th / (k + ½)`. Every layer-2 current is then a sum of such multiples, `n·q` for a
//! whole `n`, and V_th = (k + ½)·q sits half-way between two of them: **no current of any
//! input can lie closer than q/2 to V_th**. The fit trains latent weights through the
//! rounding (the straight-through estimator: the loss is that of the rounded weights, its
//! gradient is applied to the latent ones) so that the rounded layer keeps the decisions.

use crate::actor::SpikingActor;
use nn::{Adam, Dense};
use std::fmt;

/// Settings of [`fit_layer2`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MarginFit {
    /// Wanted distance of every layer-2 current from V_th, relative to V_th (e.g. 0.02).
    pub margin: f32,
    /// Full-batch Adam steps.
    pub steps: usize,
    /// Adam's learning rate.
    pub lr: f32,
    /// Weight of `mean((W − W₀)²)`, which keeps `fc2` near the original (0 = off).
    pub anchor: f32,
    /// `k > 0` puts the weights on multiples of `V_th / (k + ½)`, so that no current of any
    /// input lies within `V_th / (2k + 1)` of V_th (see the module docs); 0 = off.
    pub quantize: u32,
}

/// Rounds every weight to the nearest multiple of `q`.
pub fn round_to_grid(weights: &[f32], q: f32, out: &mut [f32]) {
    for (o, &w) in out.iter_mut().zip(weights) {
        *o = (w / q).round() * q;
    }
}

impl Default for MarginFit {
    fn default() -> Self {
        MarginFit {
            margin: 0.02,
            steps: 600,
            lr: 1e-3,
            anchor: 0.0,
            quantize: 0,
        }
    }
}

impl MarginFit {
    /// The weight grid's step `V_th / (k + ½)` for `quantize = k`, or `None` when off.
    pub fn quantum(&self, v_th: f32) -> Option<f32> {
        (self.quantize > 0).then(|| v_th / (self.quantize as f32 + 0.5))
    }

    /// Checks the ranges: `margin` in (0, 1), `lr` finite and > 0, `anchor` finite and ≥ 0,
    /// `quantize` at most [`MAX_QUANTIZE`].
    ///
    /// # Errors
    /// [`MarginError::Setting`] naming the first setting out of range.
    pub fn validate(&self) -> Result<(), MarginError> {
        let positive = |v: f32| v.is_finite() && v > 0.0;
        if !positive(self.margin) || self.margin >= 1.0 {
            return Err(MarginError::Setting(
                "margin",
                format!("must lie in (0, 1) (got {})", self.margin),
            ));
        }
        if !positive(self.lr) {
            return Err(MarginError::Setting(
                "lr",
                format!("must be a finite number > 0 (got {})", self.lr),
            ));
        }
        if !(self.anchor.is_finite() && self.anchor >= 0.0) {
            return Err(MarginError::Setting(
                "anchor",
                format!("must be a finite number ≥ 0 (got {})", self.anchor),
            ));
        }
        if self.quantize > MAX_QUANTIZE {
            return Err(MarginError::Setting(
                "quantize",
                format!(
                    "must lie in 0..={MAX_QUANTIZE} (0 = off; got {})",
                    self.quantize
                ),
            ));
        }
        Ok(())
    }
}

/// The finest weight grid [`MarginFit::quantize`] allows, `q ≈ V_th / 1000`: its half-step
/// stays far above the f32 rounding of a sum of 128 weights.
pub const MAX_QUANTIZE: u32 = 1_000;

/// Why a fit cannot run.
#[derive(Debug, Clone, PartialEq)]
pub enum MarginError {
    /// The Actor runs more than one time step: layer 2 then integrates a membrane over
    /// steps, and its decisions are no longer a threshold of one current.
    NotOneStep(usize),
    /// A setting outside its range (the field and what is allowed).
    Setting(&'static str, String),
}

impl fmt::Display for MarginError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MarginError::NotOneStep(t) => write!(
                f,
                "the margin fit needs an Actor with T = 1 (this one has T = {t})"
            ),
            MarginError::Setting(field, why) => write!(f, "{field}: {why}"),
        }
    }
}

impl std::error::Error for MarginError {}

/// How a layer 2 treats a set of states, against reference decisions.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BandStats {
    /// Channel-samples (states × layer-2 neurons).
    pub samples: usize,
    /// Channel-samples with `|u − V_th| < margin · V_th`.
    pub in_band: usize,
    /// Channel-samples whose spike differs from the reference decision.
    pub flipped: usize,
    /// States with at least one flipped decision (their action differs).
    pub states_changed: usize,
    /// Mean layer-2 firing rate.
    pub firing: f64,
}

impl BandStats {
    /// Share of channel-samples inside the band.
    pub fn in_band_rate(&self) -> f64 {
        self.in_band as f64 / self.samples.max(1) as f64
    }
}

/// What [`fit_layer2`] did.
#[derive(Clone, Debug, PartialEq)]
pub struct FitReport {
    /// The states under the original `fc2`.
    pub before: BandStats,
    /// The same states under the fitted `fc2` (decisions against the original ones).
    pub after: BandStats,
    /// The loss every tenth step (step, loss).
    pub loss: Vec<(usize, f32)>,
}

/// Layer-1 spikes `[batch, h1]` of `batch` raw observations (`[batch, obs_dim]`), as the Actor's
/// forward computes them.
///
/// # Errors
/// [`MarginError::NotOneStep`] for an Actor with T > 1.
pub fn layer1_spikes(
    actor: &SpikingActor,
    obs: &[f32],
    batch: usize,
) -> Result<Vec<f32>, MarginError> {
    let cfg = &actor.config;
    if cfg.steps != 1 {
        return Err(MarginError::NotOneStep(cfg.steps));
    }
    let mut x = vec![0.0; batch * cfg.input_dim()];
    crate::encoding::encode(
        obs,
        batch,
        &cfg.input_scale,
        cfg.lidar_clip,
        cfg.encoding,
        cfg.history,
        &mut x,
    );
    let mut i1 = vec![0.0; batch * cfg.h1];
    actor.fc1.forward(&x, batch, &mut i1);
    let (mut s1, mut u1) = (vec![0.0; batch * cfg.h1], vec![0.0; batch * cfg.h1]);
    actor.lif1.forward(&i1, 1, &mut s1, &mut u1);
    Ok(s1)
}

/// Layer-2 decisions (`true` = spike) of `fc2` on layer-1 spikes `s1` (`[n, h1]`).
pub fn layer2_decisions(fc2: &Dense, s1: &[f32], n: usize, v_th: f32) -> Vec<bool> {
    let mut u = vec![0.0; n * fc2.out_dim()];
    fc2.forward(s1, n, &mut u);
    u.iter().map(|&u| u > v_th).collect()
}

/// [`BandStats`] of `fc2` on `s1` (`[n, h1]`) against `reference` decisions (`[n, h2]`).
pub fn band_stats(
    fc2: &Dense,
    s1: &[f32],
    n: usize,
    reference: &[bool],
    v_th: f32,
    margin: f32,
) -> BandStats {
    let h2 = fc2.out_dim();
    let mut u = vec![0.0; n * h2];
    fc2.forward(s1, n, &mut u);
    let band = margin * v_th;
    let mut stats = BandStats {
        samples: n * h2,
        ..BandStats::default()
    };
    let mut spikes = 0usize;
    for (row, refs) in u.chunks_exact(h2).zip(reference.chunks_exact(h2)) {
        let mut changed = false;
        for (&u, &r) in row.iter().zip(refs) {
            let spike = u > v_th;
            spikes += usize::from(spike);
            stats.in_band += usize::from((u - v_th).abs() < band);
            if spike != r {
                stats.flipped += 1;
                changed = true;
            }
        }
        stats.states_changed += usize::from(changed);
    }
    stats.firing = spikes as f64 / stats.samples.max(1) as f64;
    stats
}

/// How many of the layer-2 currents of `fc2` on `s1` (`[n, h1]`) lie within each relative
/// distance of V_th: entry `k` counts `|u − V_th| < edges[k] · V_th` (cumulative).
pub fn near_threshold(fc2: &Dense, s1: &[f32], n: usize, v_th: f32, edges: &[f32]) -> Vec<usize> {
    let mut u = vec![0.0; n * fc2.out_dim()];
    fc2.forward(s1, n, &mut u);
    let mut counts = vec![0usize; edges.len()];
    for &u in &u {
        let d = (u - v_th).abs() / v_th;
        for (c, &e) in counts.iter_mut().zip(edges) {
            *c += usize::from(d < e);
        }
    }
    counts
}

/// Moves the Actor's `fc2` so that layer 2 keeps its decisions on the states behind `s1`
/// (`[n, h1]` layer-1 spikes, from [`layer1_spikes`]) with every current at least
/// `fit.margin · V_th` from V_th where it can (see the module docs). With `fit.quantize > 0`
/// the fitted weights end on the grid, so no current of any input lies within half a step
/// of V_th. `progress(step, loss)` is called every tenth step.
///
/// # Errors
/// [`MarginError`] for an Actor with T > 1, for `n = 0` or an `s1` of the wrong length, and
/// for settings that are not finite and positive (`anchor ≥ 0`).
pub fn fit_layer2(
    actor: &mut SpikingActor,
    s1: &[f32],
    n: usize,
    fit: &MarginFit,
    mut progress: impl FnMut(usize, f32),
) -> Result<FitReport, MarginError> {
    let cfg = actor.config.clone();
    if cfg.steps != 1 {
        return Err(MarginError::NotOneStep(cfg.steps));
    }
    if n == 0 || s1.len() != n * cfg.h1 {
        return Err(MarginError::Setting(
            "states",
            format!(
                "need n > 0 rows of {} layer-1 spikes (got {} values for n = {n})",
                cfg.h1,
                s1.len()
            ),
        ));
    }
    fit.validate()?;
    let (h1, h2, v_th) = (cfg.h1, cfg.h2, cfg.v_th);
    let reference = layer2_decisions(&actor.fc2, s1, n, v_th);
    let before = band_stats(&actor.fc2, s1, n, &reference, v_th, fit.margin);
    let w0 = actor.fc2.weight.value.clone();
    let band = fit.margin * v_th;
    let inv_n = 1.0 / n as f32;
    let mut adam = Adam::new([&actor.fc2.weight], fit.lr);
    // With a grid, the forward pass (and so the loss) is that of the rounded weights; the
    // latent weights in `actor.fc2` take the gradient (straight-through).
    let quantum = fit.quantum(v_th);
    let mut rounded = actor.fc2.clone();
    let mut u = vec![0.0; n * h2];
    let mut loss = Vec::new();
    for step in 0..=fit.steps {
        match quantum {
            Some(q) => {
                round_to_grid(&actor.fc2.weight.value, q, &mut rounded.weight.value);
                rounded.forward(s1, n, &mut u);
            }
            None => actor.fc2.forward(s1, n, &mut u),
        }
        // u becomes ∂L/∂u in place: −2·y·r/n with r the hinge; the loss is summed alongside.
        let mut total = 0.0f64;
        for (g, &y) in u.iter_mut().zip(&reference) {
            let y = if y { 1.0 } else { -1.0 };
            let r = (band - y * (*g - v_th)).max(0.0);
            total += f64::from(r * r);
            *g = -2.0 * y * r * inv_n;
        }
        // The per-neuron mean over states, averaged over neurons (the gradient is per neuron).
        let mut value = (total / n as f64 / h2 as f64) as f32;
        let w = &mut actor.fc2.weight;
        if fit.anchor > 0.0 {
            let k = fit.anchor / w.len() as f32;
            value += k * w
                .value
                .iter()
                .zip(&w0)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f32>();
        }
        if step % 10 == 0 {
            loss.push((step, value));
            progress(step, value);
        }
        if step == fit.steps {
            break;
        }
        // ∂L/∂W = (∂L/∂u)ᵀ · s1: [h2, n] · [n, h1].
        nn::matmul::matmul_atb(&mut w.grad, &u, s1, h2, h1, n, false);
        if fit.anchor > 0.0 {
            // Per neuron the anchor is `anchor · mean over its h1 weights` scaled like the
            // hinge (one mean per neuron), so its gradient is 2·anchor·(W − W₀)/h1.
            let k = 2.0 * fit.anchor / h1 as f32;
            for ((g, a), b) in w.grad.iter_mut().zip(&w.value).zip(&w0) {
                *g += k * (a - b);
            }
        }
        adam.step([&mut actor.fc2.weight]);
        if cfg.constrained {
            actor.fc2.weight.project_nonnegative();
        }
    }
    if let Some(q) = quantum {
        let latent = actor.fc2.weight.value.clone();
        round_to_grid(&latent, q, &mut actor.fc2.weight.value);
    }
    let after = band_stats(&actor.fc2, s1, n, &reference, v_th, fit.margin);
    Ok(FitReport {
        before,
        after,
        loss,
    })
}
