//! Prints the scaling study as a Markdown table
//! (`cargo run --release -p navsim --example scaling -- [SECONDS_PER_POINT]`); the figure
//! comes from `cargo run --release -p lab --example env_scaling`.
fn main() {
    let seconds = match std::env::args().nth(1).map(|s| (s.parse::<f64>(), s)) {
        None => 0.5,
        Some((Ok(v), _)) if v.is_finite() && v > 0.0 && v <= 60.0 => v,
        Some((_, s)) => {
            eprintln!("SECONDS_PER_POINT must be a number in (0, 60] (got {s})");
            std::process::exit(2);
        }
    };
    let points = navsim::workload::scaling_study(seconds);
    print!("{}", navsim::workload::scaling_table(&points));
}
