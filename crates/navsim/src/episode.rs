//! One episode runner for every place a policy meets the environment: evaluation, the
//! co-inference recording, the laser-in-the-loop evaluation and `photonav eval` all drive
//! [`run_episode`] with their own policy closure, so they count rewards, steps and
//! outcomes the same way.
//!
//! ```
//! use navsim::episode::{evaluate, check_obs_width};
//! use navsim::{Env, Scenario};
//!
//! let text = "[world]\nwidth = 10.0\nheight = 10.0\n";
//! let mut env = Env::new(Scenario::from_toml(text, "<inline>", None)?, 0);
//! check_obs_width(&env, 24)?;
//! // Full speed ahead, no turning: the summary of three random episodes.
//! let s = evaluate::<navsim::NavError>(&mut env, 3, |_| Ok([1.0, 0.0]))?;
//! assert_eq!(s.episodes, 3);
//! assert!((s.success_rate + s.collision_rate + s.timeout_rate - 1.0).abs() < 1e-12);
//! # Ok::<(), navsim::NavError>(())
//! ```

use crate::{EXTRA_OBS, Env, NavError, StepOutcome};
use serde::{Deserialize, Serialize};

/// How a set of evaluation episodes went.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EvalSummary {
    /// Fraction of episodes that reached the goal.
    pub success_rate: f64,
    /// Fraction that collided.
    pub collision_rate: f64,
    /// Fraction that hit `max_steps`.
    pub timeout_rate: f64,
    /// Mean undiscounted episode return (the environment's reward, no shaping).
    pub avg_reward: f64,
    /// Episodes run.
    pub episodes: usize,
}

/// One finished episode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EpisodeResult {
    /// Sum of rewards.
    pub reward: f64,
    /// Reached the goal.
    pub reached: bool,
    /// Collided.
    pub collided: bool,
    /// Steps taken.
    pub steps: usize,
}

/// Runs one episode from the environment's current state: `policy` maps each observation
/// to an action `[a0, a1]` (or an error, which ends the episode), `on_step` sees every
/// step's outcome. Stops when the episode ends or after `max_steps` steps of this call.
pub fn run_episode<E>(
    env: &mut Env,
    max_steps: Option<usize>,
    mut policy: impl FnMut(&[f64]) -> Result<[f64; 2], E>,
    mut on_step: impl FnMut(&Env, &StepOutcome),
) -> Result<EpisodeResult, E> {
    let mut reward = 0.0;
    let mut taken = 0usize;
    loop {
        let action = policy(env.obs())?;
        let out = env.step(action);
        taken += 1;
        on_step(env, &out);
        reward += out.reward;
        if out.done() || max_steps.is_some_and(|m| taken >= m) {
            return Ok(EpisodeResult {
                reward,
                reached: out.reached,
                collided: out.collided,
                steps: env.steps(),
            });
        }
    }
}

/// Runs `episodes` episodes, each from a fresh random reset of `env` (whose seed fixes
/// them), and summarises them.
pub fn evaluate<E: From<NavError>>(
    env: &mut Env,
    episodes: usize,
    mut policy: impl FnMut(&[f64]) -> Result<[f64; 2], E>,
) -> Result<EvalSummary, E> {
    let mut results = Vec::with_capacity(episodes);
    for _ in 0..episodes {
        env.reset()?;
        results.push(run_episode(env, None, &mut policy, |_, _| {})?);
    }
    Ok(summarise(&results))
}

/// Rates and mean reward of finished episodes.
pub fn summarise(results: &[EpisodeResult]) -> EvalSummary {
    let n = results.len().max(1) as f64;
    let count = |f: fn(&EpisodeResult) -> bool| results.iter().filter(|r| f(r)).count() as f64 / n;
    EvalSummary {
        success_rate: count(|r| r.reached),
        collision_rate: count(|r| r.collided),
        timeout_rate: count(|r| !r.reached && !r.collided),
        avg_reward: results.iter().map(|r| r.reward).sum::<f64>() / n,
        episodes: results.len(),
    }
}

/// Checks that a policy taking `expected` observation values fits `env` (a model trained
/// with another LiDAR sector count would otherwise read past, or short of, its input).
pub fn check_obs_width(env: &Env, expected: usize) -> Result<(), NavError> {
    let got = env.obs_dim();
    if got == expected {
        return Ok(());
    }
    // Each earlier scan repeats the sectors, so the width counts them 1 + history times.
    let scans = 1 + env.history();
    Err(NavError::ObservationWidth {
        scenario: env.scenario().source.clone(),
        got,
        sectors: env.lidar().sectors,
        expected,
        expected_sectors: expected.saturating_sub(EXTRA_OBS) / scans,
    })
}

/// Sets `env` to carry `history` earlier scans ([`Env::set_history`]), then checks that
/// its observations have the `width` values a policy reads ([`check_obs_width`]). Call it
/// before the first reset of an environment a trained model will drive.
pub fn fit_observation(env: &mut Env, history: usize, width: usize) -> Result<(), NavError> {
    env.set_history(history)?;
    check_obs_width(env, width)
}

/// The dense progress bonus of a training step: `weight × (distance before − distance
/// after)`, in the learner's f32. The environment's own reward is [`crate::shaping_reward`]
/// plus the terminal rewards; this bonus is added on top by the learner.
pub fn progress_bonus(weight: f32, distance_before: f32, distance_after: f32) -> f32 {
    weight * (distance_before - distance_after)
}

/// The goal distance inside an observation of a LiDAR with `sectors` sectors (the first
/// value after them; an observation history follows the four extra values).
pub fn goal_distance(obs: &[f32], sectors: usize) -> f32 {
    obs[sectors]
}
