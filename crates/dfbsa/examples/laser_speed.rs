//! Speed of the array on its two kinds of workload, for before/after comparisons that
//! `photonav bench` does not cover (noise, one sample from rest):
//!
//! ```text
//! cargo run --release -p dfbsa --example laser_speed [clean|noisy] [PERIOD_S] [SAMPLES] [CHANNELS]
//! cargo run --release -p dfbsa --example laser_speed steps      # integrator steps per sample
//! ```
//!
//! `clean 5e-9 100 128` is `photonav bench`'s `laser_channel_samples_per_s` workload;
//! `noisy 10e-9 1 1024` is the closed loop's (one pulse from rest per channel and step)
//! under the `paper` preset's run-time sources (level 0.05, no device spread).
//! Calibration is timed apart from the run.

use dfbsa::array::standard_workload;
use dfbsa::noise::{Langevin, Stream, rng};
use dfbsa::sim::{RunOptions, simulate};
use dfbsa::{
    ArrayConfig, Bias, DeviceParams, LaserArray, NoiseConfig, PulseShape, PulseTrain, QuietSkip,
    Record, Tolerances, Yamada,
};

fn main() {
    let arg: Vec<String> = std::env::args().collect();
    if arg.get(1).map(String::as_str) == Some("steps") {
        steps();
        return;
    }
    let noisy = arg.get(1).is_some_and(|s| s == "noisy");
    let period = arg
        .get(2)
        .map_or(5e-9, |s| s.parse::<f64>().expect("PERIOD_S"));
    let samples: usize = arg.get(3).map_or(100, |s| s.parse().expect("SAMPLES"));
    let channels: usize = arg.get(4).map_or(128, |s| s.parse().expect("CHANNELS"));
    let noise = if noisy {
        NoiseConfig {
            seed: 3,
            langevin: 0.05,
            injection_rel_sigma: 0.0002,
            timing_jitter: 0.025e-12,
            bias_noise_rel: 0.1e-6 / 57e-3,
            detector_sigma: 50.0,
            detector_dt: 12.5e-12,
            ..Default::default()
        }
    } else {
        NoiseConfig::default()
    };
    let t = std::time::Instant::now();
    let config = ArrayConfig {
        channels,
        period,
        noise,
        ..Default::default()
    };
    let array = LaserArray::new(&DeviceParams::default(), config).expect("array");
    let cal = t.elapsed().as_secs_f64();
    let inputs = standard_workload(channels, samples, 1.0);
    let t = std::time::Instant::now();
    let out = array.run(&inputs, Record::None).expect("run");
    let secs = t.elapsed().as_secs_f64();
    let spikes: u32 = out.spikes.iter().flatten().sum();
    println!(
        "noisy={noisy} period={period:e}: calibration {cal:.2} s (k = {:.3}), run {secs:.3} s: \
         {:.0} channel-samples/s, {spikes} spikes",
        array.channels()[0].k,
        (channels * samples) as f64 / secs
    );
}

/// Integrator steps per 0.5 ns window for one pulse from rest, with and without noise.
fn steps() {
    let m = Yamada::new(&DeviceParams::default(), Bias::ThresholdFraction(0.95)).expect("model");
    for amp in [0.5, 0.99, 1.01, 1.5] {
        let train = PulseTrain::multiplexed(
            PulseShape::Rectangular,
            100e-12,
            10e-9,
            0.0,
            &[amp * 8784.7],
        )
        .expect("train");
        for (name, quiet, noise) in [
            ("reference", None, false),
            ("fast", Some(QuietSkip::default()), false),
            (
                "fast+settle, noisy",
                Some(QuietSkip {
                    settle_at_end: Some(0.5),
                    ..QuietSkip::default()
                }),
                true,
            ),
        ] {
            let opts = RunOptions {
                tol: Tolerances {
                    quiet,
                    ..Default::default()
                },
                ..Default::default()
            };
            let mut lg = noise.then(|| Langevin::new(0.05, rng(1, 0, Stream::Langevin)));
            let mut hist = [0u32; 20];
            let r = simulate(
                &m,
                m.rest_state(),
                0.0,
                10e-9,
                &train,
                &opts,
                lg.as_mut(),
                |st| {
                    hist[((st.t * 2e9) as usize).min(19)] += 1;
                },
            )
            .expect("run");
            println!(
                "u = {amp} V_th, {name}: {:?}, {} spikes; steps per 0.5 ns: {hist:?}",
                r.stats,
                r.spikes.len()
            );
        }
    }
}
