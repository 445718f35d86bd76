//! Actor inference speed: one observation, T = 1, default sizes (24→128→128→2).
//!
//! Run: `cargo bench -p snn --bench actor`

use criterion::{Criterion, criterion_group, criterion_main};
use rand::SeedableRng;
use snn::{ActorConfig, SpikingActor};
use std::hint::black_box;

fn actor_inference(c: &mut Criterion) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    let mut actor = SpikingActor::new(ActorConfig::default(), &mut rng);
    let obs = snn::bench::sample_observation();
    c.bench_function("actor_inference_T1", |b| {
        b.iter(|| actor.act(black_box(&obs)))
    });
    let mut fast = actor.inference();
    c.bench_function("actor_inference_T1_batch1_path", |b| {
        b.iter(|| fast.act(black_box(&obs)))
    });
    let mut actor4 = SpikingActor::new(
        ActorConfig {
            steps: 4,
            ..ActorConfig::default()
        },
        &mut rng,
    );
    c.bench_function("actor_inference_T4", |b| {
        b.iter(|| actor4.act(black_box(&obs)))
    });
}

criterion_group!(benches, actor_inference);
criterion_main!(benches);
