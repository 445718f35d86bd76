//! Evaluation: deterministic episodes of the Actor, summarised as rates and mean reward.

use navsim::{Env, NavError};
use serde::Serialize;
use snn::SpikingActor;

/// How a set of evaluation episodes went.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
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

/// Runs one episode from the environment's current state with the Actor's deterministic
/// action, calling `on_step` after every step.
pub fn run_episode(
    actor: &mut SpikingActor,
    env: &mut Env,
    mut on_step: impl FnMut(&Env, &navsim::StepOutcome),
) -> EpisodeResult {
    let mut obs32 = vec![0f32; env.obs_dim()];
    let mut reward = 0.0;
    loop {
        for (o, v) in obs32.iter_mut().zip(env.obs()) {
            *o = *v as f32;
        }
        let a = actor.act(&obs32);
        let out = env.step([f64::from(a[0]), f64::from(a[1])]);
        on_step(env, &out);
        reward += out.reward;
        if out.done() {
            return EpisodeResult {
                reward,
                reached: out.reached,
                collided: out.collided,
                steps: env.steps(),
            };
        }
    }
}

/// Runs `episodes` episodes, each from a fresh random reset of `env` (whose seed fixes
/// them), and summarises them.
pub fn evaluate(
    actor: &mut SpikingActor,
    env: &mut Env,
    episodes: usize,
) -> Result<EvalSummary, NavError> {
    let mut results = Vec::with_capacity(episodes);
    for _ in 0..episodes {
        env.reset()?;
        results.push(run_episode(actor, env, |_, _| {}));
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
