//! `photonav eval`: a trained Actor on random episodes of any scenario.

use anyhow::{Context, Result};
use navsim::{Env, Scenario};
use snn::SpikingActor;
use std::path::PathBuf;

/// Arguments of `photonav eval`.
#[derive(clap::Args)]
pub struct EvalArgs {
    /// Actor model file (safetensors).
    #[arg(long, default_value = "models/spiking-td3-default.safetensors")]
    pub model: PathBuf,
    /// Scenario file; each episode has a random free start and goal anywhere in it.
    #[arg(long, default_value = "scenarios/arena.toml")]
    pub scenario: PathBuf,
    /// Number of episodes.
    #[arg(long, default_value_t = 100)]
    pub episodes: usize,
    /// Seed of the episodes (starts, goals, random boxes, noise).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Print one JSON object and nothing else.
    #[arg(long)]
    pub json: bool,
    /// Layer 2 from the simulated DFB-SA array at every control step (software-only is
    /// run beside it on the same episodes).
    #[arg(long)]
    pub laser_in_the_loop: bool,
    /// Array non-idealities with --laser-in-the-loop: `none`, `lab` or a TOML file (any
    /// noise needs the full simulation, ~6 ms per step: use few --episodes).
    #[arg(long, default_value = "none", requires = "laser_in_the_loop")]
    pub noise: String,
    /// Simulate every laser at every step instead of the exact noiseless shortcut.
    #[arg(long, requires = "laser_in_the_loop")]
    pub full_sim: bool,
}

/// Runs `photonav eval`.
pub fn run(args: &EvalArgs) -> Result<()> {
    if args.episodes == 0 {
        anyhow::bail!("--episodes must be at least 1");
    }
    let mut actor = SpikingActor::load(&args.model)
        .with_context(|| format!("loading model {}", args.model.display()))?;
    let scenario = Scenario::from_file(&args.scenario)?;
    if args.laser_in_the_loop {
        return crate::cmd::coinfer::eval_in_loop(args, &actor, &scenario);
    }
    let mut env = Env::new(scenario, args.seed);
    let s = td3::evaluate(&mut actor, &mut env, args.episodes)?;
    if args.json {
        println!("{}", serde_json::to_string(&s)?);
    } else {
        println!(
            "{} episodes on {}: success {:.1}%, collision {:.1}%, timeout {:.1}%, average reward {:.2}",
            s.episodes,
            args.scenario.display(),
            100.0 * s.success_rate,
            100.0 * s.collision_rate,
            100.0 * s.timeout_rate,
            s.avg_reward
        );
    }
    Ok(())
}
