//! Runs TD3 updates in a loop for profiling: `cargo run --release -p td3 --example profile -- 256 1 200`
//! (batch, threads, updates). threads = 3 means: twin Critics on 2 threads, gemm on 1.

fn main() {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("numbers"))
        .collect();
    let (batch, threads, n) = (
        args.first().copied().unwrap_or(256),
        args.get(1).copied().unwrap_or(1),
        args.get(2).copied().unwrap_or(200),
    );
    let (mut agent, replay) = td3::bench::setup(batch, threads.min(2));
    if threads == 3 {
        nn::matmul::set_threads(1);
        agent.set_parallel(true);
    }
    let t0 = std::time::Instant::now();
    let mut tb = t0;
    for i in 0..n {
        let s = agent.update(&replay);
        if (i + 1) % 200 == 0 {
            println!(
                "  updates {}: {:.2} ms/update, critic loss {:.3e}, q {:.3e}",
                i + 1,
                tb.elapsed().as_secs_f64() * 5.0,
                s.critic_loss,
                s.q_mean
            );
            tb = std::time::Instant::now();
        }
    }
    let dt = t0.elapsed().as_secs_f64();
    println!(
        "batch {batch} threads {threads}: {:.2} ms/update, {:.1} updates/s",
        dt * 1e3 / n as f64,
        n as f64 / dt
    );
}
