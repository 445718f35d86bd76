//! Quiet stretches crossed in one step: the rate equations linearised about the resting
//! state, solved exactly.
//!
//! Between pulses, with no injection, a laser that has relaxed close to its resting state
//! y* (the stable fixed point of the excitable regime, [`Yamada::steady_state`]) obeys
//! dδ/dt = J·δ + r(δ) with δ = y − y*, J the Jacobian at y* and r the bilinear remainder
//! (−Γ₁g₁/V₁·δN₁δS, −Γ₂g₂/V₂·δN₂δS, (Γ₁g₁δN₁ + Γ₂g₂δN₂)·δS). Dropping r leaves a linear
//! system whose solution over any span Δ is δ(Δ) = e^{JΔ}·δ(0), computed here by scaling and
//! squaring. With spontaneous-emission noise the linearised equation is an
//! Ornstein–Uhlenbeck process (constant diffusion q = 2·β_sp·N₁*V₁/τ_s·(S* + 1), times the
//! noise scale squared, on S), whose solution is Gaussian with mean e^{JΔ}δ(0) and covariance
//! Σ(Δ) = ∫₀^Δ e^{Js} Q e^{Jᵀs} ds; the end state draws one sample of it (three normals), so
//! a noisy quiet stretch stays a noisy one.
//!
//! **When it applies** ([`QuietSkip`]): the drive is zero until the end of the stretch (a
//! pulse edge, a bias segment or the end of the run), the resting state is stable (Routh–
//! Hurwitz on J), and the state lies within the stated neighbourhood of y*:
//! |δN₁| ≤ `carriers`·N₁*, |δN₂| ≤ `carriers`·N_g2 and |δS| ≤ `photons`·S*. There the
//! remainder is small next to the linear terms (relative size |δS|/S* in the photon
//! equation, and Γg/V·τ_s·|δS| ≈ 10⁻³ in the carrier equations for Table 1), and a
//! trajectory inside it decays: no spike can start in a stretch that is crossed. The
//! defaults are chosen so that the state at the next pulse differs from the adaptive
//! integrator's by less than its own tolerance (see the tests and
//! `tests/fast_path.rs`).
//!
//! **What a skipped stretch does not do**: it records no trace points (recording turns
//! skipping off), and a noisy detector draws no samples inside it: with the state near
//! rest the output is ≲ 10³ photons, more than 10³ detector σ below any usable decision
//! threshold, so a false detection there has probability below 10⁻¹⁰⁰.

use crate::model::{State, Yamada};
use crate::noise::Langevin;

/// The neighbourhood of the resting state inside which a quiet stretch is crossed
/// analytically (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuietSkip {
    /// Largest |N₁ − N₁*| / N₁* and |N₂ − N₂*| / N_g2.
    pub carriers: f64,
    /// Largest |S − S*| / S*.
    pub photons: f64,
    /// With `Some(m)`, also cross a stretch that ends the run as soon as the laser is
    /// *settling*: net gain G ≤ (1 − m)·G* (G* < 0 is the resting net gain) and
    /// S ≤ (1 + `photons`)·S*/(1 − m). A spike needs G > 0 and passes near the saddle
    /// point, where S ≫ S* and G is a few per cent of G*; from a settling state the
    /// carriers relax towards rest (after a spike N₁ is depleted, and the bleached absorber
    /// recovers faster than the gain), so no spike can start before the end. The end state
    /// is then the linear prediction, approximate when far from rest: for callers that
    /// only need the spikes ([`crate::LaserArray`] sets m = 0.5); `None` by default.
    pub settle_at_end: Option<f64>,
}

impl Default for QuietSkip {
    /// |δN| within 10⁻³ of N₁* (resp. N_g2) and |δS| within 20 % of S*; no settling skip.
    fn default() -> Self {
        QuietSkip {
            carriers: 1e-3,
            photons: 0.2,
            settle_at_end: None,
        }
    }
}

type M3 = [[f64; 3]; 3];

fn mul(a: &M3, b: &M3) -> M3 {
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
    c
}

fn mul_t(a: &M3, b: &M3) -> M3 {
    // a · bᵀ
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = a[i][0] * b[j][0] + a[i][1] * b[j][1] + a[i][2] * b[j][2];
        }
    }
    c
}

fn add(a: &M3, b: &M3) -> M3 {
    let mut c = *a;
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] += b[i][j];
        }
    }
    c
}

fn scale(a: &M3, f: f64) -> M3 {
    let mut c = *a;
    for row in &mut c {
        for v in row {
            *v *= f;
        }
    }
    c
}

const IDENTITY: M3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// The laser linearised about its resting state, in scaled variables
/// x = (δN₁/N₁*, δN₂/N_g2, δS/S*).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Linear {
    // Crate-visible so that `crate::lanes` can test [`Linear::is_quiet`] on several lanes at once.
    pub(crate) rest: State,
    pub(crate) unit: [f64; 3],
    a: M3,
    /// Diffusion of S at unit noise scale, photons² per s.
    diffusion: f64,
}

impl Linear {
    /// The linearisation of `model`, or `None` when it has no resting state or that state
    /// is not stable (self-pulsing or lasing devices are never skipped).
    pub(crate) fn new(model: &Yamada) -> Option<Linear> {
        let rest = model.steady_state()?;
        let j = model.jacobian(&rest);
        let unit = [
            rest.n1,
            model.params().absorber.transparency_density,
            rest.s,
        ];
        if !unit.iter().all(|u| u.is_finite() && *u > 0.0) {
            return None;
        }
        let mut a = [[0.0; 3]; 3];
        for i in 0..3 {
            for k in 0..3 {
                a[i][k] = j[i][k] * unit[k] / unit[i];
            }
        }
        // Routh–Hurwitz for λ³ + c₂λ² + c₁λ + c₀ with c₂ = −tr A, c₁ = Σ principal minors,
        // c₀ = −det A: every root has a negative real part iff c₂ > 0, c₀ > 0, c₂c₁ > c₀.
        let c2 = -(a[0][0] + a[1][1] + a[2][2]);
        let c1 = a[0][0] * a[1][1] - a[0][1] * a[1][0] + a[0][0] * a[2][2] - a[0][2] * a[2][0]
            + a[1][1] * a[2][2]
            - a[1][2] * a[2][1];
        let det = a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
            - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
        let c0 = -det;
        if !(c2 > 0.0 && c0 > 0.0 && c2 * c1 > c0) {
            return None;
        }
        let diffusion = 2.0 * model.spontaneous_rate(rest.n1) * (rest.s + 1.0);
        Some(Linear {
            rest,
            unit,
            a,
            diffusion,
        })
    }

    /// True when `y` lies in the neighbourhood `q` of the resting state.
    #[inline]
    pub(crate) fn is_quiet(&self, y: &State, q: &QuietSkip) -> bool {
        (y.n1 - self.rest.n1).abs() <= q.carriers * self.unit[0]
            && (y.n2 - self.rest.n2).abs() <= q.carriers * self.unit[1]
            && (y.s - self.rest.s).abs() <= q.photons * self.unit[2]
    }

    /// True when `y` is settling with margin `m` (see [`QuietSkip::settle_at_end`]).
    #[inline]
    pub(crate) fn is_settling(&self, model: &Yamada, y: &State, q: &QuietSkip, m: f64) -> bool {
        // G* < 0: (1 − m)·G* lies a fraction m of |G*| above the resting net gain.
        y.s <= (1.0 + q.photons) * self.rest.s / (1.0 - m)
            && model.net_gain(y.n1, y.n2) <= (1.0 - m) * model.net_gain(self.rest.n1, self.rest.n2)
    }

    /// e^{AΔ} and, with `q_s` > 0 (the scaled diffusion of S), the covariance Σ(Δ):
    /// Taylor at Δ/2ᵏ with ‖A‖Δ/2ᵏ ≤ 1/8 (order 8 for e^{Ah}, order 3 for Σ(h), relative
    /// errors ≲ 10⁻¹³ and ≲ 10⁻⁴), then k doublings Σ(2h) = Σ(h) + e^{Ah}Σ(h)e^{Aᵀh},
    /// e^{2Ah} = (e^{Ah})².
    fn propagator(&self, dt: f64, q_s: f64) -> (M3, Option<M3>) {
        let norm = self
            .a
            .iter()
            .map(|r| r.iter().map(|v| v.abs()).sum::<f64>())
            .fold(0.0, f64::max)
            * dt;
        let k = if norm > 0.125 {
            (norm / 0.125).log2().ceil() as i32
        } else {
            0
        };
        let h = dt / 2f64.powi(k);
        let x = scale(&self.a, h);
        // Horner: I + X(I + X/2(I + X/3(…))).
        let mut phi = IDENTITY;
        for n in (1..=8).rev() {
            phi = add(&IDENTITY, &scale(&mul(&x, &phi), 1.0 / n as f64));
        }
        let mut sigma = (q_s > 0.0).then(|| {
            let mut qm = [[0.0; 3]; 3];
            qm[2][2] = q_s;
            let xq = mul(&x, &qm);
            let qx = mul_t(&qm, &x);
            let x2q = mul(&x, &xq);
            let xqx = mul_t(&xq, &x);
            let qx2 = mul_t(&qx, &x);
            let mut s = qm;
            s = add(&s, &scale(&add(&xq, &qx), 0.5));
            s = add(
                &s,
                &scale(&add(&add(&x2q, &scale(&xqx, 2.0)), &qx2), 1.0 / 6.0),
            );
            scale(&s, h)
        });
        for _ in 0..k {
            if let Some(s) = sigma.as_mut() {
                *s = add(s, &mul_t(&mul(&phi, s), &phi));
            }
            phi = mul(&phi, &phi);
        }
        (phi, sigma)
    }

    /// Advances `y` by `dt` with the linear solution; with `noise`, adds one draw of the
    /// linearised Langevin noise over the span.
    pub(crate) fn advance(&self, y: &mut State, dt: f64, noise: Option<&mut Langevin>) {
        let x = [
            (y.n1 - self.rest.n1) / self.unit[0],
            (y.n2 - self.rest.n2) / self.unit[1],
            (y.s - self.rest.s) / self.unit[2],
        ];
        let q_s = noise.as_ref().map_or(0.0, |n| {
            n.scale() * n.scale() * self.diffusion / (self.unit[2] * self.unit[2])
        });
        let (phi, sigma) = self.propagator(dt, q_s);
        let mut out = [0.0; 3];
        for i in 0..3 {
            out[i] = phi[i][0] * x[0] + phi[i][1] * x[1] + phi[i][2] * x[2];
        }
        if let (Some(n), Some(s)) = (noise, sigma) {
            let l = cholesky(&s);
            let z = [n.normal(), n.normal(), n.normal()];
            for i in 0..3 {
                out[i] += l[i][0] * z[0] + l[i][1] * z[1] + l[i][2] * z[2];
            }
        }
        *y = State {
            n1: (self.rest.n1 + out[0] * self.unit[0]).max(0.0),
            n2: (self.rest.n2 + out[1] * self.unit[1]).max(0.0),
            s: (self.rest.s + out[2] * self.unit[2]).abs(),
        };
    }
}

/// Lower-triangular L with L·Lᵀ = Σ for a symmetric positive semi-definite Σ; pivots that
/// rounding makes ≤ 0 count as 0 (the direction carries no variance).
// Indices as in the textbook recurrence; an iterator over `l[i]` would borrow `l` twice.
#[allow(clippy::needless_range_loop)]
fn cholesky(s: &M3) -> M3 {
    let mut l = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..=i {
            let mut v = 0.5 * (s[i][j] + s[j][i]);
            for k in 0..j {
                v -= l[i][k] * l[j][k];
            }
            if i == j {
                l[i][i] = v.max(0.0).sqrt();
            } else if l[j][j] > 0.0 {
                l[i][j] = v / l[j][j];
            }
        }
    }
    l
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::{Bias, DeviceParams};

    fn model(frac: f64) -> Yamada {
        Yamada::new(&DeviceParams::default(), Bias::ThresholdFraction(frac)).unwrap()
    }

    #[test]
    fn propagator_composes_and_matches_the_jacobian_at_small_spans() {
        let lin = Linear::new(&model(0.95)).unwrap();
        // e^{A(s+t)} = e^{As}e^{At}, whatever the number of doublings each takes.
        let (p1, _) = lin.propagator(0.3e-9, 0.0);
        let (p2, _) = lin.propagator(0.9e-9, 0.0);
        let (p12, _) = lin.propagator(1.2e-9, 0.0);
        let prod = mul(&p2, &p1);
        for i in 0..3 {
            for j in 0..3 {
                assert!((prod[i][j] - p12[i][j]).abs() < 1e-9, "{prod:?} {p12:?}");
            }
        }
        // Over 1 fs, e^{AΔ} ≈ I + AΔ.
        let dt = 1e-15;
        let (p, _) = lin.propagator(dt, 0.0);
        for i in 0..3 {
            for j in 0..3 {
                let want = IDENTITY[i][j] + lin.a[i][j] * dt;
                assert!((p[i][j] - want).abs() < 1e-6, "{i}{j}: {} {want}", p[i][j]);
            }
        }
    }

    #[test]
    fn stationary_covariance_solves_the_lyapunov_equation() {
        // Σ(∞) satisfies AΣ + ΣAᵀ + Q = 0; 20 ns is many carrier lifetimes.
        let lin = Linear::new(&model(0.95)).unwrap();
        let (_, s) = lin.propagator(20e-9, 1e12);
        let s = s.unwrap();
        let lhs = add(&mul(&lin.a, &s), &mul_t(&s, &lin.a));
        assert!((lhs[2][2] + 1e12).abs() < 1e-3 * 1e12, "{lhs:?}");
        for (i, j) in [(0, 0), (0, 1), (1, 1), (0, 2), (1, 2)] {
            assert!(lhs[i][j].abs() < 1e-3 * 1e12, "{i}{j}: {lhs:?}");
        }
    }

    #[test]
    fn self_pulsing_devices_are_never_linearised() {
        assert!(Linear::new(&model(0.95)).is_some());
        let hot = Yamada::new(&DeviceParams::default(), Bias::MilliAmps(90.0)).unwrap();
        assert!(Linear::new(&hot).is_none());
    }
}
