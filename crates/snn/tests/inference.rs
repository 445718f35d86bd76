//! The batch-1 inference path (`ActorInference`) against the Actor's general path, bit for bit,
//! on random Actors and on the bundled model.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use snn::{ActorConfig, ActorTaps, InputEncoding, OBS_DIM, SpikingActor};

/// A plausible raw observation: sectors 0.2–10 m, goal 0–12 m, heading ±π, v, ω.
fn observation(rng: &mut impl Rng) -> [f32; OBS_DIM] {
    let mut o = [0.0; OBS_DIM];
    for v in &mut o[..20] {
        *v = rng.random_range(0.2..10.0);
    }
    o[20] = rng.random_range(0.0..12.0);
    o[21] = rng.random_range(-std::f32::consts::PI..std::f32::consts::PI);
    o[22] = rng.random_range(0.0..1.0);
    o[23] = rng.random_range(-1.0..1.0);
    o
}

fn bits(taps: &ActorTaps) -> (Vec<u32>, Vec<u32>, Vec<u32>) {
    let b = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    (
        b(&taps.action),
        b(&taps.layer2_current),
        b(&taps.layer2_spikes),
    )
}

/// Every entry point of the fast path equals the general one on `n` random observations.
/// Returns the mean layer-2 firing rate seen, so callers can check the test was not vacuous.
fn check_equal(actor: &mut SpikingActor, n: usize, seed: u64) -> f32 {
    let mut fast = actor.inference();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut fired, mut total) = (0.0, 0);
    let v_th = actor.config.v_th;
    for _ in 0..n {
        let obs = observation(&mut rng);
        let want = actor.act(&obs);
        let got = fast.act(&obs);
        assert_eq!(
            got.map(f32::to_bits),
            want.map(f32::to_bits),
            "act: {got:?} vs {want:?}"
        );
        let want = actor.act_with_taps(&obs);
        let got = fast.act_with_taps(&obs);
        assert_eq!(bits(&got), bits(&want), "act_with_taps");
        fired += want.layer2_spikes.iter().sum::<f32>();
        total += want.layer2_spikes.len();
        // The layer-2 replacement: a sharp threshold (no membrane carried between steps).
        let threshold =
            |u: &[f32]| -> Vec<f32> { u.iter().map(|&x| f32::from(u8::from(x > v_th))).collect() };
        let want = actor.act_with_layer2(&obs, threshold);
        let got = fast.act_with_layer2(&obs, threshold);
        assert_eq!(bits(&got), bits(&want), "act_with_layer2");
    }
    fired / total as f32
}

#[test]
fn batch1_path_equals_the_general_path_on_random_actors() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut seed = 0;
    for steps in [1, 2, 4] {
        for encoding in [InputEncoding::Direct, InputEncoding::SplitSigned] {
            for constrained in [true, false] {
                for (h1, h2, clip) in [(128, 128, None), (40, 70, Some(2.0)), (3, 17, None)] {
                    let cfg = ActorConfig {
                        h1,
                        h2,
                        steps,
                        encoding,
                        constrained,
                        lidar_clip: clip,
                        ..ActorConfig::default()
                    };
                    let mut actor = SpikingActor::new(cfg, &mut rng);
                    // Fire at about 30% so that spikes, not silence, are compared.
                    let obs: Vec<f32> = (0..64).flat_map(|_| observation(&mut rng)).collect();
                    actor.calibrate_firing(&obs, 64, 0.3);
                    seed += 1;
                    let rate = check_equal(&mut actor, 40, seed);
                    assert!(rate > 0.02 && rate < 0.98, "firing rate {rate}");
                }
            }
        }
    }
}

#[test]
fn batch1_path_equals_the_general_path_on_the_bundled_model() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../models/spiking-td3-default.safetensors");
    let mut actor = SpikingActor::load(&path).expect("bundled model loads");
    let rate = check_equal(&mut actor, 2000, 11);
    assert!(rate > 0.01 && rate < 0.99, "firing rate {rate}");
}

/// The batched forward (gemm, batch > 1) sums in another order, so it may differ from the
/// batch-1 numbers in the last bits; on the bundled model the actions agree closely.
#[test]
fn batch1_path_is_close_to_the_batched_forward_on_the_bundled_model() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../models/spiking-td3-default.safetensors");
    let mut actor = SpikingActor::load(&path).expect("bundled model loads");
    let mut fast = actor.inference();
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let n = 1000;
    let obs: Vec<f32> = (0..n).flat_map(|_| observation(&mut rng)).collect();
    let batched = actor.forward(&obs, n).to_vec();
    let mut worst = 0.0f32;
    for (o, want) in obs.chunks_exact(OBS_DIM).zip(batched.chunks_exact(2)) {
        let got = fast.act(o);
        for (g, w) in got.iter().zip(want) {
            worst = worst.max((g - w).abs());
        }
    }
    eprintln!("largest |batch-1 − batched| action difference: {worst:e}");
    assert!(worst < 1e-5, "{worst}");
}
