//! Physics checks against the independent reference (a scipy solution of the same
//! equations): I_th = 59.953 mA; at 0.95 I_th and 100 ps rectangular pulses the excitation
//! threshold is ≈ 8,783 photons; a spike at 2× threshold peaks at ≈ 1.62e7 photons with
//! ≈ 11 ps FWHM; self-pulsation at 70 / 80 / 90 mA is ≈ 2.36 / 3.78 / 5.44 GHz.

use dfbsa::detect::{Detector, spikes_in_trace};
use dfbsa::drive::{Pulse, PulseShape, PulseTrain};
use dfbsa::integrate::{Tolerances, rk4};
use dfbsa::model::{State, Yamada};
use dfbsa::neuron::{Neuron, Regime};
use dfbsa::params::{Bias, DeviceParams};
use dfbsa::sim::{Record, RunOptions, simulate};

const W: f64 = 100e-12;
const RECT: PulseShape = PulseShape::Rectangular;

fn neuron(frac: f64) -> Neuron {
    Neuron::new(&DeviceParams::default(), Bias::ThresholdFraction(frac)).unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn excitation_threshold_matches_reference() {
    let thr = neuron(0.95).excitation_threshold(RECT, W).unwrap();
    assert!(rel(thr, 8783.0) < 0.005, "threshold {thr}");
}

#[test]
fn in_window_sub_threshold_gives_none_and_double_gives_exactly_one() {
    let n = neuron(0.95);
    let thr = n.excitation_threshold(RECT, W).unwrap();
    let train = |a: f64| {
        PulseTrain::new(
            RECT,
            W,
            vec![Pulse {
                start: 0.2e-9,
                amplitude: a,
            }],
        )
    };
    let sub = n.respond(&train(0.9 * thr).unwrap(), 5e-9).unwrap();
    assert_eq!(sub[0].spikes, 0, "{sub:?}");
    assert!(sub[0].peak_photons < 1e5, "{sub:?}");
    let sup = n
        .run(&train(2.0 * thr).unwrap(), 5e-9, Record::None)
        .unwrap();
    assert_eq!(sup.spikes.len(), 1, "{:?}", sup.spikes);
    assert!(rel(sup.spikes[0].peak, 1.62e7) < 0.01, "{:?}", sup.spikes);
}

#[test]
fn no_spike_below_the_excitable_window_even_for_strong_input() {
    // 0.80 I_th is below the window (≈ 0.87–0.975 I_th). Pulses up to ~30× the in-window
    // threshold give only a graded sub-spike response. (Far stronger ones, ≳ 3.7e5 photons,
    // are amplified past the detector level without any all-or-none threshold; the regime
    // test below tells them apart.)
    let n = neuron(0.80);
    for a in [1e3, 1e4, 5e4, 1e5, 2e5, 3e5] {
        assert!(!n.fires(RECT, W, a).unwrap(), "fired at {a}");
    }
    assert_eq!(n.regime().unwrap(), Regime::Quiescent);
}

#[test]
fn regimes_across_bias() {
    assert_eq!(neuron(0.83).regime().unwrap(), Regime::Quiescent);
    for f in [0.88, 0.95, 0.97] {
        let r = neuron(f).regime().unwrap();
        assert!(matches!(r, Regime::Excitable { .. }), "{f}: {r:?}");
    }
    assert!(matches!(
        neuron(0.99).regime().unwrap(),
        Regime::SelfPulsing { .. }
    ));
    assert_eq!(neuron(1.8).regime().unwrap(), Regime::ContinuousWave);
}

#[test]
fn temporal_integration_of_two_sub_threshold_pulses() {
    let n = neuron(0.95);
    let thr = n.excitation_threshold(RECT, W).unwrap();
    let a = 0.7 * thr;
    assert!(!n.fires(RECT, W, a).unwrap());
    assert!(
        n.pair_fires(RECT, W, a, 0.5e-9).unwrap(),
        "0.5 ns apart should fire"
    );
    assert!(
        !n.pair_fires(RECT, W, a, 3e-9).unwrap(),
        "3 ns apart should not fire"
    );
}

#[test]
fn refractory_period() {
    let n = neuron(0.95);
    let thr = n.excitation_threshold(RECT, W).unwrap();
    let a = 2.0 * thr;
    let first = n
        .run(
            &PulseTrain::new(
                RECT,
                W,
                vec![Pulse {
                    start: 0.2e-9,
                    amplitude: a,
                }],
            )
            .unwrap(),
            3e-9,
            Record::None,
        )
        .unwrap();
    let t_spike = first.spikes[0].time;
    let second_fires = |delay: f64| {
        let onset = t_spike + delay;
        let tr = PulseTrain::new(
            RECT,
            W,
            vec![
                Pulse {
                    start: 0.2e-9,
                    amplitude: a,
                },
                Pulse {
                    start: onset,
                    amplitude: a,
                },
            ],
        )
        .unwrap();
        let r = n.run(&tr, onset + 3e-9, Record::None).unwrap();
        r.spikes.iter().filter(|s| s.time > onset).count()
    };
    assert_eq!(second_fires(0.8e-9), 0);
    assert_eq!(second_fires(5e-9), 1);
    let refr = n.refractory_period(RECT, W, a).unwrap();
    assert!(refr > 0.8e-9 && refr < 2e-9, "refractory {refr}");
}

#[test]
fn self_pulsation_frequencies() {
    for (ma, ghz) in [(70.0, 2.36), (80.0, 3.78), (90.0, 5.44)] {
        let n = Neuron::new(&DeviceParams::default(), Bias::MilliAmps(ma)).unwrap();
        let f = n.self_pulsation_frequency().unwrap().unwrap() / 1e9;
        assert!(rel(f, ghz) < 0.01, "{ma} mA: {f} GHz");
    }
    assert_eq!(neuron(0.95).self_pulsation_frequency().unwrap(), None);
}

#[test]
fn self_pulsation_frequency_ignores_a_spike_cut_off_by_the_end_of_the_run() {
    // The 40 ns free run at 90 mA ends, at some tolerances, while a spike is still rising
    // (the detector reports it with the run's end as its time); counted, it shortens the
    // last interval by up to a period, which moves the figure by up to 1/136 and by 6e-4 in
    // the case that found it. RK4 at 0.01 ps gives 5.44318 GHz. Over a scan of tolerances
    // around the default (some of which end inside a spike), every figure stays within 5e-5
    // of it (the default's own error is 1e-5), and the converged one within 1e-6.
    let n = Neuron::new(&DeviceParams::default(), Bias::MilliAmps(90.0)).unwrap();
    let at = |rtol: f64, h_max: f64| {
        n.with_tolerances(Tolerances {
            rtol,
            h_max,
            ..Tolerances::default()
        })
        .self_pulsation_frequency()
        .unwrap()
        .unwrap()
            / 1e9
    };
    let rk4 = 5.44318;
    let converged = at(1e-8, 1e-12);
    assert!(rel(converged, rk4) < 1e-6, "{converged} GHz");
    let h_max = Tolerances::default().h_max;
    for i in 0..16 {
        let rtol = 1e-4 * (1.0 + 2.0 * i as f64 / 15.0);
        let f = at(rtol, h_max);
        assert!(rel(f, rk4) < 5e-5, "rtol {rtol}: {f} GHz vs {rk4}");
    }
}

/// Spike time, peak and FWHM of the adaptive solution vs classical RK4 at dt = 0.01 ps.
fn compare_with_rk4(bias: Bias, shape: PulseShape, amplitude: f64, t_end: f64, turn_on: bool) {
    let p = DeviceParams::default();
    let model = Yamada::new(&p, bias).unwrap();
    let y0 = if turn_on {
        // Bias switched on at t = 0: unlit, gain carriers at the pump level.
        State {
            n1: model.current() / (1.602176634e-19 * p.gain_region.volume) * p.carrier_lifetime,
            n2: 0.0,
            s: 1.0,
        }
    } else {
        model.rest_state()
    };
    let train = PulseTrain::new(
        shape,
        W,
        vec![Pulse {
            start: 0.2e-9,
            amplitude,
        }],
    )
    .unwrap();
    let opts = RunOptions {
        record: Record::Steps,
        ..RunOptions::default()
    };
    let r = simulate(&model, y0, 0.0, t_end, &train, &opts, None, |_| {}).unwrap();
    let tr = r.trace.unwrap();
    let det = Detector::default();
    let late = |v: Vec<dfbsa::detect::TraceSpike>| {
        v.into_iter()
            .filter(|s| s.time > 50e-12)
            .collect::<Vec<_>>()
    };
    let fast = late(spikes_in_trace(&tr.t, &tr.output(), &det));

    let mut y = y0;
    let (mut ts, mut vs) = (Vec::new(), Vec::new());
    rk4(&model, &mut y, 0.0, t_end, 0.01e-12, &train, |t, y, se| {
        ts.push(t);
        vs.push(y.s - se);
    });
    let slow = late(spikes_in_trace(&ts, &vs, &det));
    assert!(!slow.is_empty());
    assert_eq!(fast.len(), slow.len(), "{fast:?} vs {slow:?}");
    for (f, s) in fast.iter().zip(&slow) {
        // Timing relative to the pulse onset (the spike latency) when driven.
        let t_ref = if amplitude > 0.0 { 0.2e-9 } else { 0.0 };
        assert!(rel(f.time - t_ref, s.time - t_ref) < 0.01, "{f:?} vs {s:?}");
        assert!(rel(f.peak, s.peak) < 0.01, "{f:?} vs {s:?}");
        assert!(rel(f.fwhm, s.fwhm) < 0.01, "{f:?} vs {s:?}");
    }
}

#[test]
fn adaptive_matches_fine_rk4_on_a_spike() {
    let thr = neuron(0.95).excitation_threshold(RECT, W).unwrap();
    compare_with_rk4(Bias::ThresholdFraction(0.95), RECT, 2.0 * thr, 1e-9, false);
    compare_with_rk4(
        Bias::ThresholdFraction(0.95),
        PulseShape::Gaussian,
        1.2 * thr,
        1.2e-9,
        false,
    );
    // Close to threshold the latency is long and sensitive: a hard case for timing.
    compare_with_rk4(
        Bias::ThresholdFraction(0.95),
        RECT,
        1.01 * thr,
        1.5e-9,
        false,
    );
}

#[test]
fn adaptive_matches_fine_rk4_while_self_pulsing() {
    compare_with_rk4(Bias::MilliAmps(90.0), RECT, 0.0, 3e-9, true);
    compare_with_rk4(Bias::MilliAmps(70.0), RECT, 0.0, 3e-9, true);
}

#[test]
fn spike_shape_matches_reference() {
    let n = neuron(0.95);
    let thr = n.excitation_threshold(RECT, W).unwrap();
    let train = PulseTrain::new(
        RECT,
        W,
        vec![Pulse {
            start: 0.2e-9,
            amplitude: 2.0 * thr,
        }],
    )
    .unwrap();
    let tr = n.run(&train, 1e-9, Record::Steps).unwrap().trace.unwrap();
    let s = spikes_in_trace(&tr.t, &tr.output(), &Detector::default());
    assert_eq!(s.len(), 1);
    assert!(rel(s[0].peak, 1.62e7) < 0.01, "{s:?}");
    assert!(rel(s[0].fwhm, 11e-12) < 0.05, "{s:?}");
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(24))]
    /// N1, N2, S stay finite and ≥ 0 at every step for any bias and input in range.
    #[test]
    fn states_never_negative_or_nan(
        frac in 0.3f64..3.0,
        amps in proptest::collection::vec(0.0f64..1e8, 1..4),
        width_ps in 5.0f64..1000.0,
        gaussian in proptest::bool::ANY,
    ) {
        let shape = if gaussian { PulseShape::Gaussian } else { RECT };
        let width = width_ps * 1e-12;
        let period = shape.extent(width) + 1e-9;
        let train = PulseTrain::multiplexed(shape, width, period, 0.1e-9, &amps).unwrap();
        let r = neuron(frac).run(&train, 0.1e-9 + amps.len() as f64 * period, Record::Steps).unwrap();
        let tr = r.trace.unwrap();
        for v in tr.s.iter().chain(&tr.n1).chain(&tr.n2) {
            proptest::prop_assert!(v.is_finite() && *v >= 0.0, "{v}");
        }
    }
}
