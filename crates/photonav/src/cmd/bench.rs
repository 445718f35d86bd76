//! `photonav bench`: this machine's speed on the standard workloads.

use anyhow::Result;

/// Arguments of `photonav bench`.
#[derive(clap::Args)]
pub struct BenchArgs {
    /// Seconds spent on each timed workload.
    #[arg(long, default_value_t = 2.0)]
    pub seconds: f64,
    /// Print one JSON object and nothing else.
    #[arg(long)]
    pub json: bool,
}

/// Runs `photonav bench`.
pub fn run(args: &BenchArgs) -> Result<()> {
    if !(args.seconds.is_finite() && args.seconds > 0.0 && args.seconds <= 600.0) {
        anyhow::bail!("--seconds must lie in (0, 600] (got {})", args.seconds);
    }
    let env_steps = navsim::workload::env_steps_per_s(args.seconds);
    let report = serde_json::json!({
        "env_steps_per_s": env_steps.round(),
    });
    if args.json {
        println!("{report}");
    } else {
        println!(
            "env_steps_per_s  {:>12.0}  (default arena, 180 rays, 4 random boxes, 2 moving discs, one core)",
            env_steps
        );
    }
    Ok(())
}
