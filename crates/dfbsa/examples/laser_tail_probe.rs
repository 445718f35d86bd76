//! Evaluation of an adiabatic tail (issue 18, idea 2), not a path of the library: how many
//! of the standard workload's steps fall after the point where a slot's tail could be
//! crossed on the slow manifold, and how accurate that crossing is against RK4 at 0.01 ps.
//!
//! ```text
//! cargo run --release -p dfbsa --example laser_tail_probe [CHANNELS] [SAMPLES] [H_TAIL_S] [S_TOL]
//! ```
//!
//! In a slot's tail (no injection until the next pulse, net gain G well below zero) the
//! photon number relaxes at rate |G| ≈ 2·10¹¹ s⁻¹ while the carriers move at ≈ 10⁹ s⁻¹, so S
//! sits on its quasi-steady value S_qs = β_sp·N₁V₁/τ_s / (−G) plus the lag Ṡ_qs/G (first order
//! in (d ln S/dt)/|G| ≈ 10⁻³). The carriers then obey a smooth two-variable system, integrated
//! here with classical RK4 at steps ≤ `H_TAIL_S` to the slot's end. The S-coupling of the
//! carrier equations cannot be dropped: Γ₂g₂/V₂·τ_s·S ≈ 0.015 at S = 230 photons, and that
//! term is the whole source of N₂ at rest.
//!
//! Two runs per channel, slot by slot (quiet skips on, no settling at the end): the
//! adaptive integrator through every slot, and the same until the tail test holds (5 ps
//! checks: after the pulse plus 20 ps, no spike in progress, G ≤ G*/2 with G* the resting
//! net gain, |S − S_qs| ≤ `S_TOL`·S_qs), then the tail solution. The steps the first run takes
//! before its own step ends first pass the test are the steps a tail solution would leave.

use dfbsa::array::standard_workload;
use dfbsa::detect::{Detector, OnlineDetector};
use dfbsa::integrate::{Integrator, rk4};
use dfbsa::{ArrayConfig, DeviceParams, LaserArray, PulseTrain, QuietSkip, State, Tolerances};

/// The rate equations' constants (as in `dfbsa::model`, which keeps them private).
struct Consts {
    pump: f64,
    its: f64,
    c1: f64,
    c2: f64,
    c1v: f64,
    c2v: f64,
    ng1: f64,
    ng2: f64,
    itp: f64,
    sp: f64,
}

impl Consts {
    fn new(p: &DeviceParams, current: f64) -> Consts {
        let (g1, g2) = (&p.gain_region, &p.absorber);
        Consts {
            pump: current / (dfbsa::params::ELEMENTARY_CHARGE * g1.volume),
            its: 1.0 / p.carrier_lifetime,
            c1: g1.confinement * g1.gain_coefficient,
            c2: g2.confinement * g2.gain_coefficient,
            c1v: g1.confinement * g1.gain_coefficient / g1.volume,
            c2v: g2.confinement * g2.gain_coefficient / g2.volume,
            ng1: g1.transparency_density,
            ng2: g2.transparency_density,
            itp: 1.0 / p.photon_lifetime,
            sp: p.beta_sp * g1.volume / p.carrier_lifetime,
        }
    }

    fn gain(&self, n1: f64, n2: f64) -> f64 {
        self.c1 * (n1 - self.ng1) + self.c2 * (n2 - self.ng2) - self.itp
    }

    fn carriers(&self, n1: f64, n2: f64, s: f64) -> (f64, f64) {
        (
            self.pump - n1 * self.its - self.c1v * (n1 - self.ng1) * s,
            -n2 * self.its - self.c2v * (n2 - self.ng2) * s,
        )
    }

    /// S on the slow manifold to first order: S_qs + Ṡ_qs/G.
    fn s_slow(&self, n1: f64, n2: f64) -> f64 {
        let g = self.gain(n1, n2);
        let sq = self.sp * n1 / -g;
        let (d1, d2) = self.carriers(n1, n2, sq);
        let gd = self.c1 * d1 + self.c2 * d2;
        let sqd = self.sp * d1 / -g + self.sp * n1 * gd / (g * g);
        sq + sqd / g
    }

    fn slow_rhs(&self, n1: f64, n2: f64) -> (f64, f64) {
        self.carriers(n1, n2, self.s_slow(n1, n2))
    }

    /// Crosses `dt` on the slow manifold with RK4 at steps ≤ `h_max`; returns the steps.
    fn tail(&self, y: &mut State, dt: f64, h_max: f64) -> usize {
        let n = (dt / h_max).ceil().max(1.0) as usize;
        let h = dt / n as f64;
        let (mut a, mut b) = (y.n1, y.n2);
        for _ in 0..n {
            let k1 = self.slow_rhs(a, b);
            let k2 = self.slow_rhs(a + 0.5 * h * k1.0, b + 0.5 * h * k1.1);
            let k3 = self.slow_rhs(a + 0.5 * h * k2.0, b + 0.5 * h * k2.1);
            let k4 = self.slow_rhs(a + h * k3.0, b + h * k3.1);
            a += h / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
            b += h / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
        }
        *y = State {
            n1: a,
            n2: b,
            s: self.s_slow(a, b),
        };
        n
    }
}

/// Largest slot-start errors (N₁ and S relative, N₂ relative to N_g2) and spike times.
#[derive(Default)]
struct Errors {
    n1: f64,
    n2: f64,
    s: f64,
    spike_t: f64,
}

impl Errors {
    fn state(&mut self, y: &State, r: &State, ng2: f64) {
        self.n1 = self.n1.max((y.n1 / r.n1 - 1.0).abs());
        self.n2 = self.n2.max((y.n2 - r.n2).abs() / ng2);
        self.s = self.s.max((y.s / r.s - 1.0).abs());
    }
}

fn main() {
    let arg: Vec<String> = std::env::args().collect();
    let channels: usize = arg.get(1).map_or(6, |s| s.parse().expect("CHANNELS"));
    let samples: usize = arg.get(2).map_or(20, |s| s.parse().expect("SAMPLES"));
    let h_tail: f64 = arg.get(3).map_or(250e-12, |s| s.parse().expect("H_TAIL_S"));
    let s_tol: f64 = arg.get(4).map_or(1e-2, |s| s.parse().expect("S_TOL"));
    let config = ArrayConfig::default();
    let params = DeviceParams::default();
    let array = LaserArray::new(&params, config).expect("array");
    let inputs = standard_workload(channels, samples, 1.0);
    let ch = &array.channels()[0];
    let model = ch.neuron.model();
    let k = Consts::new(&params, model.current());
    let rest = model.rest_state();
    let g_rest = model.net_gain(rest.n1, rest.n2);
    let tol = Tolerances {
        quiet: config.tol.quiet.map(|q| QuietSkip {
            settle_at_end: None,
            ..q
        }),
        ..config.tol
    };
    let per = config.period;
    let on_manifold = |y: &State, since_pulse: f64, in_spike: bool| {
        let sq = k.s_slow(y.n1, y.n2);
        since_pulse >= config.width + 20e-12
            && !in_spike
            && model.net_gain(y.n1, y.n2) <= 0.5 * g_rest
            && (y.s - sq).abs() <= s_tol * sq
    };
    let (mut steps, mut steps_before, mut steps_hybrid, mut tail_steps) = (0u64, 0u64, 0u64, 0);
    let (mut plain, mut hybrid) = (Errors::default(), Errors::default());
    let mut spike_mismatch = 0;
    for c in 0..channels {
        let amps: Vec<f64> = inputs.iter().map(|r| ch.k * r[c]).collect();
        let train =
            PulseTrain::multiplexed(config.shape, config.width, per, 0.0, &amps).expect("train");
        let mut y = rest;
        let mut det = OnlineDetector::new(Detector::default());
        let (mut ref_spikes, mut ref_slot) = (Vec::new(), Vec::new());
        let per_steps = (per / 0.01e-12).round() as u64;
        let mut i = 0u64;
        rk4(
            model,
            &mut y,
            0.0,
            samples as f64 * per,
            0.01e-12,
            &train,
            |t, y, se| {
                i += 1;
                if let Some(s) = det.push(t, y.s, se) {
                    ref_spikes.push(s.time);
                }
                if i.is_multiple_of(per_steps) {
                    ref_slot.push(*y);
                }
            },
        );
        for with_tail in [false, true] {
            let mut integ = Integrator::new(tol);
            let mut y = rest;
            let mut det = OnlineDetector::new(Detector::default());
            let mut spikes = Vec::new();
            for (slot, r) in ref_slot.iter().enumerate() {
                let t0 = slot as f64 * per;
                let t1 = t0 + per;
                let mut t = t0;
                let mut seen = false;
                while t < t1 {
                    let tn = if with_tail { (t + 5e-12).min(t1) } else { t1 };
                    integ
                        .run(model, &mut y, t, tn, &train, None, |st| {
                            if let Some(s) = det.push(st.t, st.y.s, st.s_ext) {
                                spikes.push(s.time);
                            }
                            if !with_tail && !seen {
                                steps_before += 1;
                                seen = on_manifold(&st.y, st.t - t0, det.finish_peek());
                            }
                        })
                        .expect("run");
                    t = tn;
                    if with_tail && t < t1 && on_manifold(&y, t - t0, det.finish_peek()) {
                        tail_steps += k.tail(&mut y, t1 - t, h_tail);
                        t = t1;
                    }
                }
                if with_tail { &mut hybrid } else { &mut plain }.state(&y, r, k.ng2);
            }
            if let Some(s) = det.finish() {
                spikes.push(s.time);
            }
            let e = if with_tail { &mut hybrid } else { &mut plain };
            if spikes.len() == ref_spikes.len() {
                for (a, b) in spikes.iter().zip(&ref_spikes) {
                    e.spike_t = e.spike_t.max((a - b).abs());
                }
            } else {
                spike_mismatch += 1;
            }
            if with_tail {
                steps_hybrid += integ.stats().steps;
            } else {
                steps += integ.stats().steps;
            }
        }
    }
    let n = (channels * samples) as f64;
    println!(
        "{channels}x{samples}, tail RK4 steps <= {h_tail:e} s, |S - S_qs| <= {s_tol:e} S_qs; \
         runs with a spike count unlike RK4's: {spike_mismatch}"
    );
    println!(
        "adaptive: {:.1} steps/sample, {:.1} of them before the tail test first holds; spike \
         time max {:.3} ps, slot-start N1 {:.2e}, N2/Ng2 {:.2e}, S {:.2e}",
        steps as f64 / n,
        steps_before as f64 / n,
        plain.spike_t * 1e12,
        plain.n1,
        plain.n2,
        plain.s
    );
    println!(
        "with the tail: {:.1} steps/sample (5 ps checks add step ends) + {:.1} tail RK4 steps; \
         spike time max {:.3} ps, slot-start N1 {:.2e}, N2/Ng2 {:.2e}, S {:.2e}",
        steps_hybrid as f64 / n,
        tail_steps as f64 / n,
        hybrid.spike_t * 1e12,
        hybrid.n1,
        hybrid.n2,
        hybrid.s
    );
}

/// Whether a spike is in progress, without ending it (the detector's flag is private).
trait InSpike {
    fn finish_peek(&self) -> bool;
}

impl InSpike for OnlineDetector {
    fn finish_peek(&self) -> bool {
        self.clone().finish().is_some()
    }
}
