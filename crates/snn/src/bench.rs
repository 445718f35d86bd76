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

/// Median wall time (µs) of one Actor inference on the batch-1 path
/// ([`crate::ActorInference::act`]): default Actor (24→128→128→2, T = 1), one observation,
/// single thread. Times 50 blocks of 200 calls after a warm-up.
pub fn actor_inference_us() -> f64 {
    let actor = default_actor();
    let mut fast = actor.inference();
    median_us(|obs| fast.act(obs))
}

/// The same timing for the general (batched) path, [`SpikingActor::act`]: what the batch-1
/// path is measured against.
pub fn actor_act_batched_us() -> f64 {
    let mut actor = default_actor();
    median_us(|obs| actor.act(obs))
}

fn default_actor() -> SpikingActor {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    SpikingActor::new(ActorConfig::default(), &mut rng)
}

fn median_us(mut act: impl FnMut(&[f32]) -> [f32; 2]) -> f64 {
    let obs = sample_observation();
    for _ in 0..2000 {
        black_box(act(black_box(&obs)));
    }
    let mut blocks: Vec<f64> = (0..50)
        .map(|_| {
            let t0 = Instant::now();
            for _ in 0..200 {
                black_box(act(black_box(&obs)));
            }
            t0.elapsed().as_secs_f64() * 1e6 / 200.0
        })
        .collect();
    blocks.sort_by(f64::total_cmp);
    blocks[blocks.len() / 2]
}
