//! Non-idealities, all off by default and all seeded: spontaneous-emission (Langevin)
//! noise, injection amplitude noise, timing jitter of the pulse edges, bias-current noise,
//! per-device parameter spread and detector noise.
//!
//! Run-time noise (everything but the spread) changes from pulse to pulse, so a device
//! under it no longer has a sharp threshold but a firing probability that rises with the
//! input; [`crate::LaserArray`] then calibrates each device at its 50 %-firing point under
//! the same noise (see [`crate::calibrate`]).
//!
//! Every random stream is a ChaCha8 generator seeded from `(seed, channel, purpose)`, so a
//! channel's numbers do not depend on how channels are scheduled across threads.

use crate::error::{Error, Result};
use crate::model::{State, Yamada};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// Which non-idealities are on, and how strong. `Default` is the ideal device.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseConfig {
    /// Seed of every random stream.
    pub seed: u64,
    /// Scale of the spontaneous-emission Langevin force on S (0 = off, 1 = physical
    /// strength √(2·β_sp·N₁V₁/τ_s·S)).
    pub langevin: f64,
    /// Relative σ of each injected pulse's amplitude (Gaussian, clipped at 0).
    pub injection_rel_sigma: f64,
    /// σ of the time of each pulse edge, s (Gaussian; leading and trailing edges
    /// independent, so the width varies by √2 times this). Edges are kept inside the slot.
    pub timing_jitter: f64,
    /// Relative σ of the bias current, drawn afresh for every slot (Gaussian). The current
    /// source's noise is slow next to a 100 ps pulse: one value holds from the middle of
    /// the previous slot, so the carriers have settled when the pulse arrives.
    pub bias_noise_rel: f64,
    /// Relative σ of each device's bias current.
    pub bias_spread_rel: f64,
    /// Relative σ of each device's gain-region gain coefficient.
    pub gain_spread_rel: f64,
    /// σ of additive detector noise, photons (on the sampled output S − S_ext).
    pub detector_sigma: f64,
    /// Sample interval of the detector when its noise is on, s (160 GS/s scope: 6.25 ps).
    pub detector_dt: f64,
}

impl Default for NoiseConfig {
    fn default() -> Self {
        NoiseConfig {
            seed: 0,
            langevin: 0.0,
            injection_rel_sigma: 0.0,
            timing_jitter: 0.0,
            bias_noise_rel: 0.0,
            bias_spread_rel: 0.0,
            gain_spread_rel: 0.0,
            detector_sigma: 0.0,
            detector_dt: 6.25e-12,
        }
    }
}

impl NoiseConfig {
    /// Checks ranges: every σ finite and ≥ 0, relative spreads and the bias noise < 0.5,
    /// detector_dt > 0.
    pub fn validate(&self) -> Result<()> {
        for (field, v, max) in [
            ("noise.langevin", self.langevin, f64::INFINITY),
            (
                "noise.injection_rel_sigma",
                self.injection_rel_sigma,
                f64::INFINITY,
            ),
            ("noise.timing_jitter", self.timing_jitter, f64::INFINITY),
            ("noise.bias_noise_rel", self.bias_noise_rel, 0.5),
            ("noise.bias_spread_rel", self.bias_spread_rel, 0.5),
            ("noise.gain_spread_rel", self.gain_spread_rel, 0.5),
            ("noise.detector_sigma", self.detector_sigma, f64::INFINITY),
        ] {
            if !(v.is_finite() && v >= 0.0 && v < max) {
                let allowed = if max.is_finite() {
                    "must be in [0, 0.5)"
                } else {
                    "must be >= 0"
                };
                return Err(Error::range("noise", field, v, allowed));
            }
        }
        if !(self.detector_dt.is_finite() && self.detector_dt > 0.0) {
            return Err(Error::range(
                "noise",
                "noise.detector_dt",
                self.detector_dt,
                "must be > 0",
            ));
        }
        Ok(())
    }

    /// True when nothing random is switched on.
    pub fn is_ideal(&self) -> bool {
        !self.has_run_noise() && !self.has_spread()
    }

    /// True when some noise changes from pulse to pulse (everything but the spread): the
    /// devices then have a firing probability, not a sharp threshold.
    pub fn has_run_noise(&self) -> bool {
        self.langevin != 0.0
            || self.injection_rel_sigma != 0.0
            || self.timing_jitter != 0.0
            || self.bias_noise_rel != 0.0
            || self.detector_sigma != 0.0
    }

    /// True when the devices differ from one another.
    pub fn has_spread(&self) -> bool {
        self.bias_spread_rel != 0.0 || self.gain_spread_rel != 0.0
    }
}

/// What a random stream is for (part of its seed).
#[derive(Debug, Clone, Copy)]
pub enum Stream {
    /// Per-device parameter spread.
    Device = 1,
    /// Spontaneous-emission noise.
    Langevin = 2,
    /// Injection amplitude noise.
    Injection = 3,
    /// Detector noise.
    Detector = 4,
    /// Timing jitter of the pulse edges.
    Jitter = 5,
    /// Bias-current noise.
    BiasNoise = 6,
}

/// The generator for `(seed, channel, stream)`.
pub fn rng(seed: u64, channel: u64, stream: Stream) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    // Distinct streams of one keyed generator never overlap.
    r.set_stream((channel << 8) | stream as u64);
    r
}

/// A standard normal sample.
pub fn normal(rng: &mut ChaCha8Rng) -> f64 {
    StandardNormal.sample(rng)
}

/// Spontaneous-emission Langevin noise on the photon number, added after each step
/// (Euler–Maruyama splitting): S += scale·√(2·R_sp·S·h)·ξ, R_sp = β_sp N₁V₁/τ_s,
/// reflected at 0 so S stays ≥ 0.
#[derive(Debug, Clone)]
pub struct Langevin {
    scale: f64,
    rng: ChaCha8Rng,
}

impl Langevin {
    /// Noise of strength `scale` (1 = physical) drawn from `rng`.
    pub fn new(scale: f64, rng: ChaCha8Rng) -> Langevin {
        Langevin { scale, rng }
    }

    /// Largest integrator step with this noise on, s.
    pub fn h_max(&self) -> f64 {
        1e-12
    }

    /// The noise scale (1 = physical).
    pub(crate) fn scale(&self) -> f64 {
        self.scale
    }

    /// One standard normal from this stream.
    pub(crate) fn normal(&mut self) -> f64 {
        normal(&mut self.rng)
    }

    /// Adds one step's noise to `y`.
    // Inline: called on every step of a noisy run, from the lanes' driver too.
    #[inline]
    pub fn kick(&mut self, model: &Yamada, y: &mut State, h: f64) {
        let var = 2.0 * model.spontaneous_rate(y.n1) * (y.s + 1.0) * h;
        y.s = (y.s + self.scale * var.sqrt() * normal(&mut self.rng)).abs();
    }
}
