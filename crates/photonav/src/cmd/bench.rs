//! `photonav bench`: this machine's speed on the standard workloads (logic in `lab::bench`).

use anyhow::Result;
use std::path::PathBuf;

/// Arguments of `photonav bench`.
#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct BenchArgs {
    /// Seconds spent on the env workload.
    #[arg(long, default_value_t = 2.0)]
    pub seconds: f64,
    /// Print one JSON object and nothing else.
    #[arg(long)]
    pub json: bool,
    /// Also run the Python baselines (venv in env var BENCHVENV) and print the ratios.
    #[arg(long)]
    pub compare: bool,
    /// Folder of the Python baselines (torch_td3_update.py, np_nav_env.py); the LSODA
    /// reference (scripts/baselines/lsoda_array.py) is built into the binary.
    #[arg(long, default_value = "../shared/baselines")]
    pub baselines: PathBuf,
    /// With --compare: rounds, each running every workload and at once its baseline; each
    /// ratio is the median over the rounds (this kind of machine drifts within minutes).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=20))]
    pub rounds: u32,
}

/// Runs `photonav bench`.
pub fn run(args: &BenchArgs) -> Result<()> {
    if !(args.seconds.is_finite() && args.seconds > 0.0 && args.seconds <= 600.0) {
        anyhow::bail!("--seconds must lie in (0, 600] (got {})", args.seconds);
    }
    // Check the baselines can run before spending minutes on our own workloads.
    let python = if args.compare {
        let python = lab::bench::venv_python(std::env::var("BENCHVENV").ok().as_deref())?;
        if !args.baselines.is_dir() {
            anyhow::bail!(
                "--baselines {}: no such folder (the Python baselines; default ../shared/baselines)",
                args.baselines.display()
            );
        }
        lab::bench::check_baselines(&args.baselines)?;
        Some(python)
    } else {
        None
    };
    let Some(python) = python else {
        let measured = lab::bench::measure(args.seconds)?;
        if args.json {
            println!("{}", lab::bench::to_json(&measured));
        } else {
            print!("{}", lab::bench::render_text(&measured));
        }
        return Ok(());
    };
    let mut rounds = Vec::new();
    for k in 1..=args.rounds {
        if !args.json {
            eprintln!(
                "round {k} of {}: each workload, then its baseline in {} ...",
                args.rounds,
                args.baselines.display()
            );
        }
        let round = lab::bench::compare_round(args.seconds, &python, &args.baselines)?;
        if !args.json {
            println!("round {k} of {}:", args.rounds);
            print!("{}", lab::bench::render_text(&round.0));
            println!();
        }
        rounds.push(round);
    }
    if args.json {
        println!("{}", lab::bench::compare_json(&rounds));
    } else {
        let each: Vec<_> = rounds.iter().map(|r| r.2.clone()).collect();
        println!("medians over {} rounds:", args.rounds);
        print!(
            "{}",
            lab::bench::render_ratios(&lab::bench::combine_rounds(&each))
        );
    }
    Ok(())
}
