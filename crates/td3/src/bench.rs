//! Speed figures for `photonav bench` (the criterion benches in `benches/update.rs` time the
//! same workload).

use crate::{ReplayBuffer, Td3, TrainConfig};
use rand::Rng;
use std::time::Instant;

/// A learner at the paper's sizes (Actor 24→128→128→2, T = 1; Critics 24→800, 802→600→1)
/// and a replay buffer of 100k random transitions, like the PyTorch baseline's.
pub fn setup(batch: usize, threads: usize) -> (Td3, ReplayBuffer) {
    let cfg = TrainConfig {
        batch_size: batch,
        threads,
        ..TrainConfig::default()
    };
    let agent = Td3::new(&cfg).expect("default config is valid");
    let mut rng = crate::component_rng(0, "bench");
    let mut replay = ReplayBuffer::new(100_000);
    for _ in 0..100_000 {
        let obs: [f32; 24] = std::array::from_fn(|_| rng.random_range(0.1..10.0));
        let next: [f32; 24] = std::array::from_fn(|_| rng.random_range(0.1..10.0));
        let a = [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)];
        replay.push(
            &obs,
            &a,
            rng.random_range(-1.0..1.0),
            &next,
            rng.random::<f32>() < 0.05,
        );
    }
    (agent, replay)
}

/// Full TD3 updates per second at `batch` (sampling included; averaged over the policy delay,
/// so half the updates train the Actor): 20 warm-up updates, then the median rate of 5 blocks
/// of 20. Uses 2 threads (twin Critics in parallel, large products split); note that this
/// sets the process-wide `nn::matmul::set_threads(2)`.
pub fn td3_updates_per_s(batch: usize) -> f64 {
    let (mut agent, replay) = setup(batch, 2);
    for _ in 0..20 {
        agent.update(&replay);
    }
    let mut rates: Vec<f64> = (0..5)
        .map(|_| {
            let t0 = Instant::now();
            for _ in 0..20 {
                agent.update(&replay);
            }
            20.0 / t0.elapsed().as_secs_f64()
        })
        .collect();
    rates.sort_by(f64::total_cmp);
    rates[rates.len() / 2]
}
