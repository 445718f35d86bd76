//! n worlds stepped together across threads, with Gymnasium's autoreset rules.
//!
//! The rules are those of `gymnasium.vector.SyncVectorEnv` (Gymnasium 1.x):
//! - [`Autoreset::NextStep`] (Gymnasium's default): the step after a world's episode ends
//!   resets it instead of stepping it, and reports its first observation with reward 0 and
//!   neither flag set; that step's action is ignored.
//! - [`Autoreset::SameStep`]: a world whose episode ends is reset in the same step; the
//!   step reports the new episode's first observation, and the last one of the old episode
//!   goes to [`Batch::final_obs`] with its info in [`Record::final_info`].
//! - [`Autoreset::Disabled`]: stepping a finished world is an error until it is reset.
//!
//! A world's step never depends on another's, so the split across threads cannot change a
//! number: world i here equals a single `navsim::Env` with the same seed and actions.

use crate::error::{Error, invalid};
use navsim::geometry::Vec2;
use navsim::{Env, Pose, Scenario, StepOutcome};
use rayon::prelude::*;

/// How a finished world is reset (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Autoreset {
    /// Reset on the step after the end (Gymnasium's default).
    NextStep,
    /// Reset on the step that ends the episode.
    SameStep,
    /// Never reset by `step`.
    Disabled,
}

impl Autoreset {
    /// From Gymnasium's `AutoresetMode` values: `NextStep`, `SameStep`, `Disabled`.
    pub fn from_name(name: &str) -> Result<Autoreset, Error> {
        match name {
            "NextStep" => Ok(Autoreset::NextStep),
            "SameStep" => Ok(Autoreset::SameStep),
            "Disabled" => Ok(Autoreset::Disabled),
            _ => Err(invalid(format!(
                "autoreset_mode {name:?}: must be one of NextStep, SameStep, Disabled"
            ))),
        }
    }
}

/// What a world reports besides its observation (Gymnasium's `info`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Info {
    /// Robot pose `[x, y, yaw]` (m, m, rad).
    pub pose: [f64; 3],
    /// Goal `[x, y]` (m).
    pub goal: [f64; 2],
    /// Smallest ray reading of the last scan (m), before the sector reduction.
    pub min_reading: f64,
    /// The goal was reached on this step.
    pub reached: bool,
    /// The robot collided on this step.
    pub collided: bool,
    /// Steps taken in this episode.
    pub steps: usize,
}

impl Info {
    /// The info of `env` as it stands, after `outcome` (None: just reset).
    pub fn of(env: &Env, outcome: Option<StepOutcome>) -> Info {
        let p = env.pose();
        let g = env.goal();
        Info {
            pose: [p.x, p.y, p.yaw],
            goal: [g.x, g.y],
            min_reading: env.readings().iter().copied().fold(f64::INFINITY, f64::min),
            reached: outcome.is_some_and(|o| o.reached),
            collided: outcome.is_some_and(|o| o.collided),
            steps: env.steps(),
        }
    }
}

/// How to start one episode.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ResetSpec {
    /// Re-create the world's random generator from this seed first (None: keep drawing
    /// from the current one).
    pub seed: Option<u64>,
    /// A fixed start pose and goal; None samples both.
    pub start_goal: Option<(Pose, Vec2)>,
    /// With a fixed start and goal: place the scenario's random boxes too.
    pub random_boxes: bool,
    /// Start the scenario's `[task]` episode (its own seed places the boxes).
    pub task: bool,
}

/// Starts an episode of `env` as `spec` says. A seed re-creates the env exactly as
/// `photonav sim --seed` does (`Env::new(scenario, seed)`), so equal seeds give equal runs.
pub fn reset_env(env: &mut Env, scenario: &Scenario, spec: &ResetSpec) -> Result<(), Error> {
    if let Some(seed) = spec.seed {
        let history = env.history();
        *env = Env::new(scenario.clone(), seed);
        env.set_history(history)?;
    }
    match spec.start_goal {
        Some((start, goal)) => env.reset_to(start, goal, spec.random_boxes)?,
        None if spec.task => env.reset_task()?,
        None => env.reset()?,
    };
    Ok(())
}

/// Checks an action and turns it into navsim's: NaN or ±∞ is an error, not a silent clip.
pub fn checked_action(a: &[f64], which: &str) -> Result<[f64; 2], Error> {
    match a {
        [a0, a1] if a0.is_finite() && a1.is_finite() => Ok([*a0, *a1]),
        [_, _] => Err(invalid(format!(
            "{which} = {a:?}: actions must be finite numbers (navsim clips them to [-1, 1])"
        ))),
        _ => Err(invalid(format!(
            "{which} has {} values, expected 2 (a0, a1)",
            a.len()
        ))),
    }
}

/// One world's part of a batched step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Record {
    /// Reward of the step (0 on a next-step autoreset).
    pub reward: f64,
    /// Terminal state (goal or collision).
    pub terminated: bool,
    /// `max_steps` reached.
    pub truncated: bool,
    /// Info of the observation reported in [`Batch::obs`].
    pub info: Info,
    /// Next-step mode: this step reset the world instead of stepping it.
    pub autoreset: bool,
    /// Same-step mode: the episode ended here; the info of its last observation (in
    /// [`Batch::final_obs`]).
    pub final_info: Option<Info>,
}

/// The result of a batched reset or step.
#[derive(Clone, Debug, PartialEq)]
pub struct Batch {
    /// Observations `[n, obs_dim]`, row-major.
    pub obs: Vec<f64>,
    /// Same-step mode: last observation of each episode that ended, `[n, obs_dim]`
    /// (rows without a [`Record::final_info`] are zero).
    pub final_obs: Vec<f64>,
    /// Per world.
    pub records: Vec<Record>,
}

impl Batch {
    fn zeros(n: usize, d: usize) -> Batch {
        Batch {
            obs: vec![0.0; n * d],
            final_obs: vec![0.0; n * d],
            records: vec![Record::default(); n],
        }
    }
}

/// n worlds of one scenario.
#[derive(Clone, Debug)]
pub struct VecEnv {
    scenario: Scenario,
    envs: Vec<Env>,
    done: Vec<bool>,
    mode: Autoreset,
}

impl VecEnv {
    /// `n` worlds (world i seeded with i until the first seeded reset); reset before stepping.
    pub fn new(scenario: Scenario, n: usize, mode: Autoreset) -> VecEnv {
        let envs = (0..n as u64)
            .map(|i| Env::new(scenario.clone(), i))
            .collect();
        VecEnv {
            scenario,
            envs,
            done: vec![true; n],
            mode,
        }
    }

    /// Number of worlds.
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    /// Whether there are no worlds.
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    /// Length of one observation.
    pub fn obs_dim(&self) -> usize {
        self.envs.first().map_or(0, Env::obs_dim)
    }

    /// Every world's observations carry `scans` earlier scans ([`Env::set_history`]).
    pub fn set_history(&mut self, scans: usize) -> Result<(), Error> {
        for e in &mut self.envs {
            e.set_history(scans)?;
        }
        Ok(())
    }

    /// Earlier scans in each observation.
    pub fn history(&self) -> usize {
        self.envs.first().map_or(0, Env::history)
    }

    /// The worlds.
    pub fn envs(&self) -> &[Env] {
        &self.envs
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The autoreset mode.
    pub fn mode(&self) -> Autoreset {
        self.mode
    }

    /// Resets every world with seed `seeds[i]` (the usual start: `seed + i`).
    pub fn reset_all(&mut self, seeds: &[u64]) -> Result<Batch, Error> {
        let specs: Vec<Option<ResetSpec>> = seeds
            .iter()
            .map(|&s| {
                Some(ResetSpec {
                    seed: Some(s),
                    ..ResetSpec::default()
                })
            })
            .collect();
        self.reset(&specs)
    }

    /// Resets world i as `specs[i]` says, or leaves it alone where that is None (Gymnasium's
    /// `reset_mask`). Rows of untouched worlds hold their current observation.
    pub fn reset(&mut self, specs: &[Option<ResetSpec>]) -> Result<Batch, Error> {
        let (n, d) = (self.len(), self.obs_dim());
        if specs.len() != n {
            return Err(invalid(format!(
                "reset: {} entries for {n} environments",
                specs.len()
            )));
        }
        let mut batch = Batch::zeros(n, d);
        let scenario = &self.scenario;
        self.envs
            .par_iter_mut()
            .zip(self.done.par_iter_mut())
            .zip(specs.par_iter())
            .zip(batch.obs.par_chunks_mut(d.max(1)))
            .zip(batch.records.par_iter_mut())
            .with_min_len(min_len(n))
            .enumerate()
            .try_for_each(|(i, ((((env, done), spec), obs), rec))| {
                if let Some(spec) = spec {
                    reset_env(env, scenario, spec).map_err(|e| at_env(i, e))?;
                    *done = false;
                }
                obs.copy_from_slice(env.obs());
                rec.info = Info::of(env, None);
                Ok::<(), Error>(())
            })?;
        Ok(batch)
    }

    /// Steps every world with its action (`actions` is `[n, 2]`, row-major), across threads.
    pub fn step(&mut self, actions: &[f64]) -> Result<Batch, Error> {
        let (n, d) = (self.len(), self.obs_dim());
        if actions.len() != 2 * n {
            return Err(invalid(format!(
                "actions have {} values, expected {n} × 2",
                actions.len()
            )));
        }
        for (i, a) in actions.chunks_exact(2).enumerate() {
            checked_action(a, &format!("actions[{i}]"))?;
        }
        if let Some(i) = self.done.iter().position(|&d| d)
            && self.mode == Autoreset::Disabled
        {
            return Err(invalid(format!(
                "environment {i} has finished its episode (or was never reset); with \
                 autoreset_mode Disabled, reset it first (options={{\"reset_mask\": ...}})"
            )));
        }
        let mut batch = Batch::zeros(n, d);
        let mode = self.mode;
        self.envs
            .par_iter_mut()
            .zip(self.done.par_iter_mut())
            .zip(actions.par_chunks_exact(2))
            .zip(batch.obs.par_chunks_mut(d.max(1)))
            .zip(batch.final_obs.par_chunks_mut(d.max(1)))
            .zip(batch.records.par_iter_mut())
            .with_min_len(min_len(n))
            .enumerate()
            .try_for_each(|(i, (((((env, done), a), obs), fin), rec))| {
                if mode == Autoreset::NextStep && *done {
                    env.reset().map_err(|e| at_env(i, e))?;
                    *done = false;
                    *rec = Record {
                        info: Info::of(env, None),
                        autoreset: true,
                        ..Record::default()
                    };
                } else {
                    let o = env.step([a[0], a[1]]);
                    *rec = Record {
                        reward: o.reward,
                        terminated: o.terminated,
                        truncated: o.truncated,
                        info: Info::of(env, Some(o)),
                        ..Record::default()
                    };
                    if o.done() {
                        if mode == Autoreset::SameStep {
                            fin.copy_from_slice(env.obs());
                            rec.final_info = Some(rec.info);
                            env.reset().map_err(|e| at_env(i, e))?;
                            rec.info = Info::of(env, None);
                        } else {
                            *done = true;
                        }
                    }
                }
                obs.copy_from_slice(env.obs());
                Ok::<(), Error>(())
            })?;
        Ok(batch)
    }
}

/// Worlds per rayon task: one contiguous run per thread, so a step of 16 small worlds costs
/// two task hand-offs on two cores rather than sixteen.
fn min_len(n: usize) -> usize {
    n.div_ceil(rayon::current_num_threads().max(1)).max(1)
}

fn at_env(i: usize, e: impl Into<Error>) -> Error {
    let e: Error = e.into();
    invalid(format!("environment {i}: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scenario(max_steps: usize) -> Scenario {
        let text = format!(
            "[world]\nwidth = 6.0\nheight = 6.0\n[random_boxes]\ncount = 2\n\
             [episode]\nmax_steps = {max_steps}\n"
        );
        Scenario::from_toml(&text, "<test>", None).unwrap()
    }

    /// A fixed, varied action sequence.
    fn action(t: usize, i: usize) -> [f64; 2] {
        let x = (t * 7 + i * 13) as f64;
        [(x * 0.37).sin(), (x * 0.11).cos()]
    }

    /// World i of the batch equals a single Env with the same seed stepped alone,
    /// including next-step autoresets (reward 0, flags clear, the action ignored).
    #[test]
    fn next_step_equals_single_envs() {
        let (n, steps) = (5, 60);
        let sc = scenario(7); // short episodes: several autoresets
        let mut v = VecEnv::new(sc.clone(), n, Autoreset::NextStep);
        let seeds: Vec<u64> = (0..n as u64).map(|i| 40 + i).collect();
        let first = v.reset_all(&seeds).unwrap();
        let mut singles: Vec<Env> = seeds.iter().map(|&s| Env::new(sc.clone(), s)).collect();
        let mut pending = vec![false; n];
        for (i, e) in singles.iter_mut().enumerate() {
            assert_eq!(e.reset().unwrap(), &first.obs[i * 24..(i + 1) * 24]);
        }
        let mut autoresets = 0;
        for t in 0..steps {
            let acts: Vec<f64> = (0..n).flat_map(|i| action(t, i)).collect();
            let b = v.step(&acts).unwrap();
            for (i, e) in singles.iter_mut().enumerate() {
                let r = b.records[i];
                if pending[i] {
                    e.reset().unwrap();
                    pending[i] = false;
                    autoresets += 1;
                    assert!(r.autoreset && r.reward == 0.0 && !r.terminated && !r.truncated);
                } else {
                    let o = e.step(action(t, i));
                    assert_eq!(
                        (r.reward, r.terminated, r.truncated),
                        (o.reward, o.terminated, o.truncated)
                    );
                    assert_eq!((r.info.reached, r.info.collided), (o.reached, o.collided));
                    pending[i] = o.done();
                }
                assert_eq!(&b.obs[i * 24..(i + 1) * 24], e.obs(), "world {i}, step {t}");
                assert_eq!(
                    r.info,
                    Info {
                        reached: r.info.reached,
                        collided: r.info.collided,
                        ..Info::of(e, None)
                    }
                );
            }
        }
        // 60 steps of episodes at most 7 long: every world restarted several times.
        assert!(autoresets >= 5 * 7, "{autoresets}");
    }

    #[test]
    fn same_step_reports_the_final_observation() {
        let sc = scenario(3);
        let mut v = VecEnv::new(sc.clone(), 2, Autoreset::SameStep);
        v.reset_all(&[5, 6]).unwrap();
        let mut single = Env::new(sc, 5);
        single.reset().unwrap();
        for t in 0..3 {
            let a = action(t, 0);
            let b = v.step(&[a[0], a[1], 0.0, 0.0]).unwrap();
            let o = single.step(a);
            let r = b.records[0];
            assert_eq!(
                (r.reward, r.terminated, r.truncated),
                (o.reward, o.terminated, o.truncated)
            );
            if o.done() {
                // The last observation of the episode is in final_obs; obs is the new one.
                assert_eq!(&b.final_obs[..24], single.obs());
                assert_eq!(r.final_info.unwrap().steps, single.steps());
                single.reset().unwrap();
                assert_eq!(r.info.steps, 0);
                assert_eq!(&b.obs[..24], single.obs());
                return;
            }
            assert!(r.final_info.is_none());
            assert_eq!(&b.obs[..24], single.obs());
        }
        panic!("max_steps = 3 must end the episode by step 3");
    }

    #[test]
    fn bad_actions_and_disabled_mode_are_errors() {
        let mut v = VecEnv::new(scenario(2), 2, Autoreset::Disabled);
        let e = v.step(&[0.0, 0.0, 0.0, 0.0]).unwrap_err().to_string();
        assert!(e.contains("environment 0") && e.contains("Disabled"), "{e}");
        v.reset_all(&[1, 2]).unwrap();
        let e = v.step(&[0.0, 0.0, f64::NAN, 0.0]).unwrap_err().to_string();
        assert!(e.contains("actions[1]") && e.contains("finite"), "{e}");
        let e = v.step(&[0.0, 0.0]).unwrap_err().to_string();
        assert!(e.contains("expected 2 × 2"), "{e}");
        v.step(&[0.0; 4]).unwrap();
        let b = v.step(&[0.0; 4]).unwrap();
        assert!(b.records.iter().all(|r| r.truncated));
        assert!(
            v.step(&[0.0; 4]).is_err(),
            "stepping finished worlds must fail"
        );
        // A masked reset restarts only world 1; world 0 still refuses to step.
        let spec = ResetSpec {
            seed: None,
            ..ResetSpec::default()
        };
        v.reset(&[None, Some(spec)]).unwrap();
        let e = v.step(&[0.0; 4]).unwrap_err().to_string();
        assert!(e.contains("environment 0"), "{e}");
        assert_eq!(
            Autoreset::from_name("SameStep").unwrap(),
            Autoreset::SameStep
        );
        assert!(
            Autoreset::from_name("same")
                .unwrap_err()
                .to_string()
                .contains("NextStep")
        );
    }

    #[test]
    fn fixed_start_and_goal_like_photonav_sim() {
        let sc = scenario(50);
        let start = Pose::new(-1.0, -1.0, 0.3);
        let goal = Vec2::new(2.0, 1.5);
        let mut v = VecEnv::new(sc.clone(), 1, Autoreset::NextStep);
        let spec = ResetSpec {
            seed: Some(7),
            start_goal: Some((start, goal)),
            random_boxes: true,
            task: false,
        };
        let b = v.reset(&[Some(spec)]).unwrap();
        let mut e = Env::new(sc, 7);
        e.reset_to(start, goal, true).unwrap();
        assert_eq!(&b.obs[..], e.obs());
        assert_eq!(b.records[0].info.pose, [-1.0, -1.0, 0.3]);
        assert_eq!(b.records[0].info.goal, [2.0, 1.5]);
        let bad = ResetSpec {
            start_goal: Some((Pose::new(9.0, 0.0, 0.0), goal)),
            ..spec
        };
        let err = v.reset(&[Some(bad)]).unwrap_err().to_string();
        assert!(
            err.contains("environment 0") && err.contains("start"),
            "{err}"
        );
    }
}
