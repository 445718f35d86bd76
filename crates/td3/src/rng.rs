//! One RNG per component, derived from the run seed and the component's name.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// A ChaCha8 generator for `component` (e.g. `"replay"`, `"explore"`) of the run `seed`:
/// the seed picks the key, a hash of the name the stream, so components never share numbers
/// and adding one does not shift the others.
pub fn component_rng(seed: u64, component: &str) -> ChaCha8Rng {
    // FNV-1a: stable across platforms and Rust versions (std's hasher is not).
    let stream = component.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ b as u64).wrapping_mul(0x100_0000_01b3)
    });
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream);
    rng
}
