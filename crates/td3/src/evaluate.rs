//! Evaluation: deterministic episodes of the Actor, summarised as rates and mean reward.
//! The episode loop itself is [`navsim::episode`]'s; this module only puts the Actor in it.

use navsim::{Env, NavError};
use snn::{ActorInference, SpikingActor};

pub use navsim::episode::{EpisodeResult, EvalSummary, summarise};

/// The Actor's deterministic action as a policy for [`navsim::episode`], on the batch-1
/// path (a snapshot of the weights; same numbers as `SpikingActor::act`). The observation
/// is converted to f32 in a reused buffer.
fn actor_policy(actor: &SpikingActor) -> impl FnMut(&[f64]) -> Result<[f64; 2], NavError> {
    let mut actor = ActorInference::new(actor);
    let mut obs32 = Vec::new();
    move |obs| {
        obs32.clear();
        obs32.extend(obs.iter().map(|&v| v as f32));
        let a = actor.act(&obs32);
        Ok([f64::from(a[0]), f64::from(a[1])])
    }
}

/// Runs one episode from the environment's current state with the Actor's deterministic
/// action, calling `on_step` after every step. The environment must already observe what
/// the Actor reads (`env.set_history(actor.config.history)` before its reset).
pub fn run_episode(
    actor: &mut SpikingActor,
    env: &mut Env,
    on_step: impl FnMut(&Env, &navsim::StepOutcome),
) -> EpisodeResult {
    navsim::episode::run_episode(env, None, actor_policy(actor), on_step)
        .expect("the Actor's policy does not fail")
}

/// Runs `episodes` episodes, each from a fresh random reset of `env` (whose seed fixes
/// them), and summarises them. The environment is set to the Actor's observation history;
/// the scenario's sectors must then give the Actor's observation width.
pub fn evaluate(
    actor: &mut SpikingActor,
    env: &mut Env,
    episodes: usize,
) -> Result<EvalSummary, NavError> {
    let c = &actor.config;
    navsim::episode::fit_observation(env, c.history, c.obs_dim())?;
    navsim::episode::evaluate(env, episodes, actor_policy(actor))
}
