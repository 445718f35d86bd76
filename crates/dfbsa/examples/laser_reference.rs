//! The README's table of what the library computes (threshold current, excitation
//! threshold, spike peak and width, self-pulsation frequencies, excitable window), for
//! checking that a change to the integrator leaves it alone, with the steps of each
//! self-pulsation run (40 ns of free running: the longest runs without a pulse to reset
//! the phase, so the most sensitive to the integrator's phase error):
//!
//! ```text
//! cargo run --release -p dfbsa --example laser_reference
//! ```

use dfbsa::detect::{Detector, spikes_in_trace};
use dfbsa::drive::Pulse;
use dfbsa::{Bias, DeviceParams, Neuron, PulseShape, PulseTrain, Record, Regime};

const RECT: PulseShape = PulseShape::Rectangular;
const W: f64 = 100e-12;

fn neuron(bias: Bias) -> Neuron {
    Neuron::new(&DeviceParams::default(), bias).expect("neuron")
}

fn main() {
    let n = neuron(Bias::ThresholdFraction(0.95));
    println!("threshold current {:.3} mA", n.threshold_current_ma());
    let thr = n.excitation_threshold(RECT, W).expect("threshold");
    println!("excitation threshold (0.95 I_th, 100 ps rectangular) {thr:.1} photons");
    // As in tests/physics.rs: one pulse at twice the threshold, the trace's step ends.
    let train = PulseTrain::new(
        RECT,
        W,
        vec![Pulse {
            start: 0.2e-9,
            amplitude: 2.0 * thr,
        }],
    )
    .expect("train");
    let tr = n
        .run(&train, 1e-9, Record::Steps)
        .expect("run")
        .trace
        .expect("trace");
    let s = spikes_in_trace(&tr.t, &tr.output(), &Detector::default());
    println!(
        "spike at 2x threshold: peak {:.4e} photons, FWHM {:.2} ps ({} spikes)",
        s[0].peak,
        s[0].fwhm * 1e12,
        s.len()
    );
    for ma in [70.0, 80.0, 90.0] {
        let f = neuron(Bias::MilliAmps(ma))
            .self_pulsation_frequency()
            .expect("free run")
            .unwrap_or(0.0);
        // The free run's steps (as in Neuron::self_pulsation_frequency).
        let nn = neuron(Bias::MilliAmps(ma));
        let m = nn.model();
        let mut y0 = m.rest_state();
        y0.s *= 1.5;
        let r = dfbsa::sim::simulate(
            m,
            y0,
            0.0,
            40e-9,
            &dfbsa::drive::NoDrive,
            nn.options(),
            None,
            |_| {},
        )
        .expect("free run");
        println!(
            "self-pulsation at {ma} mA: {:.4} GHz ({} steps in 40 ns)",
            f / 1e9,
            r.stats.steps
        );
    }
    // The excitable window's edges to 0.001 I_th.
    let excitable = |f: f64| {
        matches!(
            neuron(Bias::ThresholdFraction(f)).regime().expect("regime"),
            Regime::Excitable { .. }
        )
    };
    let lo = (850..900)
        .map(|i| i as f64 / 1000.0)
        .find(|&f| excitable(f));
    let hi = (960..1000)
        .map(|i| i as f64 / 1000.0)
        .take_while(|&f| excitable(f))
        .last();
    println!("excitable window {lo:?} .. {hi:?} I_th");
}
