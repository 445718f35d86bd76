//! Measures the env scaling study and writes its figure and table:
//! `cargo run --release -p lab --example env_scaling -- DIR [SECONDS_PER_POINT]`.
//! Also prints the standard arena's steps/s (`navsim::workload::env_steps_per_s`), so that a
//! baseline run beside it compares with the same sitting.

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let dir = std::path::PathBuf::from(args.next().unwrap_or_else(|| "docs/results".into()));
    let seconds: f64 = match args.next() {
        Some(s) => s
            .parse()
            .map_err(|_| anyhow::anyhow!("SECONDS_PER_POINT must be a number (got {s})"))?,
        None => 0.5,
    };
    if !(seconds.is_finite() && seconds > 0.0 && seconds <= 60.0) {
        anyhow::bail!("SECONDS_PER_POINT must lie in (0, 60] (got {seconds})");
    }
    let machine = lab::figures::scaling::machine();
    println!("machine: {machine}");
    println!(
        "arena env_steps_per_s: {:.0}",
        navsim::workload::env_steps_per_s(3.0)
    );
    for p in lab::figures::scaling::write(&dir, seconds, &machine)? {
        println!("wrote {}", p.display());
    }
    println!(
        "arena env_steps_per_s: {:.0}",
        navsim::workload::env_steps_per_s(3.0)
    );
    Ok(())
}
