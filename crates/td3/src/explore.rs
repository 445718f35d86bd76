//! Exploration: Gaussian action noise with a linearly decaying σ, and the forced
//! turn-in-place near obstacles.

use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use snn::ACTION_DIM;

/// σ falling linearly from `start` to `end` over `decay_steps` steps, then constant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoiseSchedule {
    /// σ at step 0.
    pub start: f32,
    /// σ from `decay_steps` on.
    pub end: f32,
    /// Length of the decay.
    pub decay_steps: u64,
}

impl NoiseSchedule {
    /// σ at environment step `step`.
    pub fn sigma(&self, step: u64) -> f32 {
        if step >= self.decay_steps {
            return self.end;
        }
        let f = step as f32 / self.decay_steps as f32;
        self.start + (self.end - self.start) * f
    }
}

/// `clip(action + N(0, σ²), −1, 1)` per component.
pub fn gaussian_noise(
    action: [f32; ACTION_DIM],
    sigma: f32,
    rng: &mut impl Rng,
) -> [f32; ACTION_DIM] {
    action.map(|a| {
        let n: f32 = StandardNormal.sample(rng);
        (a + sigma * n).clamp(-1.0, 1.0)
    })
}

/// The forced turn-in-place: when an obstacle in the front sectors is closer than
/// `distance`, with probability `probability` the robot turns on the spot (v = 0, i.e.
/// a₀ = −1; a₁ = ±1, direction drawn once) for a duration drawn uniformly from
/// `min_steps..=max_steps`, whatever the policy says. With `fade_steps` > 0 the probability
/// falls linearly to 0 at that environment step, so late training sees the policy's own
/// actions near obstacles.
#[derive(Clone, Debug)]
pub struct ForcedTurn {
    /// Trigger distance (m).
    pub distance: f32,
    /// Probability of starting a turn on a triggered step.
    pub probability: f32,
    /// Shortest turn (steps).
    pub min_steps: u32,
    /// Longest turn (steps, inclusive).
    pub max_steps: u32,
    /// Number of middle LiDAR sectors that count as "front".
    pub front_sectors: usize,
    /// Steps over which `probability` falls linearly to 0 (0 = constant).
    pub fade_steps: u64,
    remaining: u32,
    action: [f32; ACTION_DIM],
}

/// LiDAR sectors at the start of the observation (ray order, right −90° to left +90°).
pub const SECTORS: usize = 20;

impl ForcedTurn {
    /// A forced-turn helper, idle.
    pub fn new(
        distance: f32,
        probability: f32,
        min_steps: u32,
        max_steps: u32,
        front_sectors: usize,
        fade_steps: u64,
    ) -> Self {
        assert!(min_steps >= 1 && min_steps <= max_steps && (1..=SECTORS).contains(&front_sectors));
        ForcedTurn {
            distance,
            probability,
            min_steps,
            max_steps,
            front_sectors,
            fade_steps,
            remaining: 0,
            action: [0.0; 2],
        }
    }

    /// The sector indices that count as front: the `front_sectors` middle ones.
    pub fn front(&self) -> std::ops::Range<usize> {
        let start = (SECTORS - self.front_sectors) / 2;
        start..start + self.front_sectors
    }

    /// The probability of starting a turn on a triggered step at environment step `step`.
    pub fn probability_at(&self, step: u64) -> f32 {
        if self.fade_steps == 0 {
            return self.probability;
        }
        let left = 1.0 - step.min(self.fade_steps) as f64 / self.fade_steps as f64;
        self.probability * left as f32
    }

    /// Whether a turn is under way.
    pub fn active(&self) -> bool {
        self.remaining > 0
    }

    /// Called once per environment step `step` with the current observation (its first 20
    /// values are the sector distances in m): the turn action to take instead of the
    /// policy's, or `None` to follow the policy. Call [`ForcedTurn::reset`] at episode ends.
    pub fn next(
        &mut self,
        obs: &[f32],
        step: u64,
        rng: &mut impl Rng,
    ) -> Option<[f32; ACTION_DIM]> {
        if self.remaining == 0 {
            let nearest = obs[self.front()]
                .iter()
                .fold(f32::INFINITY, |m, &d| m.min(d));
            // The draw is taken even once faded out, so a fade leaves the other draws alone.
            if nearest >= self.distance || rng.random::<f32>() >= self.probability_at(step) {
                return None;
            }
            self.remaining = rng.random_range(self.min_steps..=self.max_steps);
            self.action = [-1.0, if rng.random::<bool>() { 1.0 } else { -1.0 }];
        }
        self.remaining -= 1;
        Some(self.action)
    }

    /// Cancels any turn under way (new episode).
    pub fn reset(&mut self) {
        self.remaining = 0;
    }
}

/// Exploration for the training loop: forced turn when it fires, else Gaussian noise on the
/// policy's action, with its own RNG (component `"explore"`).
#[derive(Clone, Debug)]
pub struct Explorer {
    /// σ over the run.
    pub schedule: NoiseSchedule,
    /// The forced turn-in-place.
    pub turn: ForcedTurn,
    rng: rand_chacha::ChaCha8Rng,
}

impl Explorer {
    /// The explorer `cfg` describes.
    pub fn new(cfg: &crate::TrainConfig) -> Self {
        Explorer {
            schedule: NoiseSchedule {
                start: cfg.expl_noise_start,
                end: cfg.expl_noise_end,
                decay_steps: cfg.expl_noise_decay_steps,
            },
            turn: ForcedTurn::new(
                cfg.forced_turn_distance,
                cfg.forced_turn_probability,
                cfg.forced_turn_min_steps,
                cfg.forced_turn_max_steps,
                cfg.forced_turn_front_sectors,
                cfg.forced_turn_fade_steps,
            ),
            rng: crate::component_rng(cfg.seed, "explore"),
        }
    }

    /// The action to take at environment step `step` given the policy's action and the
    /// current raw observation.
    pub fn action(
        &mut self,
        policy_action: [f32; ACTION_DIM],
        obs: &[f32],
        step: u64,
    ) -> [f32; ACTION_DIM] {
        match self.turn.next(obs, step, &mut self.rng) {
            Some(turn) => turn,
            None => gaussian_noise(policy_action, self.schedule.sigma(step), &mut self.rng),
        }
    }

    /// A uniform random action in [−1, 1]² (the warm-up before learning starts).
    pub fn random_action(&mut self) -> [f32; ACTION_DIM] {
        [
            self.rng.random_range(-1.0..=1.0),
            self.rng.random_range(-1.0..=1.0),
        ]
    }

    /// Call when an episode ends (cancels a turn under way).
    pub fn end_episode(&mut self) {
        self.turn.reset();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn sigma_decays_linearly_then_stays() {
        let s = NoiseSchedule {
            start: 1.0,
            end: 0.1,
            decay_steps: 100,
        };
        assert_eq!(s.sigma(0), 1.0);
        assert!((s.sigma(50) - 0.55).abs() < 1e-6);
        assert_eq!(s.sigma(100), 0.1);
        assert_eq!(s.sigma(10_000), 0.1);
    }

    #[test]
    fn noise_has_the_right_spread_and_stays_in_range() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
        let xs: Vec<f32> = (0..20_000)
            .map(|_| gaussian_noise([0.0, 0.0], 0.1, &mut rng)[0])
            .collect();
        let var = xs.iter().map(|x| x * x).sum::<f32>() / xs.len() as f32;
        assert!((var.sqrt() - 0.1).abs() < 0.005, "{}", var.sqrt());
        assert!((0..1000).all(|_| {
            gaussian_noise([0.9, -0.9], 1.0, &mut rng)
                .iter()
                .all(|a| a.abs() <= 1.0)
        }));
    }

    fn obs_with_front(d: f32) -> Vec<f32> {
        let mut o = vec![5.0; 24];
        o[10] = d; // a middle sector
        o
    }

    #[test]
    fn forced_turn_triggers_only_near_front_obstacles_and_lasts_8_to_14_steps() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let mut ft = ForcedTurn::new(0.6, 0.15, 8, 14, 4, 0);
        assert_eq!(ft.front(), 8..12);
        // Far obstacles, or near ones on the side (sector 0 = −90°): never.
        let mut side = vec![5.0; 24];
        side[0] = 0.2;
        assert!(
            (0..2000).all(|_| ft.next(&obs_with_front(0.7), 0, &mut rng).is_none()
                && ft.next(&side, 0, &mut rng).is_none())
        );
        // Near front obstacle: starts with probability 0.15, then runs its length regardless.
        let (mut starts, mut trials) = (0, 0);
        let mut lengths = Vec::new();
        while starts < 300 {
            trials += 1;
            if let Some(a) = ft.next(&obs_with_front(0.5), 0, &mut rng) {
                starts += 1;
                assert_eq!(a[0], -1.0, "v = 0");
                let mut len = 1;
                while ft.active() {
                    assert_eq!(ft.next(&obs_with_front(9.0), 0, &mut rng), Some(a));
                    len += 1;
                }
                lengths.push(len);
            }
        }
        let p = starts as f32 / trials as f32;
        assert!((p - 0.15).abs() < 0.03, "{p}");
        assert!(lengths.iter().all(|l| (8..=14).contains(l)));
        assert!(lengths.contains(&8) && lengths.contains(&14));
    }

    #[test]
    fn a_faded_forced_turn_falls_linearly_then_never_fires() {
        let ft = ForcedTurn::new(0.6, 0.2, 8, 14, 4, 1000);
        assert_eq!(ft.probability_at(0), 0.2);
        assert!((ft.probability_at(250) - 0.15).abs() < 1e-7);
        assert!((ft.probability_at(750) - 0.05).abs() < 1e-7);
        assert_eq!(ft.probability_at(1000), 0.0);
        assert_eq!(ft.probability_at(u64::MAX), 0.0);
        assert_eq!(
            ForcedTurn::new(0.6, 0.2, 8, 14, 4, 0).probability_at(10_000_000),
            0.2
        );
        // Past the fade a near front obstacle no longer starts a turn, and the trigger's
        // draw is still taken: the same RNG stream as an unfaded helper that says no.
        let mut faded = ForcedTurn::new(0.6, 0.2, 8, 14, 4, 1000);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        assert!((0..2000).all(|_| faded.next(&obs_with_front(0.3), 1000, &mut rng).is_none()));
        let mut fresh = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        (0..2000).for_each(|_| {
            fresh.random::<f32>();
        });
        assert_eq!(rng.random::<u64>(), fresh.random::<u64>());
    }
}
