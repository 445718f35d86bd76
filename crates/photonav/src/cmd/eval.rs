//! `photonav eval`: a trained Actor (or the goal seeker, or the laser in the loop) on a
//! scenario's `[task]` or its random episodes ([`lab::eval`]), or on a benchmark suite of
//! fixed tasks ([`lab::suite`]).

use anyhow::Result;
use lab::eval::{EvalOptions, InLoopOptions};
use lab::suite::{SuiteOptions, SuitePolicy};
use serde_json::json;
use std::path::PathBuf;

/// Arguments of `photonav eval`.
#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct EvalArgs {
    /// Actor model file (safetensors).
    #[arg(long, default_value = "models/spiking-td3-default.safetensors")]
    pub model: PathBuf,
    /// Scenario file: its `[task]` when it has one (episode k with `[task].seed + k`, which
    /// varies only random boxes), otherwise a random free start and goal per episode.
    #[arg(long, default_value = "scenarios/arena.toml", conflicts_with = "suite")]
    pub scenario: PathBuf,
    /// Benchmark suite: scenario files with `[task]`, folders of them, or glob patterns.
    /// Reports success, collision, timeout, time to goal, path length and the BARN score
    /// per file and in total.
    #[arg(long, num_args = 1.., value_name = "PATH", conflicts_with = "laser_in_the_loop")]
    pub suite: Vec<PathBuf>,
    /// Number of episodes (default 100; with --suite, per file, default 1).
    #[arg(long)]
    pub episodes: Option<usize>,
    /// Worker threads for --suite (files run in parallel).
    #[arg(long, default_value_t = 1)]
    pub jobs: usize,
    /// Seed of the episodes (starts, goals, random boxes, noise).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Print one JSON object and nothing else.
    #[arg(long)]
    pub json: bool,
    /// Layer 2 from the simulated DFB-SA array at every control step (software-only is
    /// run beside it on the same episodes). Without --full-sim or --noise this is the
    /// noiseless threshold shortcut (u ≥ each calibrated device's noiseless threshold),
    /// which equals software by construction: a consistency check, not a lab prediction.
    #[arg(long)]
    pub laser_in_the_loop: bool,
    /// Array non-idealities with --laser-in-the-loop: `none`, `paper`, `lab` or a TOML
    /// file (any noise needs the full simulation: 100 arena episodes under `paper` take
    /// about 165 CPU-seconds).
    #[arg(long, default_value = "none", requires = "laser_in_the_loop")]
    pub noise: String,
    /// Simulate every laser at every step instead of the noiseless threshold shortcut.
    #[arg(long, requires = "laser_in_the_loop")]
    pub full_sim: bool,
    /// Evaluate the hand-written "turn to goal, dodge" controller instead of a model (the
    /// yardstick a learned policy should beat).
    #[arg(long, conflicts_with = "laser_in_the_loop")]
    pub goal_seeker: bool,
    /// Robustness: LiDAR noise std (m) in place of the scenario's `lidar.noise_std`.
    #[arg(long, value_name = "M", value_parser = parse_noise)]
    pub lidar_noise: Option<f64>,
    /// Robustness: probability that a ray reads range_max (no echo), in place of the
    /// scenario's `lidar.dropout`.
    #[arg(long, value_name = "P", value_parser = parse_probability)]
    pub lidar_dropout: Option<f64>,
    /// Robustness: control periods between a command and its effect, in place of the
    /// scenario's `robot.action_delay`.
    #[arg(long, value_name = "K", value_parser = parse_delay)]
    pub action_delay: Option<usize>,
}

fn parse_noise(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("must be a finite number of metres ≥ 0 (got {s})")),
    }
}

fn parse_probability(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(p) if (0.0..1.0).contains(&p) => Ok(p),
        _ => Err(format!("must be a probability in [0, 1) (got {s})")),
    }
}

fn parse_delay(s: &str) -> Result<usize, String> {
    let k: usize = s
        .parse()
        .map_err(|_| format!("must be a whole number of control periods (got {s})"))?;
    limits::ACTION_DELAY
        .check(k as u64)
        .map_err(|e| e.to_string())?;
    Ok(k)
}

impl EvalArgs {
    /// The perturbations the flags ask for.
    fn perturb(&self) -> navsim::WorldOverrides {
        navsim::WorldOverrides {
            lidar_noise_std: self.lidar_noise,
            lidar_dropout: self.lidar_dropout,
            action_delay: self.action_delay,
        }
    }
}

/// Runs `photonav eval`.
pub fn run(args: &EvalArgs) -> Result<()> {
    if !args.suite.is_empty() {
        return suite(args);
    }
    let opts = EvalOptions {
        model: args.model.clone(),
        scenario: args.scenario.clone(),
        episodes: args.episodes.unwrap_or(100),
        seed: args.seed,
        perturb: args.perturb(),
    };
    if args.laser_in_the_loop {
        return in_loop(args, opts);
    }
    let s = if args.goal_seeker {
        lab::eval::evaluate_goal_seeker(&opts)?
    } else {
        lab::eval::evaluate_model(&opts)?
    };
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

/// `photonav eval --laser-in-the-loop`: the same episodes with software layer 2 and with
/// the array's (shortcut, full simulation, or noisy full simulation).
fn in_loop(args: &EvalArgs, eval: EvalOptions) -> Result<()> {
    let r = lab::eval::in_loop(&InLoopOptions {
        eval,
        noise: args.noise.clone(),
        full_sim: args.full_sim,
    })?;
    let (sw, laser, stats) = (&r.software, &r.laser, &r.stats);
    if args.json {
        println!(
            "{}",
            json!({
                "success_rate": laser.success_rate,
                "collision_rate": laser.collision_rate,
                "timeout_rate": laser.timeout_rate,
                "avg_reward": laser.avg_reward,
                "episodes": laser.episodes,
                "laser_in_the_loop": true,
                "noise": r.noise,
                "layer2": r.mode,
                "layer2_label": r.label,
                "loop_error_rate": r.loop_error_rate,
                "software": sw,
                "loop": stats,
                "wall_s": r.laser_wall_s,
            })
        );
        return Ok(());
    }
    println!(
        "{} episodes on {}, seed {}:\n  software layer 2:        success {:.1}%, collision {:.1}%, timeout {:.1}%, reward {:.2} ({:.1} s)",
        sw.episodes,
        args.scenario.display(),
        args.seed,
        100.0 * sw.success_rate,
        100.0 * sw.collision_rate,
        100.0 * sw.timeout_rate,
        sw.avg_reward,
        r.software_wall_s
    );
    println!(
        "  layer 2 = {}, noise {}: success {:.1}%, collision {:.1}%, timeout {:.1}%, reward {:.2} ({:.1} s)",
        r.label,
        r.noise,
        100.0 * laser.success_rate,
        100.0 * laser.collision_rate,
        100.0 * laser.timeout_rate,
        laser.avg_reward,
        r.laser_wall_s
    );
    println!(
        "  {} channel-samples; {} differ from the software LIF ({:.4}%, all within {:.4}% of V_th){}",
        stats.channel_samples,
        stats.differs_from_software,
        100.0 * r.loop_error_rate,
        100.0 * stats.max_differing_distance,
        if r.mode == "full-sim" && r.noise_ideal {
            format!(", {} from the shortcut", stats.differs_from_shortcut)
        } else {
            String::new()
        }
    );
    Ok(())
}

/// `photonav eval --suite`: one row per file and the total.
fn suite(args: &EvalArgs) -> Result<()> {
    let files = lab::suite::expand_paths(&args.suite)?;
    let policy = if args.goal_seeker {
        SuitePolicy::GoalSeeker
    } else {
        SuitePolicy::Model(args.model.clone())
    };
    let bar = super::counter(files.len() as u64, "tasks", args.json);
    let report = lab::suite::run_suite(
        &SuiteOptions {
            files,
            episodes: args.episodes.unwrap_or(1),
            policy,
            jobs: args.jobs,
            perturb: args.perturb(),
        },
        &|done, _| bar.set_position(done as u64),
    )?;
    bar.finish_and_clear();
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
        return Ok(());
    }
    print!("{}", report.table());
    Ok(())
}
