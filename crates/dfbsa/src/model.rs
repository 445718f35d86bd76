//! The Yamada rate equations (the paper's equations (1)–(3)) for one biased laser.
//!
//! State: N₁, N₂ in m⁻³ (carrier densities of gain region and absorber) and S in photons;
//! time in seconds.
//!
//! ```text
//! dN₁/dt = I/(eV₁) − N₁/τ_s − (Γ₁g₁/V₁)(N₁ − N_g1)·S
//! dN₂/dt =         − N₂/τ_s − (Γ₂g₂/V₂)(N₂ − N_g2)·S
//! dS/dt  = [Γ₁g₁(N₁ − N_g1) + Γ₂g₂(N₂ − N_g2)]·S − (S − S_ext)/τ_ph + β_sp·N₁V₁/τ_s
//! ```
//!
//! Each equation is linear in its own variable given the others: dx/dt = a·x + b with
//! b ≥ 0 (and a ≤ 0 for the carriers), which is what the exponential integrator in
//! [`crate::integrate`] exploits to stay stable and non-negative.

use crate::error::Result;
use crate::params::{Bias, DeviceParams, ELEMENTARY_CHARGE};

/// The laser's state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct State {
    /// Gain-region carrier density, m⁻³.
    pub n1: f64,
    /// Absorber carrier density, m⁻³.
    pub n2: f64,
    /// Intracavity photon number.
    pub s: f64,
}

impl State {
    /// True when every component is finite and ≥ 0.
    pub fn is_physical(&self) -> bool {
        [self.n1, self.n2, self.s]
            .iter()
            .all(|v| v.is_finite() && *v >= 0.0)
    }
}

/// Linear coefficients (a, b) of dx/dt = a·x + b for N₁, N₂, S, frozen at one state.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Coeffs {
    pub a: [f64; 3],
    pub b: [f64; 3],
}

/// The constants of [`Yamada::coeffs`] (named as in [`Yamada`]).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct CoeffConsts {
    pub inv_tau_s: f64,
    pub inv_tau_ph: f64,
    pub c1: f64,
    pub c2: f64,
    pub c1v: f64,
    pub c2v: f64,
    pub ng1: f64,
    pub ng2: f64,
    pub pump: f64,
    pub sp: f64,
}

impl CoeffConsts {
    /// [`Yamada::coeffs`] at `y` = (N₁, N₂, S), in the same operations.
    #[inline(always)]
    pub(crate) fn coeffs(&self, y: [f64; 3], s_ext: f64) -> Coeffs {
        let [n1, n2, s] = y;
        Coeffs {
            a: [
                -self.inv_tau_s - self.c1v * s,
                -self.inv_tau_s - self.c2v * s,
                self.c1 * (n1 - self.ng1) + self.c2 * (n2 - self.ng2) - self.inv_tau_ph,
            ],
            b: [
                self.pump + self.c1v * self.ng1 * s,
                self.c2v * self.ng2 * s,
                s_ext * self.inv_tau_ph + self.sp * n1,
            ],
        }
    }
}

/// One laser at one bias: Table 1 folded into the handful of constants the equations use.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Yamada {
    params: DeviceParams,
    current: f64,
    /// I/(eV₁), m⁻³ s⁻¹.
    pump: f64,
    inv_tau_s: f64,
    inv_tau_ph: f64,
    /// Γ₁g₁, Γ₂g₂: modal gain per unit inversion, m³/s.
    c1: f64,
    c2: f64,
    /// Γg/V: carrier depletion per photon, s⁻¹.
    c1v: f64,
    c2v: f64,
    ng1: f64,
    ng2: f64,
    /// β_sp·V₁/τ_s: spontaneous photons per second per unit N₁.
    sp: f64,
}

impl Yamada {
    /// The model of a device with `params` at `bias` (validated).
    pub fn new(params: &DeviceParams, bias: Bias) -> Result<Yamada> {
        params.validate("device parameters")?;
        let current = bias.current(params)?;
        let g1 = &params.gain_region;
        let g2 = &params.absorber;
        Ok(Yamada {
            params: *params,
            current,
            pump: current / (ELEMENTARY_CHARGE * g1.volume),
            inv_tau_s: 1.0 / params.carrier_lifetime,
            inv_tau_ph: 1.0 / params.photon_lifetime,
            c1: g1.confinement * g1.gain_coefficient,
            c2: g2.confinement * g2.gain_coefficient,
            c1v: g1.confinement * g1.gain_coefficient / g1.volume,
            c2v: g2.confinement * g2.gain_coefficient / g2.volume,
            ng1: g1.transparency_density,
            ng2: g2.transparency_density,
            sp: params.beta_sp * g1.volume / params.carrier_lifetime,
        })
    }

    /// The device parameters.
    pub fn params(&self) -> &DeviceParams {
        &self.params
    }

    /// Bias current, A.
    pub fn current(&self) -> f64 {
        self.current
    }

    /// Threshold current of the device, A (see [`DeviceParams::threshold_current`]).
    pub fn threshold_current(&self) -> f64 {
        self.params.threshold_current()
    }

    /// Net gain rate of the photon number, s⁻¹: Γ₁g₁(N₁−N_g1) + Γ₂g₂(N₂−N_g2) − 1/τ_ph.
    #[inline]
    pub fn net_gain(&self, n1: f64, n2: f64) -> f64 {
        self.c1 * (n1 - self.ng1) + self.c2 * (n2 - self.ng2) - self.inv_tau_ph
    }

    /// Spontaneous emission into the mode, photons/s: β_sp·N₁V₁/τ_s.
    #[inline]
    pub fn spontaneous_rate(&self, n1: f64) -> f64 {
        self.sp * n1
    }

    /// Right-hand side of equations (1)–(3) with `s_ext` injected photons.
    #[inline]
    pub fn derivative(&self, y: &State, s_ext: f64) -> State {
        State {
            n1: self.pump - y.n1 * self.inv_tau_s - self.c1v * (y.n1 - self.ng1) * y.s,
            n2: -y.n2 * self.inv_tau_s - self.c2v * (y.n2 - self.ng2) * y.s,
            s: (self.c1 * (y.n1 - self.ng1) + self.c2 * (y.n2 - self.ng2)) * y.s
                - (y.s - s_ext) * self.inv_tau_ph
                + self.sp * y.n1,
        }
    }

    /// The equations as dx/dt = a·x + b per variable, frozen at `y`.
    #[inline]
    pub(crate) fn coeffs(&self, y: &State, s_ext: f64) -> Coeffs {
        Coeffs {
            a: [
                -self.inv_tau_s - self.c1v * y.s,
                -self.inv_tau_s - self.c2v * y.s,
                self.net_gain(y.n1, y.n2),
            ],
            b: [
                self.pump + self.c1v * self.ng1 * y.s,
                self.c2v * self.ng2 * y.s,
                s_ext * self.inv_tau_ph + self.sp * y.n1,
            ],
        }
    }

    /// The constants [`Yamada::coeffs`] reads, for [`crate::lanes`], which evaluates the same
    /// expressions on several lasers at once.
    pub(crate) fn coeff_consts(&self) -> CoeffConsts {
        CoeffConsts {
            inv_tau_s: self.inv_tau_s,
            inv_tau_ph: self.inv_tau_ph,
            c1: self.c1,
            c2: self.c2,
            c1v: self.c1v,
            c2v: self.c2v,
            ng1: self.ng1,
            ng2: self.ng2,
            pump: self.pump,
            sp: self.sp,
        }
    }

    /// ∂f/∂y of equations (1)–(3) at `y` (rows and columns N₁, N₂, S); the injection
    /// enters additively and drops out.
    pub(crate) fn jacobian(&self, y: &State) -> [[f64; 3]; 3] {
        [
            [
                -self.inv_tau_s - self.c1v * y.s,
                0.0,
                -self.c1v * (y.n1 - self.ng1),
            ],
            [
                0.0,
                -self.inv_tau_s - self.c2v * y.s,
                -self.c2v * (y.n2 - self.ng2),
            ],
            [
                self.c1 * y.s + self.sp,
                self.c2 * y.s,
                self.net_gain(y.n1, y.n2),
            ],
        ]
    }

    /// Carrier densities in steady state for a constant photon number `s`.
    fn carriers_at(&self, s: f64) -> (f64, f64) {
        let n1 = (self.pump + self.c1v * self.ng1 * s) / (self.inv_tau_s + self.c1v * s);
        let n2 = self.c2v * self.ng2 * s / (self.inv_tau_s + self.c2v * s);
        (n1, n2)
    }

    /// The resting state without injection: the lowest fixed point of (1)–(3), i.e. the
    /// smallest S > 0 where dS/dt = 0 with the carriers in equilibrium. Below threshold
    /// this is the quiescent "off" state the neuron sits in between inputs. Returns `None`
    /// when no fixed point exists below 10¹⁰ photons.
    pub fn steady_state(&self) -> Option<State> {
        let f = |s: f64| {
            let (n1, n2) = self.carriers_at(s);
            self.net_gain(n1, n2) * s + self.sp * n1
        };
        // f(0) > 0 (spontaneous emission); scan upward in factors of 2 for the first sign change.
        let mut lo = 0.0;
        let mut hi = 1e-3;
        while f(hi) > 0.0 {
            lo = hi;
            hi *= 2.0;
            if hi > 1e10 {
                return None;
            }
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if f(mid) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
            if hi - lo <= 1e-12 * hi {
                break;
            }
        }
        let s = 0.5 * (lo + hi);
        let (n1, n2) = self.carriers_at(s);
        Some(State { n1, n2, s })
    }

    /// A start state: the steady state, or — when there is none — the unlit laser with its
    /// gain carriers at the pump's level (what switching the bias on gives).
    pub fn rest_state(&self) -> State {
        self.steady_state().unwrap_or(State {
            n1: self.pump / self.inv_tau_s,
            n2: 0.0,
            s: 1.0,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steady_state_is_a_fixed_point() {
        let m = Yamada::new(&DeviceParams::default(), Bias::ThresholdFraction(0.95)).unwrap();
        let y = m.steady_state().unwrap();
        let d = m.derivative(&y, 0.0);
        assert!(d.n1.abs() < 1e-9 * y.n1 / 1e-9, "{d:?}");
        assert!(d.s.abs() < 1e-6 * m.spontaneous_rate(y.n1), "{d:?}");
        // Below threshold the net gain is negative and S is a few hundred photons.
        assert!(m.net_gain(y.n1, y.n2) < 0.0);
        assert!(y.s > 10.0 && y.s < 1e4, "{y:?}");
    }
}
