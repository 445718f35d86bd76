//! Speed of the laser array: the standard workload (128 lasers × 100 samples of 5 ns,
//! 100 ps rectangular pulses, noiseless) and one channel-sample.
//!
//! Run: `cargo bench -p dfbsa --bench array`

use criterion::{Criterion, criterion_group, criterion_main};
use dfbsa::array::standard_workload;
use dfbsa::{ArrayConfig, DeviceParams, LaserArray, Record};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let array = LaserArray::new(&DeviceParams::default(), ArrayConfig::default()).unwrap();
    let inputs = standard_workload(128, 100, 1.0);
    let mut g = c.benchmark_group("laser_array");
    g.sample_size(10);
    g.bench_function("128x100_samples", |b| {
        b.iter(|| black_box(array.run(black_box(&inputs), Record::None).unwrap()))
    });
    let u: Vec<f64> = inputs.iter().map(|r| r[0]).collect();
    g.bench_function("one_channel_100_samples", |b| {
        b.iter(|| black_box(array.run_channel(0, black_box(&u), Record::None).unwrap()))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
