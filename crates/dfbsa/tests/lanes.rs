//! Lasers on SIMD lanes (`dfbsa::lanes`) against the one-laser integrator, which is the
//! reference: the same steps, spikes and end states up to the rounding of `e^z − 1` (a few
//! ulp), and results that do not depend on how runs are grouped into lanes.

use dfbsa::array::standard_workload;
use dfbsa::lanes::{Job, LANES, simulate_lanes};
use dfbsa::sim::{RunOptions, simulate_piecewise};
use dfbsa::{
    ArrayConfig, Bias, DeviceParams, LaserArray, NoiseConfig, PulseShape, PulseTrain, Record,
    Yamada,
};

fn model(frac: f64) -> Yamada {
    Yamada::new(&DeviceParams::default(), Bias::ThresholdFraction(frac)).unwrap()
}

#[test]
fn runs_on_lanes_take_the_steps_of_the_one_laser_integrator() {
    let thr = dfbsa::Neuron::new(&DeviceParams::default(), Bias::default())
        .unwrap()
        .excitation_threshold(PulseShape::Rectangular, 100e-12)
        .unwrap();
    // 11 runs (more than one lane group, so one lane takes a second run): chained samples
    // around the threshold, some with a bias step between slots, one with no segment.
    let inputs = standard_workload(11, 30, 1.0);
    let trains: Vec<PulseTrain> = (0..11)
        .map(|c| {
            let amps: Vec<f64> = inputs.iter().map(|r| r[c] * thr).collect();
            PulseTrain::multiplexed(PulseShape::Rectangular, 100e-12, 5e-9, 0.0, &amps).unwrap()
        })
        .collect();
    let segments: Vec<Vec<(f64, Yamada)>> = (0..11)
        .map(|c| match c % 3 {
            0 => vec![(0.0, model(0.95))],
            1 => vec![
                (0.0, model(0.95)),
                (42.5e-9, model(0.96)),
                (97.5e-9, model(0.94)),
            ],
            _ if c == 8 => vec![],
            _ => vec![
                (0.0, model(0.95)),
                (0.0, model(0.97)),
                (150e-9, model(0.95)),
            ],
        })
        .collect();
    let t1 = 150e-9;
    let opts = RunOptions::default();
    let jobs = (0..11)
        .map(|c| Job {
            segments: &segments[c],
            y0: model(0.95).rest_state(),
            t1,
            drive: &trains[c],
            noise: None,
        })
        .collect();
    let mut seen = [0usize; 11];
    let lanes = simulate_lanes(jobs, &opts, |i, _| seen[i] += 1).unwrap();
    const { assert!(11 > LANES) };
    let mut spikes = 0;
    for c in 0..11 {
        let mut steps = 0;
        let one = simulate_piecewise(
            &segments[c],
            model(0.95).rest_state(),
            t1,
            &trains[c],
            &opts,
            None,
            |_| steps += 1,
        )
        .unwrap();
        let l = &lanes[c];
        assert_eq!(l.stats, one.stats, "run {c}");
        assert_eq!(seen[c], steps, "run {c}: steps observed");
        assert_eq!(l.spikes.len(), one.spikes.len(), "run {c}");
        for (a, b) in l.spikes.iter().zip(&one.spikes) {
            // Rounding differences of a few ulp, compounded over 30 slots.
            assert!((a.time - b.time).abs() <= 1e-16, "run {c}: {a:?} {b:?}");
            assert!((a.peak / b.peak - 1.0).abs() < 1e-9, "run {c}: {a:?} {b:?}");
        }
        for (a, b) in [
            (l.end.n1, one.end.n1),
            (l.end.n2, one.end.n2),
            (l.end.s, one.end.s),
        ] {
            assert!(
                (a - b).abs() <= 1e-9 * b.abs(),
                "run {c}: {:?} {:?}",
                l.end,
                one.end
            );
        }
        spikes += one.spikes.len();
    }
    // The run without segments integrates nothing and ends where it started.
    assert_eq!(lanes[8].end, model(0.95).rest_state());
    assert_eq!(lanes[8].stats.steps, 0);
    assert!(
        spikes > 40,
        "{spikes} spikes: the inputs must straddle the threshold"
    );
}

fn noisy_array(channels: usize) -> LaserArray {
    let noise = NoiseConfig {
        seed: 11,
        langevin: 0.05,
        injection_rel_sigma: 2e-4,
        timing_jitter: 0.025e-12,
        bias_noise_rel: 0.1e-6 / 57e-3,
        detector_sigma: 50.0,
        detector_dt: 12.5e-12,
        bias_spread_rel: 0.01,
        ..NoiseConfig::default()
    };
    LaserArray::new(
        &DeviceParams::default(),
        ArrayConfig {
            channels,
            period: 5e-9,
            noise,
            calibration: dfbsa::calibrate::Plan {
                trials: 48,
                ..Default::default()
            },
            ..ArrayConfig::default()
        },
    )
    .unwrap()
}

#[test]
fn the_array_on_lanes_fires_as_channel_by_channel_and_whatever_the_grouping() {
    // Noiseless: 128 channels × 40 chained samples, against each channel run alone.
    let array = LaserArray::new(&DeviceParams::default(), ArrayConfig::default()).unwrap();
    let inputs = standard_workload(128, 40, 1.0);
    let all = array.run(&inputs, Record::None).unwrap();
    let mut fired = 0;
    for c in (0..128).step_by(9) {
        let u: Vec<f64> = inputs.iter().map(|r| r[c]).collect();
        let one = array.run_channel(c, &u, Record::None).unwrap();
        let lanes: Vec<u32> = all.spikes.iter().map(|r| r[c]).collect();
        assert_eq!(lanes, one.spikes, "channel {c}");
        fired += one.spikes.iter().filter(|&&n| n > 0).count();
    }
    assert!(fired > 100, "{fired}");

    // Every noise source on, devices spread: 3 channels alone, and as the first 3 of 20
    // (other lane groups, other threads), and channel by channel.
    let inputs = standard_workload(20, 25, 1.0);
    let few = noisy_array(3);
    let many = noisy_array(20);
    let rows3: Vec<Vec<f64>> = inputs.iter().map(|r| r[..3].to_vec()).collect();
    let a = few.run(&rows3, Record::None).unwrap();
    let b = many.run(&inputs, Record::None).unwrap();
    for c in 0..3 {
        let u: Vec<f64> = inputs.iter().map(|r| r[c]).collect();
        let one = few.run_channel(c, &u, Record::None).unwrap();
        let col = |s: &Vec<Vec<u32>>| s.iter().map(|r| r[c]).collect::<Vec<u32>>();
        assert_eq!(col(&a.spikes), col(&b.spikes), "channel {c}: grouping");
        assert_eq!(col(&a.spikes), one.spikes, "channel {c}: against one laser");
    }
}

#[test]
fn lanes_record_no_traces() {
    let train =
        PulseTrain::multiplexed(PulseShape::Rectangular, 100e-12, 5e-9, 0.0, &[1e4]).unwrap();
    let segs = [(0.0, model(0.95))];
    let job = Job {
        segments: &segs,
        y0: model(0.95).rest_state(),
        t1: 5e-9,
        drive: &train,
        noise: None,
    };
    let opts = RunOptions {
        record: Record::Steps,
        ..RunOptions::default()
    };
    let e = simulate_lanes(vec![job], &opts, |_, _| {}).unwrap_err();
    assert!(e.to_string().contains("trace"), "{e}");
}

#[test]
fn many_runs_of_every_kind_refill_the_lanes_and_match_the_one_laser_integrator() {
    use dfbsa::noise::{Langevin, Stream, rng};
    use dfbsa::{QuietSkip, Tolerances};
    // 37 runs, more than four lane groups, so every lane takes several: rectangular
    // trains (the steps the kernel completes itself), Gaussian ones and Langevin noise (the
    // steps the driver completes), with the array's settling skip at the end.
    let n = 37;
    let thr = 8784.7;
    let inputs = standard_workload(n, 12, 1.0);
    let trains: Vec<PulseTrain> = (0..n)
        .map(|c| {
            let shape = if c % 5 == 3 {
                PulseShape::Gaussian
            } else {
                PulseShape::Rectangular
            };
            let amps: Vec<f64> = inputs.iter().map(|r| r[c] * thr).collect();
            PulseTrain::multiplexed(shape, 100e-12, 5e-9, 0.0, &amps).unwrap()
        })
        .collect();
    let segments = vec![(0.0, model(0.95))];
    let t1 = 60e-9;
    let opts = RunOptions {
        tol: Tolerances {
            quiet: Some(QuietSkip {
                settle_at_end: Some(0.5),
                ..QuietSkip::default()
            }),
            ..Tolerances::default()
        },
        ..RunOptions::default()
    };
    let noise =
        |c: usize| (c % 7 == 5).then(|| Langevin::new(0.05, rng(3, c as u64, Stream::Langevin)));
    let mut noises: Vec<Option<Langevin>> = (0..n).map(noise).collect();
    let jobs = noises
        .iter_mut()
        .enumerate()
        .map(|(c, lg)| Job {
            segments: &segments,
            y0: model(0.95).rest_state(),
            t1,
            drive: &trains[c],
            noise: lg.as_mut(),
        })
        .collect();
    let mut seen = vec![0usize; n];
    let lanes = simulate_lanes(jobs, &opts, |i, _| seen[i] += 1).unwrap();
    const { assert!(37 > 4 * LANES) };
    let mut spikes = 0;
    for c in 0..n {
        let mut steps = 0;
        let mut lg = noise(c);
        let one = simulate_piecewise(
            &segments,
            model(0.95).rest_state(),
            t1,
            &trains[c],
            &opts,
            lg.as_mut(),
            |_| steps += 1,
        )
        .unwrap();
        let l = &lanes[c];
        assert_eq!(l.stats, one.stats, "run {c}");
        assert_eq!(seen[c], steps, "run {c}: steps observed");
        assert_eq!(l.spikes.len(), one.spikes.len(), "run {c}");
        for (a, b) in l.spikes.iter().zip(&one.spikes) {
            assert!((a.time - b.time).abs() <= 1e-16, "run {c}: {a:?} {b:?}");
            assert!((a.peak / b.peak - 1.0).abs() < 1e-9, "run {c}: {a:?} {b:?}");
        }
        spikes += one.spikes.len();
    }
    assert!(spikes > 100, "{spikes} spikes");
}
