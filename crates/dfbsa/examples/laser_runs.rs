//! `photonav bench`'s `laser_channel_samples_per_s` workload run N times, one figure per line,
//! for A/B timing of two builds in turn (the file builds unchanged in older trees, e.g. at
//! issue 11's filing, 9113c4e):
//!
//! ```text
//! cargo run --release -p dfbsa --example laser_runs -- 5
//! ```

use dfbsa::array::standard_workload;
use dfbsa::{ArrayConfig, DeviceParams, LaserArray, Record};

fn main() {
    let runs: usize = std::env::args()
        .nth(1)
        .map_or(5, |s| s.parse().expect("RUNS: a whole number"));
    let array = LaserArray::new(&DeviceParams::default(), ArrayConfig::default()).expect("array");
    let inputs = standard_workload(128, 100, 1.0);
    for _ in 0..runs {
        let t = std::time::Instant::now();
        let out = array.run(&inputs, Record::None).expect("run");
        let secs = t.elapsed().as_secs_f64();
        std::hint::black_box(out);
        println!("{:.0}", (128 * 100) as f64 / secs);
    }
}
