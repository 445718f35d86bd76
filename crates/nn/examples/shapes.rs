//! Times the three dense-layer products at the Critic's sizes:
//! `cargo run --release -p nn --example shapes -- [threads]`
use nn::matmul::*;
use std::time::Instant;

fn time(name: &str, mut f: impl FnMut()) {
    for _ in 0..5 {
        f();
    }
    let t0 = Instant::now();
    for _ in 0..50 {
        f();
    }
    println!("{name}: {:.1} µs", t0.elapsed().as_secs_f64() * 1e6 / 50.0);
}

fn main() {
    let threads: usize = std::env::args()
        .nth(1)
        .map(|a| a.parse().unwrap())
        .unwrap_or(1);
    set_threads(threads);
    for (b, o, i) in [(64, 600, 802), (256, 600, 802), (64, 800, 24)] {
        let x = vec![0.5f32; b * i];
        let w = vec![0.25f32; o * i];
        let dy = vec![0.1f32; b * o];
        let mut y = vec![0.0f32; b * o];
        let mut dx = vec![0.0f32; b * i];
        let mut dw = vec![0.0f32; o * i];
        println!("batch {b}, {i} -> {o}, threads {threads}");
        time("  forward  Y = X·Wᵀ ", || {
            matmul_abt(&mut y, &x, &w, b, o, i, false)
        });
        time("  input    dX = dY·W", || {
            matmul_ab(&mut dx, &dy, &w, b, i, o, false)
        });
        time("  weight   dW = dYᵀ·X", || {
            matmul_atb(&mut dw, &dy, &x, o, i, b, true)
        });
    }
}
