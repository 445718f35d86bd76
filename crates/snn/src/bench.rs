//! Speed figures for `photonav bench` (criterion benches in `benches/actor.rs` time the same).

use crate::actor::{ActorConfig, SpikingActor};
use crate::encoding::OBS_DIM;
use rand::SeedableRng;
use std::hint::black_box;
use std::time::Instant;

/// A plausible raw observation: 3 m everywhere, goal 4 m away, 0.3 rad to the left.
pub fn sample_observation() -> [f32; OBS_DIM] {
    let mut obs = [3.0; OBS_DIM];
    obs[20] = 4.0;
    obs[21] = 0.3;
    obs[22] = 0.5;
    obs[23] = -0.2;
    obs
}

/// Median wall time (µs) of one Actor inference: default Actor (24→128→128→2, T = 1), one
/// observation, single thread. Times 50 blocks of 200 calls after a warm-up.
pub fn actor_inference_us() -> f64 {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    let mut actor = SpikingActor::new(ActorConfig::default(), &mut rng);
    let obs = sample_observation();
    for _ in 0..2000 {
        black_box(actor.act(black_box(&obs)));
    }
    let mut blocks: Vec<f64> = (0..50)
        .map(|_| {
            let t0 = Instant::now();
            for _ in 0..200 {
                black_box(actor.act(black_box(&obs)));
            }
            t0.elapsed().as_secs_f64() * 1e6 / 200.0
        })
        .collect();
    blocks.sort_by(f64::total_cmp);
    blocks[blocks.len() / 2]
}
