//! The spiking Actor on a batch of raw observations, row by row exactly as `photonav act`
//! runs it ([`snn::SpikingActor::act_with_taps`]), so the numbers are the CLI's.

use crate::error::{Error, invalid};
use snn::{ACTION_DIM, SpikingActor};

/// Actions and layer-2 taps of a batch.
#[derive(Clone, Debug, PartialEq)]
pub struct BatchTaps {
    /// Rows.
    pub batch: usize,
    /// Time steps T per control step.
    pub steps: usize,
    /// Layer-2 width (lasers).
    pub h2: usize,
    /// `[batch, 2]`.
    pub actions: Vec<f32>,
    /// Layer-2 input currents, `[batch, T, h2]`.
    pub currents: Vec<f32>,
    /// Layer-2 spikes, `[batch, T, h2]`.
    pub spikes: Vec<bool>,
}

/// Runs `obs` (`batch` rows of the Actor's raw observation width, 24 without history)
/// through the Actor. Non-finite values are
/// errors naming the row and column.
pub fn act_batch(actor: &mut SpikingActor, obs: &[f32], batch: usize) -> Result<BatchTaps, Error> {
    let d = actor.config.obs_dim();
    if obs.len() != batch * d {
        return Err(invalid(format!(
            "observations have {} values for {batch} rows, expected {batch} × {d}",
            obs.len()
        )));
    }
    if let Some(k) = obs.iter().position(|v| !v.is_finite()) {
        return Err(invalid(format!(
            "observation row {}, value {} is {}: observations must be finite",
            k / d,
            k % d,
            obs[k]
        )));
    }
    let (steps, h2) = (actor.config.steps, actor.config.h2);
    let mut out = BatchTaps {
        batch,
        steps,
        h2,
        actions: Vec::with_capacity(batch * ACTION_DIM),
        currents: Vec::with_capacity(batch * steps * h2),
        spikes: Vec::with_capacity(batch * steps * h2),
    };
    for row in obs.chunks_exact(d) {
        let taps = actor.act_with_taps(row);
        out.actions.extend_from_slice(&taps.action);
        out.currents.extend_from_slice(&taps.layer2_current);
        out.spikes
            .extend(taps.layer2_spikes.iter().map(|&s| s > 0.5));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use snn::ActorConfig;

    #[test]
    fn batch_rows_equal_single_calls() {
        let mut actor = SpikingActor::with_seed(
            ActorConfig {
                steps: 3,
                ..ActorConfig::default()
            },
            11,
        );
        let a = snn::bench::sample_observation();
        let mut b = a;
        b[0] = 0.4; // an obstacle close ahead-right
        b[21] = -1.0;
        let obs: Vec<f32> = a.iter().chain(&b).copied().collect();
        let out = act_batch(&mut actor, &obs, 2).unwrap();
        assert_eq!((out.actions.len(), out.currents.len()), (4, 2 * 3 * 128));
        for (i, row) in [a, b].iter().enumerate() {
            let t = actor.act_with_taps(row);
            assert_eq!(&out.actions[2 * i..2 * i + 2], &t.action);
            assert_eq!(&out.currents[384 * i..384 * (i + 1)], &t.layer2_current[..]);
            let s: Vec<bool> = t.layer2_spikes.iter().map(|&s| s == 1.0).collect();
            assert_eq!(&out.spikes[384 * i..384 * (i + 1)], &s[..]);
        }
    }

    #[test]
    fn bad_observations_are_errors() {
        let mut actor = SpikingActor::with_seed(ActorConfig::default(), 0);
        let e = act_batch(&mut actor, &[0.0; 23], 1)
            .unwrap_err()
            .to_string();
        assert!(e.contains("expected 1 × 24"), "{e}");
        let mut obs = [1.0f32; 48];
        obs[24 + 5] = f32::NAN;
        let e = act_batch(&mut actor, &obs, 2).unwrap_err().to_string();
        assert!(e.contains("row 1, value 5 is NaN"), "{e}");
    }
}
