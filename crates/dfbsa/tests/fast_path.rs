//! The fast path (quiet stretches crossed analytically, `dfbsa::quiet`) against the
//! reference integrator (every stretch stepped), on noiseless and seeded-noise inputs.
//!
//! Stated tolerances: on noiseless chained samples the same spikes in the same slots,
//! spike times within 0.5 ps + 5 % of the spike's latency (near threshold the latency
//! diverges) and peaks within 0.1 %; the state at the end of a quiet
//! stretch within 10⁻⁴ of the resting carrier density; the excitation threshold right
//! after a spike within 2·10⁻⁵ (five times below the calibration's 10⁻⁴ resolution).
//! Under seeded noise the fast path is reproducible per seed, and its firing probability
//! near the 50 % point agrees with the reference's within binomial error.

use dfbsa::array::standard_workload;
use dfbsa::sim::{RunOptions, simulate};
use dfbsa::{
    ArrayConfig, Bias, DeviceParams, LaserArray, NoiseConfig, PulseShape, PulseTrain, Record,
    Tolerances, Yamada,
};

fn reference() -> Tolerances {
    Tolerances {
        quiet: None,
        ..Tolerances::default()
    }
}

fn model() -> Yamada {
    Yamada::new(&DeviceParams::default(), Bias::ThresholdFraction(0.95)).unwrap()
}

#[test]
fn noiseless_chained_samples_match_the_reference() {
    let m = model();
    let thr = dfbsa::Neuron::new(&DeviceParams::default(), Bias::default())
        .unwrap()
        .excitation_threshold(PulseShape::Rectangular, 100e-12)
        .unwrap();
    for period in [5e-9, 10e-9] {
        // 60 samples in [0, 2·threshold): about half spike, some right after a spike.
        let amps: Vec<f64> = standard_workload(1, 60, 1.0)
            .iter()
            .map(|r| r[0] * thr)
            .collect();
        let train =
            PulseTrain::multiplexed(PulseShape::Rectangular, 100e-12, period, 0.0, &amps).unwrap();
        let t_end = amps.len() as f64 * period;
        let run = |tol| {
            let opts = RunOptions {
                tol,
                ..RunOptions::default()
            };
            simulate(&m, m.rest_state(), 0.0, t_end, &train, &opts, None, |_| {}).unwrap()
        };
        // Steps capped at 200 ps: with the default 1 ns cap a quiet tail is crossed in a
        // few steps anyway and is seldom skipped, so this cap is what exercises the skip.
        let capped = Tolerances {
            h_max: 200e-12,
            ..Tolerances::default()
        };
        let fast = run(capped);
        let slow = run(Tolerances {
            quiet: None,
            ..capped
        });
        // At 5 ns a spiking sample is still recovering when the next pulse comes; of the
        // others, those that reach rest with two steps to spare before it are crossed (9 of
        // the 22 silent samples at 5 ns).
        assert!(fast.stats.skipped >= 8, "{:?}", fast.stats);
        assert!(
            fast.stats.steps < slow.stats.steps,
            "{:?} vs {:?}",
            fast.stats,
            slow.stats
        );
        eprintln!("period {period:e}: {:?} vs {:?}", fast.stats, slow.stats);
        assert!(slow.spikes.len() > 15, "{}", slow.spikes.len());
        assert_eq!(fast.spikes.len(), slow.spikes.len());
        let (mut worst_t, mut worst_p) = (0.0f64, 0.0f64);
        for (f, s) in fast.spikes.iter().zip(&slow.spikes) {
            // The latency of a spike near threshold diverges (∝ −ln(a − a_th)), so a
            // state difference of 10⁻⁶ at the pulse moves it by picoseconds: the time
            // tolerance is 0.5 ps plus 5 % of the latency after the pulse's start.
            let slot = (s.time / period).floor() * period;
            let latency = s.time - slot;
            assert_eq!(slot, (f.time / period).floor() * period, "{f:?} vs {s:?}");
            assert!(
                (f.time - s.time).abs() < 0.5e-12 + 0.05 * latency,
                "{f:?} vs {s:?}"
            );
            assert!((f.peak / s.peak - 1.0).abs() < 1e-3, "{f:?} vs {s:?}");
            worst_t = worst_t.max((f.time - s.time).abs());
            worst_p = worst_p.max((f.peak / s.peak - 1.0).abs());
        }
        eprintln!("worst spike-time difference {worst_t:e} s, peak {worst_p:e}");
        let n1 = m.rest_state().n1;
        assert!(
            (fast.end.n1 - slow.end.n1).abs() < 1e-4 * n1,
            "{:?} {:?}",
            fast.end,
            slow.end
        );
        assert!(
            (fast.end.n2 - slow.end.n2).abs() < 1e-4 * 1.6e24,
            "{:?} {:?}",
            fast.end,
            slow.end
        );
    }
}

/// Threshold of a pulse `delay` after a spiking pulse, by bisection to 10⁻⁶.
fn threshold_after_spike(tol: Tolerances, delay: f64) -> f64 {
    let m = model();
    let opts = RunOptions {
        tol,
        ..RunOptions::default()
    };
    let fires = |a: f64| {
        let train =
            PulseTrain::multiplexed(PulseShape::Rectangular, 100e-12, delay, 0.0, &[3e4, a])
                .unwrap();
        let r = simulate(
            &m,
            m.rest_state(),
            0.0,
            delay + 3e-9,
            &train,
            &opts,
            None,
            |_| {},
        )
        .unwrap();
        r.spikes.iter().filter(|s| s.time > delay).count() > 0
    };
    let (mut lo, mut hi) = (5e3, 2e4);
    assert!(!fires(lo) && fires(hi));
    while hi - lo > 1e-6 * hi {
        let mid = 0.5 * (lo + hi);
        if fires(mid) { hi = mid } else { lo = mid }
    }
    0.5 * (lo + hi)
}

#[test]
fn threshold_right_after_a_spike_matches_the_reference() {
    for delay in [5e-9, 10e-9] {
        let f = threshold_after_spike(Tolerances::default(), delay);
        let s = threshold_after_spike(reference(), delay);
        assert!((f / s - 1.0).abs() < 2e-5, "{delay:e}: {f} vs {s}");
    }
}

fn noisy(seed: u64, tol: Tolerances) -> LaserArray {
    let noise = NoiseConfig {
        seed,
        langevin: 0.05,
        injection_rel_sigma: 2e-4,
        timing_jitter: 0.025e-12,
        bias_noise_rel: 0.1e-6 / 57e-3,
        detector_sigma: 50.0,
        detector_dt: 12.5e-12,
        ..NoiseConfig::default()
    };
    LaserArray::new(
        &DeviceParams::default(),
        ArrayConfig {
            channels: 1,
            period: 10e-9,
            tol,
            noise,
            ..ArrayConfig::default()
        },
    )
    .unwrap()
}

#[test]
fn seeded_noise_is_reproducible_and_fires_as_often_as_the_reference() {
    let fast = noisy(7, Tolerances::default());
    let again = noisy(7, Tolerances::default());
    assert_eq!(fast.channels()[0].k, again.channels()[0].k);
    // 400 slots at the reference's 50 % point, chained with 10 ns slots.
    let slow = noisy(7, reference());
    let k = slow.channels()[0].k;
    let u: Vec<f64> = vec![k / fast.channels()[0].k; 400];
    let a = fast.run_channel(0, &u, Record::None).unwrap();
    let b = again.run_channel(0, &u, Record::None).unwrap();
    assert_eq!(a.spikes, b.spikes);
    let ref_u = vec![1.0; 400];
    let r = slow.run_channel(0, &ref_u, Record::None).unwrap();
    let pf = a.spikes.iter().filter(|&&n| n > 0).count() as f64 / 400.0;
    let pr = r.spikes.iter().filter(|&&n| n > 0).count() as f64 / 400.0;
    // Both near ½ (the calibration's point), and within 4 binomial σ of each other.
    let sigma = (0.25f64 / 400.0 * 2.0).sqrt();
    assert!((pf - pr).abs() < 4.0 * sigma, "{pf} vs {pr}");
    assert!((pr - 0.5).abs() < 0.15, "{pr}");
}

#[test]
fn single_samples_from_rest_fire_exactly_as_the_reference() {
    // One sample per run from rest, as the closed loop and the calibration use it: the
    // last stretch settles analytically. Both arrays must call every input the same way,
    // down to 10⁻⁵ from the threshold.
    let build = |tol| {
        LaserArray::new(
            &DeviceParams::default(),
            ArrayConfig {
                channels: 1,
                period: 10e-9,
                tol,
                ..ArrayConfig::default()
            },
        )
        .unwrap()
    };
    let fast = build(Tolerances::default());
    let slow = build(reference());
    let (kf, ks) = (fast.channels()[0].k, slow.channels()[0].k);
    assert!((kf / ks - 1.0).abs() < 1e-4, "{kf} vs {ks}");
    // The fast array's threshold, in the slow array's units of u.
    let th = fast.channels()[0].threshold_photons / ks;
    for d in [
        -0.3, -1e-2, -1e-3, -1e-4, -1e-5, 1e-5, 1e-4, 1e-3, 1e-2, 0.5, 3.0,
    ] {
        let u = th * (1.0 + d);
        let f = fast.run_channel(0, &[u * ks / kf], Record::None).unwrap();
        let s = slow.run_channel(0, &[u], Record::None).unwrap();
        assert_eq!(f.spikes, s.spikes, "u = {u} (threshold × (1 {d:+e}))");
        if d.abs() >= 1e-3 {
            // Beyond the bisection's 10⁻⁴ resolution the side of the threshold is known.
            assert_eq!(f.spikes[0] > 0, d > 0.0, "u = {u}");
        }
    }
}
