//! Time integration of the rate equations.
//!
//! [`Integrator`] is an adaptive *exponential* (integrating-factor) scheme. Each equation
//! of [`crate::model`] is dx/dt = a·x + b with b ≥ 0; over a step h with a, b frozen its
//! exact solution is x·e^{ah} + b·h·φ₁(ah), φ₁(z) = (e^z − 1)/z > 0. That update is
//! unconditionally stable for the stiff photon equation (|a| up to ~10¹² s⁻¹ at spike
//! peaks, where classical RK4 needs h ≲ 0.1 ps) and maps non-negative states to
//! non-negative states, so N₁, N₂, S ≥ 0 by construction.
//!
//! Per step: exponential time differencing of fourth order (Cox and Matthews' ETDRK4, J.
//! Comput. Phys. 176, 430–455, 2002) with L = a frozen at the start, per component: the rest
//! of the right-hand side, N = (a − L)·x + b, is sampled at the start, at two midpoint
//! stages and at an end stage, and combined with φ₁, φ₂, φ₃ of L·h ([`phis`]). Their
//! ETD3RK, with the end stage in place of its own, is the embedded third-order estimate:
//! the difference of the two is the error the step size keeps within tolerance (small
//! steps on spike flanks, up to [`Tolerances::h_max`] in quiet stretches). Steps end
//! exactly on the drive's discontinuities (pulse edges). All stages share one e^{ah/2} − 1
//! per component, so a step costs three `exp_m1` and three divisions. The fourth-order
//! combination is not sign-preserving: a step with a negative component is rejected (see
//! [`step_margin`]), so the accepted states stay physical.
//!
//! Against the second-order midpoint rule it replaced (same `exp_m1`, error estimate from a
//! first-order step), the standard 128-laser workload takes 76 steps per sample instead of
//! 331, with the same spike matrix (`examples/laser_profile.rs`, `examples/laser_accuracy.rs`;
//! `docs/results/coinfer.md` has the numbers, and those of the third-order step tried first).
//!
//! With [`Tolerances::quiet`] set (the default), a stretch without injection that starts
//! close to the resting state is crossed in one analytic step of the linearised equations
//! ([`crate::quiet`]); `quiet: None` steps through it (the reference the fast path is
//! tested against in `tests/fast_path.rs`).
//!
//! [`rk4`] is the classical fixed-step Runge–Kutta method, kept as the reference the tests
//! check the adaptive scheme against (at h = 0.01 ps).

use crate::drive::Drive;
use crate::error::{Error, Result};
use crate::model::{CoeffConsts, Coeffs, State, Yamada};
use crate::noise::Langevin;
use crate::quiet::{Linear, QuietSkip};

/// Error control of the adaptive integrator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// Relative tolerance per component.
    pub rtol: f64,
    /// Absolute tolerance on N₁, N₂, m⁻³.
    pub atol_n: f64,
    /// Absolute tolerance on S, photons.
    pub atol_s: f64,
    /// Largest step, s. The default, 1 ns, binds only in the quiet tails between pulses,
    /// where the error estimate lets steps grow that long (a 200 ps cap took 76 steps per
    /// sample of the standard workload instead of 63, with the same spikes).
    pub h_max: f64,
    /// Quiet stretches near the resting state crossed in one analytic step
    /// ([`crate::quiet`]); `None` integrates them step by step (the reference).
    pub quiet: Option<QuietSkip>,
}

impl Default for Tolerances {
    /// Tight enough for 1 % agreement with the fine RK4 reference on spike time, peak and
    /// width (see the tests; 0.5 % on the standard workload), and 2·10⁻⁵ on the
    /// self-pulsation frequency at 90 mA.
    fn default() -> Self {
        Tolerances {
            rtol: 2e-4,
            atol_n: 1e20,
            atol_s: 1.0,
            h_max: 1e-9,
            quiet: Some(QuietSkip::default()),
        }
    }
}

/// One accepted step, handed to observers. [`StepInfo::at`] interpolates inside it.
#[derive(Debug, Clone, Copy)]
pub struct StepInfo {
    /// Start of the step, s.
    pub t0: f64,
    /// End of the step, s.
    pub t: f64,
    /// State at the start.
    pub y0: State,
    /// State at the end.
    pub y: State,
    /// Injected photons at the end of the step, taken from inside the step (so at a
    /// pulse's trailing edge it is still the pulse's value).
    pub s_ext: f64,
    /// True for a quiet stretch crossed analytically ([`crate::quiet`]): [`StepInfo::at`]
    /// is then only exact at the two ends.
    pub skipped: bool,
    coeffs: Coeffs,
}

impl StepInfo {
    /// A step from its parts (for [`crate::lanes`]).
    pub(crate) fn new(
        (t0, t): (f64, f64),
        (y0, y): (State, State),
        s_ext: f64,
        skipped: bool,
        coeffs: Coeffs,
    ) -> StepInfo {
        StepInfo {
            t0,
            t,
            y0,
            y,
            s_ext,
            skipped,
            coeffs,
        }
    }

    /// The state at `t` in [t0, t], from the step's midpoint-stage coefficients frozen over
    /// it (second order: at the step's end it differs from [`StepInfo::y`] by about the
    /// step's error estimate).
    pub fn at(&self, t: f64) -> State {
        let h = (t - self.t0).clamp(0.0, self.t - self.t0);
        exp_update(&self.y0, &self.coeffs, h)
    }
}

/// φ₁(z) = (e^z − 1)/z from e = e^z − 1 and `inv_z` = 1/z, with its limit 1 + z/2 near
/// z = 0. (1/z, not e/z: [`crate::lanes`] computes the division beside e^z − 1, not after it,
/// and takes the same operations.)
#[inline(always)]
fn phi1(e: f64, z: f64, inv_z: f64) -> f64 {
    if z.abs() < 1e-8 {
        1.0 + 0.5 * z
    } else {
        e * inv_z
    }
}

/// φ₁(z), φ₂(z), φ₃(z) (φ_k(z) = Σ_j z^j/(j+k)!) from e = e^z − 1 and `inv_z` = 1/z: the
/// recurrences φ_{k+1} = (φ_k − 1/k!)/z, which cancel for small |z|, where the series of
/// φ₃ to z⁹ (truncation below 10⁻¹⁶ at |z| = 1/4) and the upward recurrences φ_k = 1/k! +
/// z·φ_{k+1} take over. Both are computed and one is picked, so that a loop of it
/// vectorises ([`crate::lanes`]).
#[inline(always)]
pub(crate) fn phis(e: f64, z: f64, inv_z: f64) -> (f64, f64, f64) {
    // 1/(j+3)! for j = 9 down to 0.
    const C: [f64; 10] = [
        1.0 / 479_001_600.0,
        1.0 / 39_916_800.0,
        1.0 / 3_628_800.0,
        1.0 / 362_880.0,
        1.0 / 40_320.0,
        1.0 / 5040.0,
        1.0 / 720.0,
        1.0 / 120.0,
        1.0 / 24.0,
        1.0 / 6.0,
    ];
    let mut p3s = C[0];
    for c in &C[1..] {
        p3s = p3s * z + c;
    }
    let p2s = 0.5 + z * p3s;
    let p1s = 1.0 + z * p2s;
    let p1r = e * inv_z;
    let p2r = (p1r - 1.0) * inv_z;
    let p3r = (p2r - 0.5) * inv_z;
    if z.abs() < 0.25 {
        (p1s, p2s, p3s)
    } else {
        (p1r, p2r, p3r)
    }
}

/// One step of the scheme (see the module docs) from state `y` over `h`, with S_ext `s_ext`
/// at the step's start, midpoint and end, and `exp_m1` for e^z − 1 (the library's on one
/// laser, [`crate::expm1`]'s on lanes).
#[derive(Debug, Clone, Copy)]
pub(crate) struct ExpStep {
    /// The fourth-order result.
    pub high: [f64; 3],
    /// The embedded third-order result (error estimate only).
    pub low: [f64; 3],
    /// The coefficients at the second midpoint stage, for [`StepInfo::at`].
    pub mid: Coeffs,
}

/// [`ExpStep`] of `y` over `h` with the model's constants `k`: Cox and Matthews' ETDRK4 and,
/// from the same stages, their ETD3RK with the end stage in place of its own. One `exp_m1`
/// and one division per component; four coefficient evaluations. Every operation is spelled
/// out, so that lanes and one laser run the same ones ([`crate::lanes`]).
#[inline(always)]
pub(crate) fn etdrk4(
    k: &CoeffConsts,
    y: [f64; 3],
    h: f64,
    s_ext: [f64; 3],
    exp_m1: impl Fn(f64) -> f64,
) -> ExpStep {
    let c0 = k.coeffs(y, s_ext[0]);
    // Per component, with L = a₀: e^{Lh/2} − 1 and φ₁(Lh/2) for the half steps, and
    // e^{Lh} − 1 = (e^{Lh/2} − 1)(e^{Lh/2} + 1) for the full one.
    let mut eh = [0.0; 3];
    let mut p1h = [0.0; 3];
    let mut e = [0.0; 3];
    let mut inv_z = [0.0; 3];
    let mut xa = [0.0; 3];
    for i in 0..3 {
        let zh = 0.5 * c0.a[i] * h;
        // 1/z before e^z − 1 (not e/z after it): the division then runs beside the series
        // instead of after it, on the step's chain of dependent operations.
        let inv_zh = 1.0 / zh;
        eh[i] = exp_m1(zh);
        p1h[i] = phi1(eh[i], zh, inv_zh);
        e[i] = eh[i] * (eh[i] + 2.0);
        inv_z[i] = 0.5 * inv_zh;
        // Stage a: the midpoint with the start's remainder N₀ = b₀ (first order, ≥ 0).
        xa[i] = y[i] + y[i] * eh[i] + 0.5 * h * p1h[i] * c0.b[i];
    }
    // The remainders N = (a − L)·x + b at the stages. Stages b and c combine remainders
    // that can be negative; they are only sample points, so they are clamped to the
    // physical range ([`carrier_caps`]; `max` and `min`, not `clamp`, whose check that
    // its bounds are ordered kept the lanes' loop from vectorising: 2.4× the instructions).
    let cap = carrier_caps(k, y);
    let remainder = |c: &Coeffs, x: &[f64; 3], i: usize| (c.a[i] - c0.a[i]) * x[i] + c.b[i];
    let half_step =
        |x: f64, n: f64, i: usize| (x + x * eh[i] + 0.5 * h * p1h[i] * n).max(0.0).min(cap[i]);
    let ca = k.coeffs(xa, s_ext[1]);
    let na: [f64; 3] = std::array::from_fn(|i| remainder(&ca, &xa, i));
    // Stage b: the midpoint again, with stage a's remainder.
    let xb: [f64; 3] = std::array::from_fn(|i| half_step(y[i], na[i], i));
    let cb = k.coeffs(xb, s_ext[1]);
    let nb: [f64; 3] = std::array::from_fn(|i| remainder(&cb, &xb, i));
    // Stage c: the end, half a step on from stage a.
    let xc: [f64; 3] = std::array::from_fn(|i| half_step(xa[i], 2.0 * nb[i] - c0.b[i], i));
    let cc = k.coeffs(xc, s_ext[2]);
    let mut high = [0.0; 3];
    let mut low = [0.0; 3];
    for i in 0..3 {
        let n0 = c0.b[i];
        let nc = remainder(&cc, &xc, i);
        let (p1, p2, p3) = phis(e[i], c0.a[i] * h, inv_z[i]);
        let free = y[i] + y[i] * e[i];
        high[i] = free
            + h * ((p1 - 3.0 * p2 + 4.0 * p3) * n0
                + (2.0 * p2 - 4.0 * p3) * (na[i] + nb[i])
                + (4.0 * p3 - p2) * nc);
        low[i] = free
            + h * (p1 * n0
                + p2 * (4.0 * na[i] - 3.0 * n0 - nc)
                + p3 * (4.0 * n0 - 8.0 * na[i] + 4.0 * nc));
    }
    ExpStep { high, low, mid: cb }
}

/// Upper bounds that the exact solution from `y` never crosses, per component: N₁ ≤
/// max(N₁(0), I/(eV₁)·τ_s, N_g1) and N₂ ≤ max(N₂(0), N_g2) (each carrier equation relaxes
/// towards a level between its unlit value and its transparency density), and none on S.
#[inline(always)]
pub(crate) fn carrier_caps(k: &CoeffConsts, y: [f64; 3]) -> [f64; 3] {
    [
        y[0].max(k.pump / k.inv_tau_s).max(k.ng1),
        y[1].max(k.ng2),
        f64::INFINITY,
    ]
}

/// The error margin of an [`ExpStep`] ([`error_margin`]), 0 when the result leaves the
/// physical range (a negative or NaN component, or carriers above [`carrier_caps`]): unlike
/// a first-order step, the fourth-order combination can, and such a step is rejected (where
/// the stiff photon equation makes both orders wrong alike, the estimate alone can miss it).
#[inline(always)]
pub(crate) fn step_margin(tol: &Tolerances, k: &CoeffConsts, y: [f64; 3], st: &ExpStep) -> f64 {
    let [n1, n2, s] = y;
    let [h1, h2, hs] = st.high;
    let [l1, l2, ls] = st.low;
    let margin = error_margin(
        tol,
        &State { n1, n2, s },
        &State {
            n1: h1,
            n2: h2,
            s: hs,
        },
        &State {
            n1: l1,
            n2: l2,
            s: ls,
        },
    );
    let cap = carrier_caps(k, y);
    let physical = (h1 >= 0.0) & (h2 >= 0.0) & (hs >= 0.0) & (h1 <= cap[0]) & (h2 <= cap[1]);
    if physical { margin } else { 0.0 }
}

#[inline]
fn exp_update(y: &State, c: &Coeffs, h: f64) -> State {
    let f = |x: f64, a: f64, b: f64| {
        // One exp_m1 gives both e^z = 1 + (e^z − 1) and φ₁(z).
        let z = a * h;
        let e = z.exp_m1();
        x + x * e + b * h * phi1(e, z, 1.0 / z)
    };
    State {
        n1: f(y.n1, c.a[0], c.b[0]),
        n2: f(y.n2, c.a[1], c.b[1]),
        s: f(y.s, c.a[2], c.b[2]),
    }
}

/// Statistics of one integration.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    /// Accepted steps.
    pub steps: u64,
    /// Rejected steps.
    pub rejected: u64,
    /// Quiet stretches crossed analytically (not counted in `steps`).
    pub skipped: u64,
}

/// The adaptive exponential integrator. Keeps its step size between calls, so a long run
/// split into pieces behaves like one run.
#[derive(Debug, Clone)]
pub struct Integrator {
    tol: Tolerances,
    h: f64,
    stats: Stats,
    /// The last model seen and its linearisation (`None` when it has none).
    linear: Option<(Yamada, Option<Linear>)>,
}

impl Integrator {
    /// An integrator with tolerances `tol`.
    pub fn new(tol: Tolerances) -> Integrator {
        Integrator {
            tol,
            h: 1e-12,
            stats: Stats::default(),
            linear: None,
        }
    }

    /// Steps taken so far.
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// Integrates `y` from `t0` to `t1` under `drive`, calling `observe` after every
    /// accepted step. With `noise`, adds spontaneous-emission (Langevin) noise to S after
    /// each step. Errors only if the state stops being finite (it cannot for inputs in
    /// range) or the step size collapses.
    // Model, state, span, drive, noise and observer are all distinct inputs of one run.
    #[allow(clippy::too_many_arguments)]
    pub fn run<D: Drive + ?Sized>(
        &mut self,
        model: &Yamada,
        y: &mut State,
        t0: f64,
        t1: f64,
        drive: &D,
        mut noise: Option<&mut Langevin>,
        mut observe: impl FnMut(&StepInfo),
    ) -> Result<()> {
        let h_max = match noise.as_deref() {
            // Noise increments need a bounded step to resolve the diffusion.
            Some(n) => self.tol.h_max.min(n.h_max()),
            None => self.tol.h_max,
        };
        let quiet = self.tol.quiet;
        if quiet.is_some() && !matches!(&self.linear, Some((m, _)) if m == model) {
            self.linear = Some((*model, Linear::new(model)));
        }
        let consts = model.coeff_consts();
        let mut t = t0;
        // The drive is looked up once per piece (between two breaks), not at every step.
        let mut brk = drive.next_break(t);
        let mut piece = drive.piece(t);
        let mut quiet_to = drive.quiet_until(t);
        while t < t1 {
            while brk <= t {
                brk = drive.next_break(t);
                piece = drive.piece(t);
                quiet_to = drive.quiet_until(t);
            }
            let limit = t1.min(brk);
            if let (Some(q), Some((_, Some(lin)))) = (&quiet, &self.linear)
                && limit - t > 2.0 * self.h
                && quiet_to >= limit
                && (lin.is_quiet(y, q)
                    || q.settle_at_end
                        .is_some_and(|m| limit >= t1 && lin.is_settling(model, y, q, m)))
            {
                let y0 = *y;
                lin.advance(y, limit - t, noise.as_deref_mut());
                self.stats.skipped += 1;
                let info = StepInfo {
                    t0: t,
                    t: limit,
                    y0,
                    y: *y,
                    s_ext: 0.0,
                    skipped: true,
                    coeffs: model.coeffs(&y0, 0.0),
                };
                t = limit;
                observe(&info);
                continue;
            }
            let mut h = self.h.min(h_max);
            let mut hits_limit = false;
            // Within 10 as of the limit counts as reaching it (no sliver steps).
            if limit - (t + h) < 1e-17 {
                h = limit - t;
                hits_limit = true;
            }
            // Inside a segment the drive is smooth; sample it strictly inside so edges
            // belong to the segment being integrated.
            let s_ext = [
                piece.s_ext(drive, t),
                piece.s_ext(drive, t + 0.5 * h),
                piece.s_ext(drive, t + h * (1.0 - 1e-9)),
            ];
            let yv = [y.n1, y.n2, y.s];
            let st = etdrk4(&consts, yv, h, s_ext, f64::exp_m1);
            let margin = step_margin(&self.tol, &consts, yv, &st);
            let [n1, n2, s] = st.high;
            let high = State { n1, n2, s };
            let cm = st.mid;
            if rejects(margin) {
                self.stats.rejected += 1;
                self.h = h * shrink(margin);
                if self.h < 1e-20 {
                    return Err(Error::Integration(format!(
                        "integrator step size collapsed at t = {t:e} s (state {y:?})"
                    )));
                }
                continue;
            }
            self.stats.steps += 1;
            let t_new = if hits_limit { limit } else { t + h };
            let mut y_new = high;
            if let Some(n) = noise.as_deref_mut() {
                n.kick(model, &mut y_new, h);
            }
            let s_end = if hits_limit && limit == brk {
                piece.s_ext(drive, t + h * (1.0 - 1e-9))
            } else {
                piece.s_ext(drive, t_new)
            };
            let info = StepInfo {
                t0: t,
                t: t_new,
                y0: *y,
                y: y_new,
                s_ext: s_end,
                skipped: false,
                coeffs: cm,
            };
            *y = y_new;
            t = t_new;
            observe(&info);
            let grow = grow(margin);
            // A step cut short by an edge says nothing about the step size; keep the old one.
            if !hits_limit || h * grow > self.h {
                self.h = (h * grow).min(h_max);
            }
        }
        if !y.is_physical() {
            return Err(Error::Integration(format!(
                "state became unphysical: {y:?}"
            )));
        }
        Ok(())
    }
}

/// The inverse of the error norm: the smallest ratio, over N₁, N₂ and S, of a component's
/// tolerance (`atol + rtol·max(|x₀|, |x|)`) to its error estimate (high minus low order);
/// ∞ for no error, 0 for an infinite one; NaN components are passed over, as `f64::min`
/// does. The step is accepted when the margin is at least 1. (The inverse, not the norm:
/// the step-size factor is then 0.9·margin^¼, one division and a root fewer on
/// [`crate::lanes`]' chain of dependent operations from one step to the next, which
/// computes the same.)
#[inline(always)]
pub(crate) fn error_margin(tol: &Tolerances, y: &State, high: &State, low: &State) -> f64 {
    let m = |x0: f64, hi: f64, lo: f64, atol: f64| {
        (atol + tol.rtol * x0.abs().max(hi.abs())) / (hi - lo).abs()
    };
    m(y.n1, high.n1, low.n1, tol.atol_n)
        .min(m(y.n2, high.n2, low.n2, tol.atol_n))
        .min(m(y.s, high.s, low.s, tol.atol_s))
}

/// True when a step with error margin `margin` ([`error_margin`]) is rejected (below 1, or
/// NaN).
#[inline(always)]
pub(crate) fn rejects(margin: f64) -> bool {
    margin < 1.0 || margin.is_nan()
}

/// The step-size factor after a rejected step: 0.9·margin^¼ (the estimate is O(h⁴)), at
/// least 0.2; 0.1 for an infinite or NaN error. (Two square roots, which vectorise.)
#[inline(always)]
pub(crate) fn shrink(margin: f64) -> f64 {
    if margin > 0.0 {
        (0.9 * margin.sqrt().sqrt()).max(0.2)
    } else {
        0.1
    }
}

/// The step-size factor after an accepted step: 0.9·margin^¼ within [0.2, 4] (4 for no
/// error).
#[inline(always)]
pub(crate) fn grow(margin: f64) -> f64 {
    (0.9 * margin.sqrt().sqrt()).clamp(0.2, 4.0)
}

/// Classical fixed-step RK4 from `t0` to `t1` with step `dt` (the reference solution;
/// stable only for dt ≲ 0.1 ps through spikes). Calls `observe(t, state, s_ext)` after
/// every step.
pub fn rk4<D: Drive + ?Sized>(
    model: &Yamada,
    y: &mut State,
    t0: f64,
    t1: f64,
    dt: f64,
    drive: &D,
    mut observe: impl FnMut(f64, &State, f64),
) {
    let n = ((t1 - t0) / dt).round() as u64;
    let add = |y: &State, k: &State, f: f64| State {
        n1: y.n1 + f * k.n1,
        n2: y.n2 + f * k.n2,
        s: y.s + f * k.s,
    };
    for i in 0..n {
        let t = t0 + i as f64 * dt;
        // Stages sample the drive strictly inside the step, so edges on the grid are exact.
        let eps = 1e-6 * dt;
        let k1 = model.derivative(y, drive.s_ext(t + eps));
        let k2 = model.derivative(&add(y, &k1, 0.5 * dt), drive.s_ext(t + 0.5 * dt));
        let k3 = model.derivative(&add(y, &k2, 0.5 * dt), drive.s_ext(t + 0.5 * dt));
        let k4 = model.derivative(&add(y, &k3, dt), drive.s_ext(t + dt - eps));
        *y = State {
            n1: y.n1 + dt / 6.0 * (k1.n1 + 2.0 * k2.n1 + 2.0 * k3.n1 + k4.n1),
            n2: y.n2 + dt / 6.0 * (k1.n2 + 2.0 * k2.n2 + 2.0 * k3.n2 + k4.n2),
            s: y.s + dt / 6.0 * (k1.s + 2.0 * k2.s + 2.0 * k3.s + k4.s),
        };
        observe(t + dt, y, drive.s_ext(t + dt - eps));
    }
}
