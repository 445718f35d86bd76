//! n-step returns: the last `n` rewards of an episode folded into one stored transition.
//!
//! Why: the paper's reward is sparse (±100 at the goal or a collision), and a one-step TD
//! target carries that news back one state per update. Storing
//! `R = r₀ + γ r₁ + … + γⁿ⁻¹ rₙ₋₁` with the state `n` steps later (bootstrapped with `γⁿ`)
//! carries it `n` states per update, at the price of a bias from the exploring actions
//! inside the window. With `n = 1` every transition is stored exactly as `ReplayBuffer::push`
//! would store it, at the same step.

use std::collections::VecDeque;

use snn::ACTION_DIM;

use crate::ReplayBuffer;

/// Largest `n_step` a config may ask for (a longer window is Monte Carlo in all but name).
pub const MAX_N_STEP: usize = 32;

#[derive(Clone, Debug)]
struct Pending {
    obs: Vec<f32>,
    action: [f32; ACTION_DIM],
    reward: f32,
}

/// Holds the current episode's last `n − 1` steps until their `n`-step return is known.
#[derive(Clone, Debug)]
pub struct NStep {
    n: usize,
    gamma: f32,
    pending: VecDeque<Pending>,
    /// Observation buffers of stored steps, reused so that a step allocates nothing.
    spare: Vec<Vec<f32>>,
}

impl NStep {
    /// A window of `n` steps (1 ≤ n ≤ [`MAX_N_STEP`]) with discount `gamma`.
    ///
    /// # Panics
    /// If `n` is out of range (the config's validation names the field first).
    pub fn new(n: usize, gamma: f32) -> Self {
        assert!((1..=MAX_N_STEP).contains(&n), "n_step must be in 1..=32");
        NStep {
            n,
            gamma,
            pending: VecDeque::with_capacity(n),
            spare: Vec::with_capacity(n),
        }
    }

    /// Records one environment step and stores in `replay` every transition whose return is
    /// now complete: the oldest one once `n` steps are pending, all of them when the episode
    /// ends (`done`). A `terminated` end cuts their bootstrap; a truncation (`done` without
    /// `terminated`) bootstraps each from `next_obs` with γ to the power of its own length.
    #[allow(clippy::too_many_arguments)]
    pub fn push(
        &mut self,
        replay: &mut ReplayBuffer,
        obs: &[f32],
        action: &[f32],
        reward: f32,
        next_obs: &[f32],
        terminated: bool,
        done: bool,
    ) {
        let mut p = Pending {
            obs: self.spare.pop().unwrap_or_default(),
            action: [0.0; ACTION_DIM],
            reward,
        };
        p.obs.clear();
        p.obs.extend_from_slice(obs);
        p.action.copy_from_slice(action);
        self.pending.push_back(p);
        if done {
            while !self.pending.is_empty() {
                self.emit(replay, next_obs, terminated);
            }
        } else if self.pending.len() == self.n {
            self.emit(replay, next_obs, false);
        }
    }

    /// Stores the oldest pending step with the discounted sum of all pending rewards and
    /// drops it. Summed from the newest back, so a window of one stores `r` itself.
    fn emit(&mut self, replay: &mut ReplayBuffer, next_obs: &[f32], terminated: bool) {
        let ret = (self.pending.iter().rev().map(|p| p.reward))
            .reduce(|later, r| r + self.gamma * later)
            .expect("emit with nothing pending");
        let horizon = self.pending.len() as u32;
        let first = self.pending.pop_front().expect("emit with nothing pending");
        replay.push_n(
            &first.obs,
            &first.action,
            ret,
            next_obs,
            terminated,
            horizon,
        );
        self.spare.push(first.obs);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Batch;
    use rand::SeedableRng;
    use snn::OBS_DIM;

    fn obs(v: f32) -> [f32; OBS_DIM] {
        [v; OBS_DIM]
    }

    /// Every stored transition, in storage order (sampling the whole small buffer is not
    /// ordered, so read it back by marking each with its first observation value).
    fn stored(replay: &ReplayBuffer) -> Vec<(f32, f32, f32, f32, u32)> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
        let mut b = Batch::default();
        replay.sample_into(4 * replay.len() * replay.len() + 64, &mut rng, &mut b);
        let mut rows: Vec<_> = (0..b.size)
            .map(|r| {
                (
                    b.obs[r * OBS_DIM],
                    b.reward[r],
                    b.next_obs[r * OBS_DIM],
                    b.terminated[r],
                    b.horizon[r],
                )
            })
            .collect();
        rows.sort_by(|a, b| a.0.total_cmp(&b.0));
        rows.dedup();
        rows
    }

    #[test]
    fn three_step_returns_by_hand() {
        // γ = 0.5, rewards 1, 2, 4, 8 then a collision (terminated) at the 5th step, -16.
        let mut replay = ReplayBuffer::new(16);
        let mut ns = NStep::new(3, 0.5);
        let r = [1.0, 2.0, 4.0, 8.0, -16.0];
        for (t, &rt) in r.iter().enumerate() {
            let last = t == r.len() - 1;
            let before = replay.len();
            ns.push(
                &mut replay,
                &obs(t as f32),
                &[0.0, 0.0],
                rt,
                &obs(t as f32 + 1.0),
                last,
                last,
            );
            // Nothing is stored for the first two steps; then one per step; at the end the rest.
            let want = match t {
                0 | 1 => 0,
                2 | 3 => 1,
                _ => 3,
            };
            assert_eq!(replay.len() - before, want, "step {t}");
        }
        let rows = stored(&replay);
        // (first obs, return, next obs, terminated, horizon), worked by hand:
        // s0: 1 + 0.5·2 + 0.25·4 = 3, next s3;  s1: 2 + 2 + 2 = 6, next s4;
        // s2: 4 + 4 − 4 = 4 to the end (terminated, 3 steps); s3: 8 − 8 = 0 (2 steps);
        // s4: −16 (1 step).
        assert_eq!(
            rows,
            vec![
                (0.0, 3.0, 3.0, 0.0, 3),
                (1.0, 6.0, 4.0, 0.0, 3),
                (2.0, 4.0, 5.0, 1.0, 3),
                (3.0, 0.0, 5.0, 1.0, 2),
                (4.0, -16.0, 5.0, 1.0, 1),
            ]
        );
    }

    #[test]
    fn truncation_bootstraps_the_tail() {
        let mut replay = ReplayBuffer::new(8);
        let mut ns = NStep::new(4, 0.5);
        ns.push(
            &mut replay,
            &obs(0.0),
            &[0.0, 0.0],
            2.0,
            &obs(1.0),
            false,
            false,
        );
        ns.push(
            &mut replay,
            &obs(1.0),
            &[0.0, 0.0],
            4.0,
            &obs(2.0),
            false,
            true,
        );
        let rows = stored(&replay);
        assert_eq!(rows, vec![(0.0, 4.0, 2.0, 0.0, 2), (1.0, 4.0, 2.0, 0.0, 1)]);
    }

    #[test]
    fn one_step_stores_what_push_stores() {
        let mut a = ReplayBuffer::new(8);
        let mut b = ReplayBuffer::new(8);
        let mut ns = NStep::new(1, 0.99);
        for t in 0..5 {
            let (o, no, r) = (obs(t as f32), obs(t as f32 + 0.5), 0.1 * t as f32 - 0.3);
            let end = t == 4;
            ns.push(&mut a, &o, &[0.5, -0.5], r, &no, end, end);
            b.push(&o, &[0.5, -0.5], r, &no, end);
            assert_eq!(a.len(), b.len());
        }
        assert_eq!(stored(&a), stored(&b));
    }
}
