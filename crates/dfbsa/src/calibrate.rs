//! The 50 %-firing point of a device under noise: a stochastic threshold estimated from
//! Bernoulli trials (fire or not), with its own standard error.
//!
//! Under run-time noise a pulse of amplitude a fires with a probability P(a) that rises from
//! 0 to 1 over a band around the threshold. Calibrating at the noiseless threshold and then
//! running with noise leaves the array off-centre (spontaneous emission, for one, lowers
//! the effective threshold); calibrating at P(a) = ½ under the same noise centres it, so
//! extra and missed spikes balance.
//!
//! [`fifty_percent_point`] works in two phases:
//! 1. **Locate.** A grid of 8 amplitudes × 4 trials around the guess (±2 %), moved and
//!    widened until it holds the 50 % point, and narrowed while its outcomes are a clean
//!    step (every point all-fire or no-fire). A step narrower than `resolution` is a sharp
//!    threshold: the answer is its midpoint, the error half its width.
//! 2. **Fit.** In four rounds, a logistic P(a) = 1 / (1 + e^{−(a − μ)/s}) is fitted to every
//!    trial so far by maximum likelihood (Newton's method) and a quarter of the budget goes
//!    to amplitudes spread over μ ± 2s. The final fit gives μ, s, and the standard error of
//!    μ from the inverse Fisher information (delta method).
//!
//! The trials are numbered; the caller seeds each trial's noise from its number, so an
//! estimate is reproducible.

use crate::error::{Error, Result};

/// How hard to look.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plan {
    /// Trials of the fit phase (the locate phase and the zero-input check come on top).
    pub trials: usize,
    /// Relative width below which a clean step counts as a sharp threshold.
    pub resolution: f64,
    /// Trials at zero input; more than half firing means no usable threshold.
    pub zero_trials: usize,
}

impl Default for Plan {
    /// 256 fit trials (a standard error of about 1.6·s/16 ≈ 0.1 s for a logistic of scale
    /// s), sharp below 10⁻⁴ (the noiseless bisection's resolution), 16 trials at zero.
    fn default() -> Self {
        Plan {
            trials: 256,
            resolution: 1e-4,
            zero_trials: 16,
        }
    }
}

/// An estimated 50 %-firing point.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Fifty {
    /// The amplitude that fires half the time.
    pub amplitude: f64,
    /// Its standard error (for a sharp threshold: half the final step's width).
    pub std_error: f64,
    /// The fitted logistic scale s: P goes from 27 % to 73 % over μ ± s (0 when sharp).
    pub width: f64,
    /// Trials used, all phases.
    pub trials: usize,
}

/// Points in the locate grid, and trials per point.
const GRID: usize = 8;
const PER_POINT: usize = 4;
/// Rounds of the locate phase before giving up.
const MAX_ROUNDS: usize = 60;

/// Finds the amplitude at which a trial fires half the time, starting from `guess` (> 0,
/// e.g. the noiseless threshold) and never probing above `max_amplitude`. `fires` runs a
/// batch of trials, `(amplitude, trial number)` each, and says for each whether it fired;
/// trials are numbered 0, 1, 2, … in the order they are asked for, and a batch holds every
/// trial of one phase or round (16 to 64), so they can run side by side. Errors when the
/// device fires in most trials without input, when even `max_amplitude` fires in fewer
/// than half, or when the firing probability does not rise with the amplitude.
pub fn fifty_percent_point(
    guess: f64,
    max_amplitude: f64,
    plan: &Plan,
    mut fires: impl FnMut(&[(f64, u64)]) -> Result<Vec<bool>>,
) -> Result<Fifty> {
    if !(guess.is_finite() && guess > 0.0 && max_amplitude > guess) {
        return Err(Error::range(
            "calibration",
            "guess",
            guess,
            "must be > 0 and below the largest amplitude",
        ));
    }
    let mut data: Vec<(f64, bool)> = Vec::new();
    let mut trial = 0u64;
    let mut run = |amps: &[f64], data: &mut Vec<(f64, bool)>| -> Result<Vec<bool>> {
        let batch: Vec<(f64, u64)> = amps.iter().zip(trial..).map(|(&a, t)| (a, t)).collect();
        trial += amps.len() as u64;
        let fired = fires(&batch)?;
        if fired.len() != amps.len() {
            return Err(Error::Integration(format!(
                "calibration: {} outcomes for {} trials",
                fired.len(),
                amps.len()
            )));
        }
        data.extend(amps.iter().copied().zip(fired.iter().copied()));
        Ok(fired)
    };

    let zero_fired = run(&vec![0.0; plan.zero_trials], &mut data)?
        .iter()
        .filter(|&&f| f)
        .count();
    if 2 * zero_fired > plan.zero_trials {
        return Err(Error::NotFound(format!(
            "no 50% firing point: the device fires without input in {zero_fired} of {} trials",
            plan.zero_trials
        )));
    }
    data.clear();

    // Phase 1: locate.
    let (mut c, mut d) = (guess, 0.02 * guess);
    let mut located = false;
    for _ in 0..MAX_ROUNDS {
        if c + d > max_amplitude {
            return Err(Error::NotFound(format!(
                "no 50% firing point below {max_amplitude:e}: pulses up to {:.4e} fire in \
                 fewer than half the trials",
                c - d
            )));
        }
        let lo = (c - d).max(0.0);
        let points: Vec<f64> = (0..GRID)
            .map(|i| lo + (c + d - lo) * i as f64 / (GRID - 1) as f64)
            .collect();
        let amps: Vec<f64> = points.iter().flat_map(|&a| [a; PER_POINT]).collect();
        let fired = run(&amps, &mut data)?;
        let frac: Vec<f64> = fired
            .chunks(PER_POINT)
            .map(|c| c.iter().filter(|&&f| f).count() as f64 / PER_POINT as f64)
            .collect();
        if frac[0] > 0.5 && lo > 0.0 {
            // Below the grid: move down and widen.
            c -= 1.5 * d;
            d *= 2.0;
            c = c.max(d);
            continue;
        }
        if frac[GRID - 1] < 0.5 {
            c += 1.5 * d;
            d *= 2.0;
            continue;
        }
        let pure = frac.iter().all(|&f| f == 0.0 || f == 1.0);
        let step = frac.windows(2).all(|w| w[0] <= w[1]);
        if pure && step {
            let i = frac.iter().position(|&f| f == 1.0).unwrap_or(0);
            if i == 0 {
                // Fires everywhere, down to zero input: the step is at the bottom.
                c = 0.5 * points[0].max(d * 0.25);
                d *= 0.5;
                continue;
            }
            let (a0, a1) = (points[i - 1], points[i]);
            if a1 - a0 <= plan.resolution * a1 {
                return Ok(Fifty {
                    amplitude: 0.5 * (a0 + a1),
                    std_error: 0.5 * (a1 - a0),
                    width: 0.0,
                    trials: data.len() + plan.zero_trials,
                });
            }
            c = 0.5 * (a0 + a1);
            d = 0.5 * (a1 - a0);
            continue;
        }
        located = true;
        break;
    }
    if !located {
        return Err(Error::NotFound(format!(
            "no 50% firing point found in {MAX_ROUNDS} rounds around {guess:e}"
        )));
    }

    // Phase 2: in four rounds, fit, then spend a quarter of the budget over ±2 fitted
    // widths around the estimate; the design follows the estimate as it sharpens.
    let (mut mu0, mut s0) = (c, d / 4.0);
    const ROUNDS: usize = 4;
    for round in 0..ROUNDS {
        if let Some(f) = fit(&data).filter(|f| f.mu.is_finite() && f.mu > 0.0 && f.s > 0.0) {
            (mu0, s0) = (f.mu, f.s);
        }
        s0 = s0.clamp(plan.resolution * mu0, 0.5 * mu0);
        let n = plan.trials / ROUNDS + usize::from(round < plan.trials % ROUNDS);
        let amps: Vec<f64> = (0..n)
            .map(|i| {
                // z runs over [−2, 2] in a fixed, interleaved order.
                let z = -2.0 + 4.0 * ((i * 37) % n.max(1)) as f64 / n.max(2) as f64;
                (mu0 + z * s0).max(0.0)
            })
            .collect();
        run(&amps, &mut data)?;
    }
    // A device that fires at random, whatever the input, has no threshold to calibrate.
    let flat = || {
        let fired = data.iter().filter(|p| p.1).count();
        Error::NotFound(format!(
            "no 50% firing point: the firing probability does not rise with the input near \
             {mu0:.4e} photons ({fired} of {} trials fired; {zero_fired} of {} without input)",
            data.len(),
            plan.zero_trials
        ))
    };
    let f = fit(&data).ok_or_else(flat)?;
    let lo = data.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
    let hi = data.iter().map(|p| p.0).fold(0.0, f64::max);
    if f.s <= 0.0 || !f.mu.is_finite() || f.mu < lo || f.mu > hi {
        return Err(flat());
    }
    Ok(Fifty {
        amplitude: f.mu,
        std_error: f.se,
        width: f.s,
        trials: data.len() + plan.zero_trials,
    })
}

/// A logistic fit: centre, scale and the centre's standard error.
#[derive(Debug, Clone, Copy)]
struct Fit {
    mu: f64,
    s: f64,
    se: f64,
}

/// Maximum-likelihood logistic fit of P(fire | a); `None` when the outcomes are separable
/// (the likelihood has no maximum) or Newton's method does not converge.
fn fit(data: &[(f64, bool)]) -> Option<Fit> {
    let n = data.len() as f64;
    let mean = data.iter().map(|p| p.0).sum::<f64>() / n;
    let sd = (data.iter().map(|p| (p.0 - mean).powi(2)).sum::<f64>() / n).sqrt();
    // NaN or zero spread: nothing to fit.
    if sd.is_nan() || sd <= 0.0 {
        return None;
    }
    // Standardised amplitudes keep Newton's method well conditioned.
    let xs: Vec<(f64, f64)> = data
        .iter()
        .map(|&(a, f)| ((a - mean) / sd, f64::from(u8::from(f))))
        .collect();
    let loglik = |b0: f64, b1: f64| -> f64 {
        xs.iter()
            .map(|&(x, y)| {
                let z = b0 + b1 * x;
                // log σ(z) = −ln(1 + e^{−z}), stable both ways.
                y * -softplus(-z) + (1.0 - y) * -softplus(z)
            })
            .sum()
    };
    let (mut b0, mut b1) = (0.0, 1.0);
    let mut ll = loglik(b0, b1);
    let mut converged = false;
    for _ in 0..100 {
        let (mut g0, mut g1, mut h00, mut h01, mut h11) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for &(x, y) in &xs {
            let p = sigmoid(b0 + b1 * x);
            let w = p * (1.0 - p);
            g0 += y - p;
            g1 += (y - p) * x;
            h00 += w;
            h01 += w * x;
            h11 += w * x * x;
        }
        let det = h00 * h11 - h01 * h01;
        if det.is_nan() || det <= 0.0 {
            return None;
        }
        let d0 = (h11 * g0 - h01 * g1) / det;
        let d1 = (h00 * g1 - h01 * g0) / det;
        // Step halving keeps every step uphill.
        let mut t = 1.0;
        let mut accepted = false;
        for _ in 0..30 {
            let (n0, n1) = (b0 + t * d0, b1 + t * d1);
            let l = loglik(n0, n1);
            if l >= ll - 1e-12 {
                b0 = n0;
                b1 = n1;
                ll = l;
                accepted = true;
                break;
            }
            t *= 0.5;
        }
        if !accepted {
            // No uphill step left: at the maximum to rounding.
            converged = true;
            break;
        }
        if (t * d0).abs() < 1e-10 && (t * d1).abs() < 1e-10 {
            converged = true;
            break;
        }
        // A slope running away means separable outcomes: no finite maximum.
        if b1.abs() > 1e6 {
            return None;
        }
    }
    if !converged || b1 <= 0.0 {
        return None;
    }
    // Covariance of (b0, b1): the inverse of the Fisher information at the maximum.
    let (mut h00, mut h01, mut h11) = (0.0, 0.0, 0.0);
    for &(x, _) in &xs {
        let p = sigmoid(b0 + b1 * x);
        let w = p * (1.0 - p);
        h00 += w;
        h01 += w * x;
        h11 += w * x * x;
    }
    let det = h00 * h11 - h01 * h01;
    let (v00, v01, v11) = (h11 / det, -h01 / det, h00 / det);
    // μ = −b0/b1 in standard units; its gradient is (−1/b1, b0/b1²).
    let (j0, j1) = (-1.0 / b1, b0 / (b1 * b1));
    let var = j0 * j0 * v00 + 2.0 * j0 * j1 * v01 + j1 * j1 * v11;
    Some(Fit {
        mu: mean + sd * (-b0 / b1),
        s: sd / b1,
        se: sd * var.max(0.0).sqrt(),
    })
}

fn sigmoid(z: f64) -> f64 {
    if z >= 0.0 {
        1.0 / (1.0 + (-z).exp())
    } else {
        let e = z.exp();
        e / (1.0 + e)
    }
}

/// ln(1 + e^z), without overflow.
fn softplus(z: f64) -> f64 {
    if z > 30.0 { z } else { z.exp().ln_1p() }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::noise::{Stream, rng};
    use rand::Rng;

    /// A batch evaluator from a per-trial one.
    fn each(mut f: impl FnMut(f64, u64) -> bool) -> impl FnMut(&[(f64, u64)]) -> Result<Vec<bool>> {
        move |batch| Ok(batch.iter().map(|&(a, t)| f(a, t)).collect())
    }

    /// A synthetic device with a known logistic firing curve.
    fn logistic_device(
        mu: f64,
        s: f64,
        seed: u64,
    ) -> impl FnMut(&[(f64, u64)]) -> Result<Vec<bool>> {
        each(move |a, trial| {
            let mut r = rng(seed, trial, Stream::Injection);
            r.random::<f64>() < sigmoid((a - mu) / s)
        })
    }

    #[test]
    fn recovers_a_known_stochastic_threshold_within_its_error() {
        let plan = Plan::default();
        let mut within = 0;
        let mut ses = Vec::new();
        for seed in 0..20 {
            // Guess 3 % off, as a noiseless calibration under a shifting noise would be.
            let f = fifty_percent_point(1030.0, 1e7, &plan, logistic_device(1000.0, 3.0, seed))
                .unwrap();
            assert!(f.width > 1.5 && f.width < 6.0, "{f:?}");
            within += usize::from((f.amplitude - 1000.0).abs() <= 2.0 * f.std_error);
            ses.push(f.std_error);
            assert!((f.amplitude - 1000.0).abs() <= 4.0 * f.std_error, "{f:?}");
        }
        // Two standard errors hold ~95 % of estimates: 17+ of 20 is a loose check on the SE.
        assert!(within >= 16, "{within} of 20 within 2 SE");
        // With 256 trials over ±2 s, the SE is about 1.8·s/√256 ≈ 0.35 (3 s ≈ 1).
        let mean_se = ses.iter().sum::<f64>() / ses.len() as f64;
        assert!(mean_se > 0.2 && mean_se < 0.6, "{mean_se}");
    }

    #[test]
    fn a_sharp_threshold_is_found_to_the_resolution() {
        let plan = Plan::default();
        let f = fifty_percent_point(900.0, 1e7, &plan, each(|a, _| a >= 1234.5)).unwrap();
        assert_eq!(f.width, 0.0);
        assert!((f.amplitude - 1234.5).abs() <= f.std_error, "{f:?}");
        assert!(f.std_error <= 1e-4 * 1234.5, "{f:?}");
    }

    #[test]
    fn no_fifty_percent_point_is_an_error() {
        let plan = Plan::default();
        let e = fifty_percent_point(1000.0, 1e7, &plan, each(|_, _| true)).unwrap_err();
        assert!(e.to_string().contains("without input"), "{e}");
        let e = fifty_percent_point(1000.0, 1e5, &plan, each(|_, _| false)).unwrap_err();
        assert!(e.to_string().contains("fewer than half"), "{e}");
    }
}
