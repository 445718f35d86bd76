//! Recording a task: run the Actor deterministically and keep, per control step, the
//! layer-2 input currents u[t][c] and the software's expected spikes.
//!
//! With T > 1 time steps per control step, every time step is one sample (T samples per
//! control step, time-major), and the expected spike is the LIF's: it carries membrane
//! between time steps, which a laser relaxing between 5 ns slots does not (see
//! [`snn::SpikingActor::act_with_layer2`]). The default model has T = 1, where the expected
//! spike is exactly `u > V_th`.

use crate::error::Result;
use navsim::Env;
use snn::SpikingActor;

/// A recorded task: what the laser array is fed and what it should answer.
#[derive(Debug, Clone, Default)]
pub struct Recording {
    /// Layer-2 input currents, `[sample][channel]`.
    pub inputs: Vec<Vec<f64>>,
    /// Software spikes, `[sample][channel]`.
    pub expected: Vec<Vec<bool>>,
    /// Raw observations, one per control step.
    pub observations: Vec<Vec<f32>>,
    /// Actions taken, one per control step.
    pub actions: Vec<[f32; 2]>,
    /// Start pose (x, y, yaw).
    pub start: (f64, f64, f64),
    /// Goal (x, y).
    pub goal: (f64, f64),
    /// Robot positions, start included.
    pub path: Vec<(f64, f64)>,
    /// Samples per control step (the Actor's T).
    pub steps_per_control: usize,
    /// The Actor's threshold V_th.
    pub v_th: f64,
    /// Whether the episode reached the goal.
    pub reached: bool,
    /// Whether it collided.
    pub collided: bool,
}

impl Recording {
    /// Number of samples (rows).
    pub fn samples(&self) -> usize {
        self.inputs.len()
    }

    /// Number of channels (layer-2 width).
    pub fn channels(&self) -> usize {
        self.inputs.first().map_or(0, Vec::len)
    }

    /// Fraction of the software's channel-samples that spike (0 for an empty recording).
    pub fn firing_rate(&self) -> f64 {
        let total = self.samples() * self.channels();
        if total == 0 {
            return 0.0;
        }
        let on = self.expected.iter().flatten().filter(|&&s| s).count();
        on as f64 / total as f64
    }

    /// Channels that spike at every sample: they carry no information about the input.
    pub fn always_on_channels(&self) -> usize {
        (0..self.channels())
            .filter(|&c| self.samples() > 0 && self.expected.iter().all(|row| row[c]))
            .count()
    }

    /// Channel `c`'s input sequence.
    pub fn channel_inputs(&self, c: usize) -> Vec<f64> {
        self.inputs.iter().map(|r| r[c]).collect()
    }
}

/// Runs the scenario's `[task]` episode with the Actor's deterministic action, at most
/// `max_steps` control steps (`None`: until the episode ends), recording every sample.
pub fn record_task(
    actor: &mut SpikingActor,
    env: &mut Env,
    max_steps: Option<usize>,
) -> Result<Recording> {
    navsim::episode::fit_observation(env, actor.config.history, actor.config.obs_dim())?;
    env.reset_task()?;
    let p = env.pose();
    let g = env.goal();
    let h2 = actor.config.h2;
    let (mut inputs, mut expected, mut observations, mut actions) =
        (vec![], vec![], vec![], vec![]);
    let mut path = vec![(p.x, p.y)];
    let (mut reached, mut collided) = (false, false);
    // The batch-1 path: the same numbers as `SpikingActor::act_with_taps`.
    let mut fast = actor.inference();
    let policy = |obs: &[f64]| -> Result<[f64; 2]> {
        let obs: Vec<f32> = obs.iter().map(|&v| v as f32).collect();
        let taps = fast.act_with_taps(&obs);
        for (u, s) in taps
            .layer2_current
            .chunks_exact(h2)
            .zip(taps.layer2_spikes.chunks_exact(h2))
        {
            inputs.push(u.iter().map(|&x| f64::from(x)).collect());
            expected.push(s.iter().map(|&x| x > 0.5).collect());
        }
        observations.push(obs);
        actions.push(taps.action);
        Ok([f64::from(taps.action[0]), f64::from(taps.action[1])])
    };
    navsim::episode::run_episode(env, max_steps, policy, |env, out| {
        let p = env.pose();
        path.push((p.x, p.y));
        reached |= out.reached;
        collided |= out.collided;
    })?;
    Ok(Recording {
        inputs,
        expected,
        observations,
        actions,
        start: (p.x, p.y, p.yaw),
        goal: (g.x, g.y),
        path,
        steps_per_control: actor.config.steps,
        v_th: f64::from(actor.config.v_th),
        reached,
        collided,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn recording(expected: Vec<Vec<bool>>) -> Recording {
        Recording {
            inputs: expected
                .iter()
                .map(|r| r.iter().map(|&s| if s { 2.0 } else { 0.0 }).collect())
                .collect(),
            expected,
            observations: vec![],
            actions: vec![],
            start: (0.0, 0.0, 0.0),
            goal: (1.0, 0.0),
            path: vec![],
            steps_per_control: 1,
            v_th: 1.0,
            reached: false,
            collided: false,
        }
    }

    /// 3 samples × 3 channels, 5 spikes: channel 0 always on, channel 1 twice, channel 2 never.
    #[test]
    fn firing_rate_and_always_on_channels_count_by_hand() {
        let r = recording(vec![
            vec![true, true, false],
            vec![true, false, false],
            vec![true, true, false],
        ]);
        assert_eq!(r.firing_rate(), 5.0 / 9.0);
        assert_eq!(r.always_on_channels(), 1);
        let empty = recording(vec![]);
        assert_eq!((empty.firing_rate(), empty.always_on_channels()), (0.0, 0));
    }
}
