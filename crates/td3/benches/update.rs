//! One full TD3 update (both Critics every update, Actor + Polyak every 2nd), amortised:
//! each iteration is 2 updates, so the time per update is half the reported figure.
//! Batch 64 and 256, gemm single-threaded vs 2 threads.
//!
//! Run: `cargo bench -p td3 --bench update`

use criterion::{Criterion, criterion_group, criterion_main};
use std::time::Duration;

fn td3_update(c: &mut Criterion) {
    let mut g = c.benchmark_group("td3_update_x2");
    g.sample_size(20)
        .measurement_time(Duration::from_secs(8))
        .warm_up_time(Duration::from_secs(2));
    for batch in [64, 256] {
        for threads in [1, 2] {
            let (mut agent, replay) = td3::bench::setup(batch, threads);
            g.bench_function(format!("b{batch}_threads{threads}"), |b| {
                b.iter(|| {
                    agent.update(&replay);
                    agent.update(&replay)
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, td3_update);
criterion_main!(benches);
