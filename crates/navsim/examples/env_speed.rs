//! Prints env steps/s of the standard workload (`cargo run --release -p navsim --example env_speed`).
fn main() {
    println!("{:.0} steps/s", navsim::workload::env_steps_per_s(3.0));
}
