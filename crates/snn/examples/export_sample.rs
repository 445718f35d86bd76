//! Writes a seeded sample Actor model file, for checking other loaders against ours:
//! `cargo run -p snn --example export_sample -- OUT.safetensors [T] [direct|split-signed]
//! [LIDAR_CLIP_M]`

use snn::{ActorConfig, InputEncoding, SpikingActor};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = args
        .first()
        .expect("usage: export_sample OUT.safetensors [T] [encoding]");
    let steps = args
        .get(1)
        .map_or(1, |t| t.parse().expect("T must be a whole number"));
    let encoding = args.get(2).map_or(InputEncoding::Direct, |e| {
        InputEncoding::from_name(e).expect("direct or split-signed")
    });
    let lidar_clip: Option<f32> = args
        .get(3)
        .map(|c| c.parse().expect("LIDAR_CLIP_M must be a number of metres"));
    let mut actor = SpikingActor::with_seed(
        ActorConfig {
            steps,
            encoding,
            lidar_clip,
            input_scale: lidar_clip.map_or_else(
                snn::encoding::default_input_scale,
                snn::encoding::clipped_input_scale,
            ),
            ..ActorConfig::default()
        },
        7,
    );
    // Fire about a third of the neurons on typical observations, so spikes are informative.
    let obs: Vec<f32> = (0..64)
        .flat_map(|k| snn::bench::sample_observation().map(|v| v * (0.5 + k as f32 / 64.0)))
        .collect();
    let rates = actor.calibrate_firing(&obs, 64, 0.3);
    actor
        .save(std::path::Path::new(path))
        .expect("write the model file");
    eprintln!(
        "wrote {path} (T = {steps}, {}, firing rates {rates:?})",
        encoding.name()
    );
}
