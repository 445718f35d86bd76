//! The episode: reset, step, reward and termination on top of a [`World`] and a [`Lidar`].
//!
//! One step: apply the action, integrate the pose exactly over `dt`, move the dynamic
//! obstacles, cast the LiDAR, then reward and termination — the goal (distance below
//! `goal_tolerance`) wins over a collision (a reading below `collision_distance`, or the
//! robot disc overlapping an obstacle). Reaching `max_steps` truncates without terminating.

use crate::error::NavError;
use crate::geometry::{Vec2, wrap_angle};
use crate::lidar::Lidar;
use crate::robot::{Pose, action_to_velocity, integrate_turning};
use crate::scenario::Scenario;
use crate::world::{BroadPhase, World};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::VecDeque;

/// Values in an observation besides the sectors: goal distance, heading error, v, ω.
pub const EXTRA_OBS: usize = 4;

/// What one step produced (the observation itself is [`Env::obs`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepOutcome {
    /// Reward of this step.
    pub reward: f64,
    /// The episode ended in a terminal state (goal or collision): do not bootstrap.
    pub terminated: bool,
    /// The episode hit `max_steps` without terminating: bootstrap from the last state.
    pub truncated: bool,
    /// The goal was reached.
    pub reached: bool,
    /// The robot collided.
    pub collided: bool,
}

impl StepOutcome {
    /// Whether the episode is over for either reason.
    pub fn done(&self) -> bool {
        self.terminated || self.truncated
    }
}

/// The reward of a non-terminal step: `v/2 − |ω|/2 − r3(min_reading)/2` with
/// `r3(x) = 1 − x` below 1 m, else 0.
pub fn shaping_reward(v: f64, w: f64, min_reading: f64) -> f64 {
    let r3 = if min_reading < 1.0 {
        1.0 - min_reading
    } else {
        0.0
    };
    v / 2.0 - w.abs() / 2.0 - r3 / 2.0
}

/// Reward on reaching the goal.
pub const GOAL_REWARD: f64 = 100.0;
/// Reward on collision.
pub const COLLISION_REWARD: f64 = -100.0;

/// A navigation environment: one robot, one goal, one scenario.
#[derive(Clone, Debug)]
pub struct Env {
    scenario: Scenario,
    world: World,
    lidar: Lidar,
    rng: ChaCha8Rng,
    pose: Pose,
    /// `pose.yaw.sin_cos()`, carried from step to step.
    trig: (f64, f64),
    goal: Vec2,
    v: f64,
    w: f64,
    steps: usize,
    goal_radius: Option<f64>,
    readings: Vec<f64>,
    obs: Vec<f64>,
    /// Earlier scans whose sectors follow the present observation ([`Env::set_history`]).
    history: usize,
    /// Commanded velocities not yet applied (`robot.action_delay` of them), oldest first.
    pending: VecDeque<(f64, f64)>,
}

impl Env {
    /// An environment on `scenario` whose resets and noise all come from `seed`.
    /// Call [`Env::reset`] or [`Env::reset_to`] before stepping.
    pub fn new(scenario: Scenario, seed: u64) -> Self {
        let world = World::new(&scenario);
        let lidar = Lidar::new(&scenario.spec.lidar);
        let rays = lidar.rays;
        let obs_len = lidar.sectors + EXTRA_OBS;
        Env {
            scenario,
            world,
            lidar,
            rng: ChaCha8Rng::seed_from_u64(seed),
            pose: Pose::default(),
            trig: (0.0, 1.0),
            goal: Vec2::default(),
            v: 0.0,
            w: 0.0,
            steps: 0,
            goal_radius: None,
            readings: vec![0.0; rays],
            obs: vec![0.0; obs_len],
            history: 0,
            pending: VecDeque::new(),
        }
    }

    /// Appends the sector minima of the `scans` earlier scans to every observation, the
    /// latest first: a reactive policy then sees how the scene moved (0, the default, is
    /// the paper's observation). At a reset every earlier scan is the first one, as if the
    /// robot had stood there. Takes effect from the next reset.
    ///
    /// # Errors
    /// [`NavError::Invalid`] (key `obs_history`) past [`limits::OBS_HISTORY`].
    pub fn set_history(&mut self, scans: usize) -> Result<(), NavError> {
        limits::OBS_HISTORY
            .check(scans as u64)
            .map_err(|e| NavError::invalid(&self.scenario.source, "obs_history", e.to_string()))?;
        self.history = scans;
        let s = self.lidar.sectors;
        self.obs.resize(s + EXTRA_OBS + scans * s, 0.0);
        Ok(())
    }

    /// Earlier scans carried in each observation (see [`Env::set_history`]).
    pub fn history(&self) -> usize {
        self.history
    }

    /// Length of an observation: `sectors + 4`, plus `sectors` per earlier scan.
    pub fn obs_dim(&self) -> usize {
        self.obs.len()
    }

    /// The current observation: sector minima (m), goal distance (m), heading error to the
    /// goal (rad, in `[-π, π]`), the previous `v` (m/s) and `ω` (rad/s); then, with a
    /// history, the sector minima of the earlier scans, latest first.
    pub fn obs(&self) -> &[f64] {
        &self.obs
    }

    /// The raw ray readings of the last scan (m).
    pub fn readings(&self) -> &[f64] {
        &self.readings
    }

    /// Restricts sampled goals to within `radius` m of the start (a curriculum); `None`
    /// samples anywhere free in the arena.
    pub fn set_goal_radius(&mut self, radius: Option<f64>) {
        self.goal_radius = radius;
    }

    /// The current goal radius of the curriculum.
    pub fn goal_radius(&self) -> Option<f64> {
        self.goal_radius
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The world as it stands now.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// Chooses how ray casts and clearances find their shapes (same numbers either way).
    pub fn set_broad_phase(&mut self, broad_phase: BroadPhase) {
        self.world.set_broad_phase(broad_phase);
    }

    /// The LiDAR.
    pub fn lidar(&self) -> &Lidar {
        &self.lidar
    }

    /// The robot pose.
    pub fn pose(&self) -> Pose {
        self.pose
    }

    /// The goal.
    pub fn goal(&self) -> Vec2 {
        self.goal
    }

    /// Steps taken in this episode.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// Starts an episode at a random free pose with a random free goal (within the goal
    /// radius, if set), and re-places the random boxes clear of both.
    pub fn reset(&mut self) -> Result<&[f64], NavError> {
        self.world.clear_random_boxes();
        self.world.set_time(0.0);
        let ep = self.scenario.spec.episode.clone();
        let start = self.sample_free("start", ep.start_clearance, None)?;
        let yaw = self
            .rng
            .random_range(-std::f64::consts::PI..std::f64::consts::PI);
        let goal = self.sample_free("goal", ep.goal_clearance, Some(start))?;
        self.begin(Pose::new(start.x, start.y, yaw), goal, true)
    }

    /// Starts an episode at a given pose and goal. Random boxes are placed (clear of both)
    /// only when `random_boxes` is true; the scenario's own obstacles are always there.
    pub fn reset_to(
        &mut self,
        start: Pose,
        goal: Vec2,
        random_boxes: bool,
    ) -> Result<&[f64], NavError> {
        let bad = |what: &str, e: String| {
            NavError::placement(what, format!("{e} (scenario {})", self.scenario.source))
        };
        self.scenario
            .check_point("start", start.position())
            .map_err(|e| bad("start", e))?;
        self.scenario
            .check_point("goal", goal)
            .map_err(|e| bad("goal", e))?;
        if !start.yaw.is_finite() {
            return Err(NavError::placement("start", "yaw must be finite"));
        }
        self.world.clear_random_boxes();
        self.world.set_time(0.0);
        self.begin(start, goal, random_boxes)
    }

    /// Starts the scenario's `[task]` episode (its own seed places the random boxes).
    pub fn reset_task(&mut self) -> Result<&[f64], NavError> {
        let task = self.scenario.spec.task.clone().ok_or_else(|| {
            NavError::placement(
                "task",
                format!("scenario {} has no [task] section", self.scenario.source),
            )
        })?;
        self.rng = ChaCha8Rng::seed_from_u64(task.seed);
        let start = Pose::new(task.start[0], task.start[1], task.start[2]);
        self.reset_to(start, Vec2::new(task.goal[0], task.goal[1]), true)
    }

    fn begin(&mut self, start: Pose, goal: Vec2, random_boxes: bool) -> Result<&[f64], NavError> {
        if let Some(rb) = self
            .scenario
            .spec
            .random_boxes
            .clone()
            .filter(|_| random_boxes)
        {
            self.world.place_random_boxes(
                rb.count,
                rb.size,
                rb.clearance,
                &[start.position(), goal],
                &mut self.rng,
            )?;
        }
        self.pose = start;
        self.trig = start.yaw.sin_cos();
        self.goal = goal;
        self.v = 0.0;
        self.w = 0.0;
        self.steps = 0;
        // A delayed robot stands still until its first command arrives.
        self.pending.clear();
        let delay = self.scenario.spec.robot.action_delay;
        self.pending.extend(std::iter::repeat_n((0.0, 0.0), delay));
        self.observe();
        // No earlier scan yet: each history slot holds this first one.
        let (s, base) = (self.lidar.sectors, self.lidar.sectors + EXTRA_OBS);
        for k in 0..self.history {
            self.obs.copy_within(0..s, base + k * s);
        }
        Ok(&self.obs)
    }

    /// A uniformly sampled point with the given clearance from every obstacle (static and
    /// dynamic at time 0); with `near`, also within the goal radius of it.
    fn sample_free(
        &mut self,
        what: &str,
        clearance: f64,
        near: Option<Vec2>,
    ) -> Result<Vec2, NavError> {
        let (lo, hi) = self.scenario.bounds;
        let min_d = self.scenario.spec.episode.min_goal_distance;
        for _ in 0..100_000 {
            let p = match (near, self.goal_radius) {
                (Some(c), Some(r)) => {
                    // Uniform in the disc of radius r about c (rejection from its square).
                    let q = Vec2::new(self.rng.random_range(-r..=r), self.rng.random_range(-r..=r));
                    if q.norm() > r {
                        continue;
                    }
                    c + q
                }
                _ => Vec2::new(
                    self.rng.random_range(lo.x..=hi.x),
                    self.rng.random_range(lo.y..=hi.y),
                ),
            };
            if !self.scenario.in_arena(p) {
                continue;
            }
            if let Some(c) = near {
                let r = self.goal_radius.unwrap_or(f64::INFINITY);
                if (p - c).norm() < min_d.min(0.5 * r) {
                    continue;
                }
            }
            if self.world.clearance(p, clearance + 1e-9) > clearance {
                return Ok(p);
            }
        }
        Err(NavError::placement(
            what,
            format!(
                "found no free point with clearance {clearance} m in 100000 tries (scenario {})",
                self.scenario.source
            ),
        ))
    }

    /// Applies `action` (clipped to `[-1, 1]²`) for one control period; with
    /// `robot.action_delay = k`, the action of `k` steps ago is applied instead (the
    /// observation's velocities are the applied ones, as odometry reports them).
    pub fn step(&mut self, action: [f64; 2]) -> StepOutcome {
        let robot = &self.scenario.spec.robot;
        let mut command = action_to_velocity(action);
        if let Some(oldest) = self.pending.pop_front() {
            self.pending.push_back(command);
            command = oldest;
        }
        let (v, w) = command;
        (self.pose, self.trig) = integrate_turning(self.pose, self.trig, v, w, robot.dt);
        self.v = v;
        self.w = w;
        self.steps += 1;
        self.world.set_time(self.steps as f64 * robot.dt);
        self.observe();

        let robot = &self.scenario.spec.robot;
        let dist = self.obs[self.lidar.sectors];
        // The sectors hold every ray (rays is a multiple of sectors), so their minima have
        // the same minimum as the readings, in a ninth of the work.
        let min_reading = self.obs[..self.lidar.sectors]
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        let reached = dist < robot.goal_tolerance;
        let collided = !reached
            && (min_reading < robot.collision_distance
                || self.world.overlaps(self.pose.position(), robot.radius));
        let terminated = reached || collided;
        let truncated = !terminated && self.steps >= self.scenario.spec.episode.max_steps;
        let reward = if reached {
            GOAL_REWARD
        } else if collided {
            COLLISION_REWARD
        } else {
            shaping_reward(v, w, min_reading)
        };
        StepOutcome {
            reward,
            terminated,
            truncated,
            reached,
            collided,
        }
    }

    /// Scans and fills the observation (the present sectors move into the history first).
    fn observe(&mut self) {
        let s = self.lidar.sectors;
        if self.history > 0 {
            let base = s + EXTRA_OBS;
            self.obs
                .copy_within(base..base + (self.history - 1) * s, base + s);
            self.obs.copy_within(0..s, base);
        }
        self.lidar.scan_facing(
            &self.world,
            self.pose,
            self.trig,
            &mut self.rng,
            &mut self.readings,
        );
        self.lidar
            .reduce_sectors(&self.readings, &mut self.obs[..s]);
        let to_goal = self.goal - self.pose.position();
        self.obs[s] = to_goal.norm();
        self.obs[s + 1] = wrap_angle(to_goal.y.atan2(to_goal.x) - self.pose.yaw);
        self.obs[s + 2] = self.v;
        self.obs[s + 3] = self.w;
    }
}
