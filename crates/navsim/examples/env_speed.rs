//! Prints env steps/s of the standard workload:
//! `cargo run --release -p navsim --example env_speed [STEPS]`. With STEPS it runs exactly
//! that many steps from seed 0 instead of about 3 s, for instruction counts
//! (`valgrind --tool=callgrind`) that do not depend on the machine's load.
use navsim::workload::{bench_env, env_steps_per_s, run_random_steps};
use rand::SeedableRng;

fn main() {
    match std::env::args().nth(1).map(|s| s.parse::<usize>()) {
        None => println!("{:.0} steps/s", env_steps_per_s(3.0)),
        Some(Ok(steps)) => {
            let mut env = bench_env(0);
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
            println!(
                "reward sum {:.6}",
                run_random_steps(&mut env, &mut rng, steps)
            );
        }
        Some(Err(e)) => {
            eprintln!("env_speed: STEPS must be a whole number: {e}");
            std::process::exit(2);
        }
    }
}
