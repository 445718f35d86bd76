//! A preallocated ring buffer of transitions with seeded uniform sampling.

use nn::tensorio::{self, Tensors};
use nn::{TensorFile, TensorIoError};
use rand::Rng;
use snn::{ACTION_DIM, OBS_DIM};
use std::collections::BTreeMap;
use std::path::Path;

/// A sampled mini-batch, row-major.
#[derive(Clone, Debug, Default)]
pub struct Batch {
    /// Rows in the batch.
    pub size: usize,
    /// `[size, obs_dim]` observations.
    pub obs: Vec<f32>,
    /// `[size, 2]` actions taken.
    pub action: Vec<f32>,
    /// `[size]` rewards.
    pub reward: Vec<f32>,
    /// `[size, obs_dim]` next observations.
    pub next_obs: Vec<f32>,
    /// `[size]` 1.0 where the episode *terminated* (goal, collision), else 0.0. A time-limit
    /// truncation is stored as 0.0 so the target still bootstraps from `next_obs`.
    pub terminated: Vec<f32>,
    /// `[size]` environment steps between `obs` and `next_obs` (1, or up to `n_step` for an
    /// n-step return): the target bootstraps with γ to this power.
    pub horizon: Vec<u32>,
}

/// Replay buffer of fixed capacity; once full, the oldest transition is overwritten.
#[derive(Clone, Debug)]
pub struct ReplayBuffer {
    capacity: usize,
    /// Values per observation (24, more with an observation history).
    obs_dim: usize,
    len: usize,
    next: usize,
    obs: Vec<f32>,
    action: Vec<f32>,
    reward: Vec<f32>,
    next_obs: Vec<f32>,
    terminated: Vec<f32>,
    horizon: Vec<u32>,
}

impl ReplayBuffer {
    /// An empty buffer holding at most `capacity` transitions of the paper's 24-value
    /// observations (memory allocated up front; the OS maps the pages as they are first
    /// written).
    pub fn new(capacity: usize) -> Self {
        Self::with_obs_dim(capacity, OBS_DIM)
    }

    /// [`ReplayBuffer::new`] for observations of `obs_dim` values.
    pub fn with_obs_dim(capacity: usize, obs_dim: usize) -> Self {
        assert!(capacity > 0, "replay capacity must be positive");
        ReplayBuffer {
            capacity,
            obs_dim,
            len: 0,
            next: 0,
            obs: vec![0.0; capacity * obs_dim],
            action: vec![0.0; capacity * ACTION_DIM],
            reward: vec![0.0; capacity],
            next_obs: vec![0.0; capacity * obs_dim],
            terminated: vec![0.0; capacity],
            horizon: vec![1; capacity],
        }
    }

    /// Stores one transition. Pass `terminated = true` only for a real end (goal, collision),
    /// never for a time-limit truncation.
    pub fn push(
        &mut self,
        obs: &[f32],
        action: &[f32],
        reward: f32,
        next_obs: &[f32],
        terminated: bool,
    ) {
        self.push_n(obs, action, reward, next_obs, terminated, 1);
    }

    /// Stores one transition spanning `horizon` environment steps (an n-step return in
    /// `reward`, `next_obs` the state `horizon` steps on; see [`crate::nstep::NStep`]).
    pub fn push_n(
        &mut self,
        obs: &[f32],
        action: &[f32],
        reward: f32,
        next_obs: &[f32],
        terminated: bool,
        horizon: u32,
    ) {
        let d = self.obs_dim;
        assert_eq!(obs.len(), d, "push: obs must have obs_dim values");
        assert_eq!(next_obs.len(), d, "push: next_obs must have obs_dim values");
        assert_eq!(action.len(), ACTION_DIM, "push: action must have 2 values");
        let i = self.next;
        self.obs[i * d..(i + 1) * d].copy_from_slice(obs);
        self.next_obs[i * d..(i + 1) * d].copy_from_slice(next_obs);
        self.action[i * ACTION_DIM..(i + 1) * ACTION_DIM].copy_from_slice(action);
        self.reward[i] = reward;
        self.terminated[i] = if terminated { 1.0 } else { 0.0 };
        self.horizon[i] = horizon;
        self.next = (i + 1) % self.capacity;
        self.len = (self.len + 1).min(self.capacity);
    }

    /// Transitions stored.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when nothing is stored.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Values per observation.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// Maximum transitions held.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Bytes [`ReplayBuffer::save`] writes for the transitions stored now (about; the
    /// header aside).
    pub fn saved_bytes(&self) -> usize {
        self.len * (2 * self.obs_dim + ACTION_DIM + 3) * 4
    }

    /// Saves the stored transitions to `path` crash-safely, as they lie in the ring (so
    /// that [`ReplayBuffer::load`] gives the same buffer to the bit), with `env_steps`, the
    /// training step they were saved at, in the metadata.
    pub fn save(&self, path: &Path, env_steps: u64) -> Result<(), TensorIoError> {
        let n = self.len;
        let d = self.obs_dim;
        let mut t = Tensors::new();
        let mut put = |name: &str, width: usize, v: &[f32]| {
            t.insert(name.into(), (vec![n, width], v[..n * width].to_vec()));
        };
        put("obs", d, &self.obs);
        put("action", ACTION_DIM, &self.action);
        put("reward", 1, &self.reward);
        put("next_obs", d, &self.next_obs);
        put("terminated", 1, &self.terminated);
        // u32 horizons as f32: exact up to 2^24, and `n_step` is far below.
        let horizon: Vec<f32> = self.horizon[..n].iter().map(|&h| h as f32).collect();
        put("horizon", 1, &horizon);
        let meta = BTreeMap::from([
            ("capacity".to_string(), self.capacity.to_string()),
            ("next".to_string(), self.next.to_string()),
            ("env_steps".to_string(), env_steps.to_string()),
        ]);
        tensorio::save(path, &t, &meta)
    }

    /// Replaces the contents with a file [`ReplayBuffer::save`] wrote, which must have this
    /// buffer's capacity and observation width; returns the `env_steps` it was saved at.
    /// On an error the buffer is left as it was.
    pub fn load(&mut self, file: &TensorFile) -> Result<u64, TensorIoError> {
        let capacity: usize = file.meta_parse("capacity")?;
        if capacity != self.capacity {
            return Err(file.bad_meta(
                "capacity",
                &format!("this run's buffer_size is {}", self.capacity),
            ));
        }
        let next: usize = file.meta_parse("next")?;
        let env_steps: u64 = file.meta_parse("env_steps")?;
        let n = file.shape("reward")?.first().copied().unwrap_or(0);
        if n > capacity || next >= capacity || (n < capacity && next != n) {
            return Err(file.bad_meta(
                "next",
                &format!("must be the length ({n}) below capacity, and below {capacity}"),
            ));
        }
        let d = self.obs_dim;
        let obs = file.tensor("obs", &[n, d])?;
        let action = file.tensor("action", &[n, ACTION_DIM])?;
        let reward = file.tensor("reward", &[n, 1])?;
        let next_obs = file.tensor("next_obs", &[n, d])?;
        let terminated = file.tensor("terminated", &[n, 1])?;
        let horizon = file.tensor("horizon", &[n, 1])?;
        if let Some(h) = horizon.iter().find(|h| !(h.fract() == 0.0 && **h >= 1.0)) {
            return Err(TensorIoError::Corrupt {
                path: file.path.clone(),
                reason: format!("tensor `horizon` holds {h}; must be whole steps >= 1"),
            });
        }
        self.obs[..n * d].copy_from_slice(obs);
        self.action[..n * ACTION_DIM].copy_from_slice(action);
        self.reward[..n].copy_from_slice(reward);
        self.next_obs[..n * d].copy_from_slice(next_obs);
        self.terminated[..n].copy_from_slice(terminated);
        for (dst, &h) in self.horizon.iter_mut().zip(horizon) {
            *dst = h as u32;
        }
        self.len = n;
        self.next = next;
        Ok(env_steps)
    }

    /// Fills `batch` with `size` transitions drawn uniformly (with replacement) using `rng`.
    ///
    /// # Panics
    /// If the buffer is empty.
    pub fn sample_into(&self, size: usize, rng: &mut impl Rng, batch: &mut Batch) {
        assert!(self.len > 0, "sample from an empty replay buffer");
        let d = self.obs_dim;
        batch.size = size;
        batch.obs.resize(size * d, 0.0);
        batch.next_obs.resize(size * d, 0.0);
        batch.action.resize(size * ACTION_DIM, 0.0);
        batch.reward.resize(size, 0.0);
        batch.terminated.resize(size, 0.0);
        batch.horizon.resize(size, 1);
        for r in 0..size {
            let i = rng.random_range(0..self.len);
            batch.obs[r * d..(r + 1) * d].copy_from_slice(&self.obs[i * d..(i + 1) * d]);
            batch.next_obs[r * d..(r + 1) * d].copy_from_slice(&self.next_obs[i * d..(i + 1) * d]);
            batch.action[r * ACTION_DIM..(r + 1) * ACTION_DIM]
                .copy_from_slice(&self.action[i * ACTION_DIM..(i + 1) * ACTION_DIM]);
            batch.reward[r] = self.reward[i];
            batch.terminated[r] = self.terminated[i];
            batch.horizon[r] = self.horizon[i];
        }
    }

    /// The reward stored at slot `i` (oldest-first order is not kept; for tests and tools).
    pub fn reward_at(&self, i: usize) -> f32 {
        self.reward[i]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn obs(v: f32) -> [f32; OBS_DIM] {
        [v; OBS_DIM]
    }

    /// Batches of `n` rows drawn with the same seed from `rb`.
    fn draw(rb: &ReplayBuffer, n: usize) -> Batch {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut b = Batch::default();
        rb.sample_into(n, &mut rng, &mut b);
        b
    }

    #[test]
    fn a_saved_buffer_loads_back_to_the_same_draws_and_a_mismatch_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        // Part-filled (next = len) and wrapped (7 pushes into 5: next = 2).
        for pushes in [3, 7] {
            let mut rb = ReplayBuffer::new(5);
            for k in 0..pushes {
                rb.push_n(
                    &obs(k as f32),
                    &[0.1, -0.2],
                    k as f32,
                    &obs(k as f32 + 0.5),
                    k % 3 == 0,
                    1 + k % 3,
                );
            }
            let path = dir.path().join(format!("replay-{pushes}.safetensors"));
            rb.save(&path, 1000 + pushes as u64).unwrap();
            let mut back = ReplayBuffer::new(5);
            let file = TensorFile::load(&path).unwrap();
            assert_eq!(back.load(&file).unwrap(), 1000 + pushes as u64);
            assert_eq!((back.len(), back.next), (rb.len(), rb.next));
            let (a, b) = (draw(&rb, 50), draw(&back, 50));
            assert_eq!(
                (
                    a.obs,
                    a.action,
                    a.reward,
                    a.next_obs,
                    a.terminated,
                    a.horizon
                ),
                (
                    b.obs,
                    b.action,
                    b.reward,
                    b.next_obs,
                    b.terminated,
                    b.horizon
                )
            );
            // Into a buffer of another size: an error naming the key, the buffer untouched.
            let mut other = ReplayBuffer::new(6);
            let e = other.load(&file).unwrap_err().to_string();
            assert!(
                e.contains("capacity") && e.contains("buffer_size is 6"),
                "{e}"
            );
            assert!(other.is_empty());
        }
    }

    #[test]
    fn wraps_around_overwriting_the_oldest() {
        let mut rb = ReplayBuffer::new(3);
        for k in 0..5 {
            rb.push(
                &obs(k as f32),
                &[0.0, 0.0],
                k as f32,
                &obs(k as f32 + 0.5),
                k == 4,
            );
        }
        assert_eq!(rb.len(), 3);
        // Slots: 0 ← 3, 1 ← 4, 2 ← 2.
        assert_eq!(
            [rb.reward_at(0), rb.reward_at(1), rb.reward_at(2)],
            [3.0, 4.0, 2.0]
        );
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
        let mut b = Batch::default();
        rb.sample_into(200, &mut rng, &mut b);
        let mut seen = [false; 5];
        for r in 0..200 {
            let k = b.reward[r] as usize;
            seen[k] = true;
            // Every field of a row comes from the same transition.
            assert_eq!(b.obs[r * OBS_DIM], k as f32);
            assert_eq!(b.next_obs[r * OBS_DIM + 23], k as f32 + 0.5);
            assert_eq!(b.terminated[r], if k == 4 { 1.0 } else { 0.0 });
        }
        assert_eq!(
            seen,
            [false, false, true, true, true],
            "overwritten transitions must be gone"
        );
    }

    #[test]
    fn same_seed_same_batch() {
        let mut rb = ReplayBuffer::new(100);
        for k in 0..100 {
            rb.push(&obs(k as f32), &[0.1, -0.1], k as f32, &obs(0.0), false);
        }
        let draw = |seed| {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let mut b = Batch::default();
            rb.sample_into(32, &mut rng, &mut b);
            b.reward
        };
        assert_eq!(draw(1), draw(1));
        assert_ne!(draw(1), draw(2));
    }
}
