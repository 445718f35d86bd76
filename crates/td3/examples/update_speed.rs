//! Prints the `photonav bench` figures of this crate and of `snn`.
//!
//! Run: `cargo run --release -p td3 --example update_speed`

fn main() {
    for batch in [64, 256] {
        println!(
            "td3_updates_per_s_b{batch}: {:.1}",
            td3::bench::td3_updates_per_s(batch)
        );
    }
    println!(
        "actor_inference_us: {:.3}",
        snn::bench::actor_inference_us()
    );
}
