//! Evaluation of a policy on random episodes of a scenario: a trained Actor, the Actor
//! with its layer 2 on the laser array (in the loop), or the hand-written goal seeker.

use anyhow::{Context, Result};
use coinfer::NoiseSpec;
use coinfer::closed_loop::{LaserLayer, LoopStats};
use dfbsa::{ArrayConfig, DeviceParams};
use navsim::{Env, EvalSummary, NavError, Scenario};
use serde::Serialize;
use snn::SpikingActor;
use std::path::PathBuf;
use std::time::Instant;

/// Which episodes.
#[derive(Clone, Debug)]
pub struct EvalOptions {
    /// Actor model file (safetensors).
    pub model: PathBuf,
    /// Scenario file.
    pub scenario: PathBuf,
    /// Number of episodes (at least 1).
    pub episodes: usize,
    /// Seed of the episodes.
    pub seed: u64,
    /// Sensor and actuation settings imposed on the scenario (LiDAR noise and dropout,
    /// action delay): a robustness evaluation. Default: the scenario as written.
    pub perturb: navsim::WorldOverrides,
}

fn check(opts: &EvalOptions) -> Result<Scenario> {
    if opts.episodes == 0 {
        anyhow::bail!("--episodes must be at least 1");
    }
    limits::EPISODES
        .check(opts.episodes as u64)
        .map_err(|e| anyhow::anyhow!("--episodes: {e}"))?;
    opts.perturb.validate()?;
    let mut scenario = Scenario::from_file(&opts.scenario)?;
    opts.perturb.apply(&mut scenario);
    Ok(scenario)
}

fn load_actor(opts: &EvalOptions) -> Result<SpikingActor> {
    SpikingActor::load(&opts.model)
        .with_context(|| format!("loading model {}", opts.model.display()))
}

/// The Actor on `episodes` episodes: the scenario's `[task]` when it has one (episode `k`
/// with `[task].seed + k`, which varies only its random parts), random free starts and
/// goals otherwise; a clear error when the scenario's observation width is not the model's.
pub fn evaluate_model(opts: &EvalOptions) -> Result<EvalSummary> {
    let scenario = check(opts)?;
    let mut actor = load_actor(opts)?;
    if scenario.spec.task.is_some() {
        let mut policy = crate::suite::policy(Some(&actor), scenario.spec.lidar.sectors);
        return task_summary(&scenario, opts.episodes, &mut policy, Some(&actor.config));
    }
    Ok(td3::evaluate(
        &mut actor,
        &mut Env::new(scenario, opts.seed),
        opts.episodes,
    )?)
}

/// The hand-written "turn to goal, dodge" controller on the same episodes.
pub fn evaluate_goal_seeker(opts: &EvalOptions) -> Result<EvalSummary> {
    let scenario = check(opts)?;
    let sectors = scenario.spec.lidar.sectors;
    if scenario.spec.task.is_some() {
        let mut policy = crate::suite::policy(None, sectors);
        return task_summary(&scenario, opts.episodes, &mut policy, None);
    }
    let mut env = Env::new(scenario, opts.seed);
    Ok(navsim::episode::evaluate::<NavError>(
        &mut env,
        opts.episodes,
        |obs| Ok(navsim::baseline::goal_seeker(obs, sectors)),
    )?)
}

fn task_summary(
    scenario: &Scenario,
    episodes: usize,
    policy: &mut crate::suite::DynPolicy<'_>,
    actor: Option<&snn::ActorConfig>,
) -> Result<EvalSummary> {
    let eps = crate::suite::run_task_episodes(scenario, episodes, policy, actor)?;
    let results: Vec<_> = eps.iter().map(|e| e.as_episode_result()).collect();
    Ok(navsim::episode::summarise(&results))
}

/// The laser in the loop: noise and simulation mode.
#[derive(Clone, Debug)]
pub struct InLoopOptions {
    /// The episodes.
    pub eval: EvalOptions,
    /// Array non-idealities: `none`, `paper`, `lab` or a TOML file.
    pub noise: String,
    /// Simulate every laser at every step instead of the noiseless threshold shortcut.
    pub full_sim: bool,
}

/// Software layer 2 beside the laser's, on the same episodes.
#[derive(Clone, Debug, Serialize)]
pub struct InLoopReport {
    /// With software layer 2.
    pub software: EvalSummary,
    /// With the laser's layer 2.
    pub laser: EvalSummary,
    /// Counters of the laser run.
    pub stats: LoopStats,
    /// The noise preset's name.
    pub noise: String,
    /// Whether the noise is off (the shortcut comparison is meaningful then).
    pub noise_ideal: bool,
    /// `full-sim` or `noiseless-threshold-shortcut`.
    pub mode: &'static str,
    /// The same in words, for printing: "simulated laser array (every laser, full
    /// simulation)" or "threshold shortcut (noiseless)" — the shortcut simulates no laser.
    pub label: &'static str,
    /// Co-inference error accumulated in the loop: the fraction of layer-2
    /// channel-samples where the laser's spike differed from the software LIF's.
    pub loop_error_rate: f64,
    /// Wall time of the software run, s.
    pub software_wall_s: f64,
    /// Wall time of the laser run, s.
    pub laser_wall_s: f64,
}

/// Evaluates the Actor with software layer 2 and with the array's.
pub fn in_loop(opts: &InLoopOptions) -> Result<InLoopReport> {
    use coinfer::closed_loop::evaluate;
    let scenario = check(&opts.eval)?;
    let actor = load_actor(&opts.eval)?;
    let seed = opts.eval.seed;
    let spec = NoiseSpec::from_arg(&opts.noise)?.with_seed(seed);
    let config = ArrayConfig {
        channels: actor.config.h2,
        ..coinfer::array_config()
    };
    // Calibrated under the spec's own noise (as `photonav coinfer` does).
    let array = spec.build_array(&DeviceParams::default(), config)?;
    let full = opts.full_sim || !spec.is_none();
    let layer = if full {
        LaserLayer::Array {
            array: Box::new(array),
            seed,
        }
    } else {
        LaserLayer::threshold_of(&array)
    };
    let software = LaserLayer::Software {
        v_th: f64::from(actor.config.v_th),
    };
    let start = Instant::now();
    let (sw, _) = evaluate(
        &actor,
        &mut Env::new(scenario.clone(), seed),
        opts.eval.episodes,
        &software,
    )?;
    let software_wall_s = start.elapsed().as_secs_f64();
    let start = Instant::now();
    let (laser, stats) = evaluate(
        &actor,
        &mut Env::new(scenario, seed),
        opts.eval.episodes,
        &layer,
    )?;
    let loop_error_rate = if stats.channel_samples > 0 {
        stats.differs_from_software as f64 / stats.channel_samples as f64
    } else {
        0.0
    };
    Ok(InLoopReport {
        software: sw,
        laser,
        stats,
        noise: spec.name.clone(),
        noise_ideal: spec.is_none(),
        // The shortcut is the noiseless threshold rule, not a simulation: say so wherever
        // it is quoted.
        mode: if full {
            "full-sim"
        } else {
            "noiseless-threshold-shortcut"
        },
        label: if full {
            "simulated laser array (every laser, full simulation)"
        } else {
            "threshold shortcut (noiseless)"
        },
        loop_error_rate,
        software_wall_s,
        laser_wall_s: start.elapsed().as_secs_f64(),
    })
}
