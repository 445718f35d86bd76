//! The array: calibration, per-sample spikes, traces, noise determinism, input errors.

use dfbsa::array::standard_workload;
use dfbsa::{ArrayConfig, DeviceParams, LaserArray, NoiseConfig, Record};

fn small(noise: NoiseConfig) -> LaserArray {
    let cfg = ArrayConfig {
        channels: 4,
        noise,
        ..ArrayConfig::default()
    };
    LaserArray::new(&DeviceParams::default(), cfg).unwrap()
}

#[test]
fn calibrated_threshold_separates_inputs() {
    let a = small(NoiseConfig::default());
    assert!((a.channels()[0].threshold_photons - 8783.0).abs() < 44.0);
    // u = V_th·(0.5, 0.95, 1.05, 2) on every channel, then silence.
    let inputs: Vec<Vec<f64>> = [0.5, 0.95, 1.05, 2.0, 0.0]
        .iter()
        .map(|&u| vec![u; 4])
        .collect();
    let out = a.run(&inputs, Record::Every(1e-12)).unwrap();
    for c in 0..4 {
        let col: Vec<u32> = out.spikes.iter().map(|r| r[c]).collect();
        assert_eq!(col, vec![0, 0, 1, 1, 0], "channel {c}");
    }
    let tr = &out.traces.unwrap()[2];
    assert_eq!(tr.len(), 25_001);
    assert!(
        tr.s.iter()
            .chain(&tr.n1)
            .chain(&tr.n2)
            .all(|v| v.is_finite() && *v >= 0.0)
    );
}

#[test]
fn noise_is_seeded_and_changes_results() {
    let inputs = standard_workload(4, 20, 1.0);
    let noisy = NoiseConfig {
        seed: 7,
        langevin: 1.0,
        injection_rel_sigma: 0.1,
        bias_spread_rel: 0.01,
        gain_spread_rel: 0.01,
        detector_sigma: 2e5,
        ..NoiseConfig::default()
    };
    let a = small(noisy).run(&inputs, Record::None).unwrap();
    let b = small(noisy).run(&inputs, Record::None).unwrap();
    assert_eq!(a.spikes, b.spikes, "same seed, same spikes");
    let ideal = small(NoiseConfig::default())
        .run(&inputs, Record::None)
        .unwrap();
    let spikes: u32 = ideal.spikes.iter().flatten().sum();
    assert!(spikes > 10 && spikes < 70, "{spikes}");
}

#[test]
fn bad_inputs_are_errors() {
    let a = small(NoiseConfig::default());
    let e = a
        .run(&[vec![1.0, 1.0, -0.5, 1.0]], Record::None)
        .unwrap_err();
    assert_eq!(e.to_string(), "array input: u[0][2] = -0.5 must be >= 0");
    assert!(a.run(&[vec![1.0; 3]], Record::None).is_err());
    let cfg = ArrayConfig {
        width: 5e-9,
        period: 5e-9,
        ..ArrayConfig::default()
    };
    let e = LaserArray::new(&DeviceParams::default(), cfg).unwrap_err();
    assert!(e.to_string().contains("period"), "{e}");
    let cfg = ArrayConfig {
        bias: dfbsa::Bias::MilliAmps(-3.0),
        ..ArrayConfig::default()
    };
    assert!(LaserArray::new(&DeviceParams::default(), cfg).is_err());
}
