//! Where the standard workload's integrator steps go, and its spike counts per channel
//! (for checking that a change to the integrator leaves them alone):
//!
//! ```text
//! cargo run --release -p dfbsa --example laser_profile            # step statistics
//! cargo run --release -p dfbsa --example laser_profile counts     # spikes, one line per channel
//! ```

use dfbsa::array::standard_workload;
use dfbsa::sim::simulate;
use dfbsa::{ArrayConfig, DeviceParams, LaserArray, PulseTrain, Record};

fn main() {
    let config = ArrayConfig::default();
    let array = LaserArray::new(&DeviceParams::default(), config).expect("array");
    let inputs = standard_workload(config.channels, 100, 1.0);
    if std::env::args().nth(1).as_deref() == Some("counts") {
        let out = array.run(&inputs, Record::None).expect("run");
        for c in 0..config.channels {
            let col: Vec<String> = out.spikes.iter().map(|r| r[c].to_string()).collect();
            println!("{c}: {}", col.join(""));
        }
        return;
    }
    // The one-laser integrator on each channel's drive, with the array's options.
    let ch = &array.channels()[0];
    let model = ch.neuron.model();
    let opts = config.channel_options(Record::None);
    let t_end = inputs.len() as f64 * config.period;
    let (mut steps, mut rejected, mut skipped, mut spikes) = (0u64, 0u64, 0u64, 0usize);
    // Accepted steps by their start's offset into the slot, 100 ps bins.
    let mut hist = [0u64; 50];
    let mut h_max_steps = 0u64;
    for c in 0..config.channels {
        let amps: Vec<f64> = inputs.iter().map(|r| ch.k * r[c]).collect();
        let train = PulseTrain::multiplexed(config.shape, config.width, config.period, 0.0, &amps)
            .expect("train");
        let r = simulate(
            model,
            model.rest_state(),
            0.0,
            t_end,
            &train,
            &opts,
            None,
            |st| {
                if !st.skipped {
                    let off = st.t0 % config.period;
                    hist[((off / 100e-12) as usize).min(49)] += 1;
                    if st.t - st.t0 > 0.999 * config.tol.h_max {
                        h_max_steps += 1;
                    }
                }
            },
        )
        .expect("run");
        steps += r.stats.steps;
        rejected += r.stats.rejected;
        skipped += r.stats.skipped;
        spikes += r.spikes.len();
    }
    let per = (config.channels * inputs.len()) as f64;
    println!(
        "steps {steps} ({:.1}/sample), rejected {rejected} ({:.2}/sample), skipped {skipped} \
         ({:.2}/sample), at h_max {h_max_steps}, spikes {spikes}",
        steps as f64 / per,
        rejected as f64 / per,
        skipped as f64 / per
    );
    println!("steps per 100 ps bin of the slot, per sample:");
    for (i, n) in hist.iter().enumerate() {
        print!("{:.1} ", *n as f64 / per);
        if i % 10 == 9 {
            println!();
        }
    }
}
