//! Benchmark suites: fixed tasks (scenario files with `[task]`), one or more episodes each,
//! scored with the field's metrics — success, collision, timeout, time to goal, path length
//! and the BARN score `success · T_opt / clip(T, 2·T_opt, 8·T_opt)`.
//!
//! `T_opt` is the any-angle shortest path for the robot's centre at its collision distance
//! (or radius, if larger), planned on the episode's world after its random boxes are placed
//! ([`navsim::planning`]), over the robot's top speed (1 m/s: `v = (a0 + 1) / 2`).

use anyhow::{Context, Result, bail};
use navsim::episode::run_episode;
use navsim::geometry::Vec2;
use navsim::planning::{DEFAULT_RESOLUTION, shortest_path_length};
use navsim::{Env, NavError, Scenario};
use rayon::prelude::*;
use serde::Serialize;
use snn::SpikingActor;
use std::path::{Path, PathBuf};

/// A policy for the episode runner: observation in, action out.
pub type DynPolicy<'a> = dyn FnMut(&[f64]) -> Result<[f64; 2], NavError> + 'a;

/// Top linear speed of the robot (m/s): `v = (a0 + 1) / 2` at `a0 = 1`.
pub const MAX_SPEED: f64 = 1.0;

/// Most scenario files one suite may hold.
pub const MAX_FILES: usize = 100_000;

/// Who drives.
#[derive(Clone, Debug)]
pub enum SuitePolicy {
    /// A trained Actor (safetensors).
    Model(PathBuf),
    /// The hand-written goal seeker.
    GoalSeeker,
}

/// What to run.
#[derive(Clone, Debug)]
pub struct SuiteOptions {
    /// Scenario files, each with `[task]` (see [`expand_paths`]).
    pub files: Vec<PathBuf>,
    /// Episodes per file: the first runs the task as written, episode `k` with
    /// `[task].seed + k` (which only changes the random parts, e.g. random boxes).
    pub episodes: usize,
    /// The policy.
    pub policy: SuitePolicy,
    /// Worker threads (files run in parallel; results keep file order).
    pub jobs: usize,
    /// Sensor and actuation settings imposed on every file (see
    /// [`crate::eval::EvalOptions::perturb`]).
    pub perturb: navsim::WorldOverrides,
}

/// One episode of a task.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct TaskEpisode {
    /// Reached the goal.
    pub reached: bool,
    /// Collided.
    pub collided: bool,
    /// Sum of rewards.
    pub reward: f64,
    /// Steps taken.
    pub steps: usize,
    /// Simulated time until the episode ended (s).
    pub time_s: f64,
    /// Distance the robot travelled (m).
    pub path_length_m: f64,
    /// Optimal time of this episode's world (s).
    pub t_opt_s: f64,
    /// BARN score.
    pub barn_score: f64,
}

/// The metrics of a set of episodes (one file, or the whole suite).
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct SuiteMetrics {
    /// Episodes.
    pub episodes: usize,
    /// Fraction that reached the goal.
    pub success_rate: f64,
    /// Fraction that collided.
    pub collision_rate: f64,
    /// Fraction that ran out of steps.
    pub timeout_rate: f64,
    /// Mean time to goal over the successful episodes (s); `null` when none succeeded.
    pub time_to_goal_s: Option<f64>,
    /// Mean distance travelled over the successful episodes (m).
    pub path_length_m: Option<f64>,
    /// Mean optimal time (s).
    pub t_opt_s: f64,
    /// Mean BARN score (failures count as 0).
    pub barn_score: f64,
}

impl SuiteMetrics {
    /// Summarises episodes.
    pub fn of(eps: &[TaskEpisode]) -> SuiteMetrics {
        let n = eps.len();
        if n == 0 {
            return SuiteMetrics::default();
        }
        let frac = |f: &dyn Fn(&TaskEpisode) -> bool| {
            eps.iter().filter(|e| f(e)).count() as f64 / n as f64
        };
        let ok: Vec<&TaskEpisode> = eps.iter().filter(|e| e.reached).collect();
        let mean_ok = |f: &dyn Fn(&TaskEpisode) -> f64| {
            (!ok.is_empty()).then(|| ok.iter().map(|e| f(e)).sum::<f64>() / ok.len() as f64)
        };
        SuiteMetrics {
            episodes: n,
            success_rate: frac(&|e| e.reached),
            collision_rate: frac(&|e| e.collided),
            timeout_rate: frac(&|e| !e.reached && !e.collided),
            time_to_goal_s: mean_ok(&|e| e.time_s),
            path_length_m: mean_ok(&|e| e.path_length_m),
            t_opt_s: eps.iter().map(|e| e.t_opt_s).sum::<f64>() / n as f64,
            barn_score: eps.iter().map(|e| e.barn_score).sum::<f64>() / n as f64,
        }
    }
}

/// One file's result.
#[derive(Clone, Debug, Serialize)]
pub struct FileResult {
    /// The scenario file.
    pub file: PathBuf,
    /// Its metrics.
    #[serde(flatten)]
    pub metrics: SuiteMetrics,
}

/// The whole suite.
#[derive(Clone, Debug, Serialize)]
pub struct SuiteReport {
    /// Per file, in the order given.
    pub files: Vec<FileResult>,
    /// Over all episodes of all files.
    pub total: SuiteMetrics,
}

impl SuiteReport {
    /// The report as a text table: one row per file, then the total.
    pub fn table(&self) -> String {
        let pct = |x: f64| format!("{:.1}%", 100.0 * x);
        let opt = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.2}"));
        let mut t = format!(
            "{:<40} {:>5} {:>8} {:>9} {:>8} {:>9} {:>9} {:>7} {:>6}\n",
            "file",
            "eps",
            "success",
            "collision",
            "timeout",
            "time (s)",
            "path (m)",
            "T_opt",
            "BARN"
        );
        let rows = self
            .files
            .iter()
            .map(|f| (f.file.display().to_string(), &f.metrics));
        for (name, m) in rows.chain([("total".to_string(), &self.total)]) {
            t += &format!(
                "{:<40} {:>5} {:>8} {:>9} {:>8} {:>9} {:>9} {:>7.2} {:>6.3}\n",
                name,
                m.episodes,
                pct(m.success_rate),
                pct(m.collision_rate),
                pct(m.timeout_rate),
                opt(m.time_to_goal_s),
                opt(m.path_length_m),
                m.t_opt_s,
                m.barn_score
            );
        }
        t
    }
}

/// Expands files, folders (their `*.toml`, sorted) and glob patterns into scenario files.
pub fn expand_paths(paths: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for p in paths {
        if p.is_dir() {
            let mut found: Vec<PathBuf> = std::fs::read_dir(p)
                .with_context(|| format!("cannot list {}", p.display()))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| f.extension().is_some_and(|x| x == "toml"))
                .collect();
            if found.is_empty() {
                bail!("{}: folder holds no .toml scenario files", p.display());
            }
            found.sort();
            out.extend(found);
        } else if p.exists() {
            out.push(p.clone());
        } else {
            let pattern = p.to_string_lossy();
            let mut found: Vec<PathBuf> = glob::glob(&pattern)
                .with_context(|| format!("{pattern}: not a file, folder or valid glob pattern"))?
                .filter_map(|e| e.ok())
                .collect();
            if found.is_empty() {
                bail!("{pattern}: no such file, and no file matches it as a pattern");
            }
            found.sort();
            out.extend(found);
        }
        if out.len() > MAX_FILES {
            bail!(
                "a suite holds at most {MAX_FILES} files (got more from {})",
                p.display()
            );
        }
    }
    Ok(out)
}

/// The optimal time of the episode `env` has just been reset to.
pub fn optimal_time(env: &Env) -> Result<f64> {
    let robot = &env.scenario().spec.robot;
    let inflation = robot.collision_distance.max(robot.radius);
    let start = env.pose().position();
    let len = shortest_path_length(
        env.world(),
        start,
        env.goal(),
        inflation,
        DEFAULT_RESOLUTION,
    )
    .map_err(|e| anyhow::anyhow!("{}: {e}", env.scenario().source))?;
    Ok(len / MAX_SPEED)
}

/// A policy as the episode runner wants it: the Actor's deterministic action, or the goal
/// seeker when there is no Actor.
pub fn policy(
    actor: Option<&SpikingActor>,
    sectors: usize,
) -> impl FnMut(&[f64]) -> Result<[f64; 2], NavError> {
    // The batch-1 path: same numbers as `SpikingActor::act`, without its general GEMM.
    let mut actor = actor.map(snn::SpikingActor::inference);
    let mut obs32 = Vec::new();
    move |obs| match actor.as_mut() {
        Some(a) => {
            obs32.clear();
            obs32.extend(obs.iter().map(|&v| v as f32));
            let act = a.act(&obs32);
            Ok([f64::from(act[0]), f64::from(act[1])])
        }
        None => Ok(navsim::baseline::goal_seeker(obs, sectors)),
    }
}

/// Runs `episodes` episodes of the scenario's `[task]`: episode `k` with `[task].seed + k`.
/// With `actor` (the model's config) each environment observes what that Actor reads;
/// `None` is for the goal seeker.
pub fn run_task_episodes(
    scenario: &Scenario,
    episodes: usize,
    policy: &mut DynPolicy<'_>,
    actor: Option<&snn::ActorConfig>,
) -> Result<Vec<TaskEpisode>> {
    let Some(task) = scenario.spec.task.clone() else {
        bail!(
            "{}: no [task] section (a suite runs fixed tasks)",
            scenario.source
        );
    };
    let dt = scenario.spec.robot.dt;
    let mut out = Vec::with_capacity(episodes);
    for k in 0..episodes {
        let mut spec = scenario.spec.clone();
        spec.task = Some(navsim::TaskSpec {
            seed: task.seed.wrapping_add(k as u64),
            ..task.clone()
        });
        let mut env = Env::new(
            Scenario {
                spec,
                ..scenario.clone()
            },
            0,
        );
        if let Some(c) = actor {
            navsim::episode::fit_observation(&mut env, c.history, c.obs_dim())?;
        }
        env.reset_task()?;
        let t_opt = optimal_time(&env)?;
        let mut last: Vec2 = env.pose().position();
        let mut travelled = 0.0;
        let result = run_episode::<NavError>(&mut env, None, &mut *policy, |env, _| {
            let p = env.pose().position();
            travelled += (p - last).norm();
            last = p;
        })?;
        let time = result.steps as f64 * dt;
        out.push(TaskEpisode {
            reached: result.reached,
            collided: result.collided,
            reward: result.reward,
            steps: result.steps,
            time_s: time,
            path_length_m: travelled,
            t_opt_s: t_opt,
            barn_score: navsim::barn::score(result.reached, time, t_opt),
        });
    }
    Ok(out)
}

fn run_file(
    file: &Path,
    episodes: usize,
    actor: Option<&SpikingActor>,
    perturb: &navsim::WorldOverrides,
) -> Result<Vec<TaskEpisode>> {
    let mut scenario = Scenario::from_file(file)?;
    perturb.apply(&mut scenario);
    let sectors = scenario.spec.lidar.sectors;
    let mut p = policy(actor, sectors);
    run_task_episodes(&scenario, episodes, &mut p, actor.map(|a| &a.config))
}

/// Runs the suite.
pub fn run_suite(
    opts: &SuiteOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<SuiteReport> {
    if opts.episodes == 0 {
        bail!("--episodes must be at least 1");
    }
    if opts.files.is_empty() {
        bail!("the suite is empty");
    }
    opts.perturb.validate()?;
    let actor = match &opts.policy {
        SuitePolicy::Model(p) => {
            Some(SpikingActor::load(p).with_context(|| format!("loading model {}", p.display()))?)
        }
        SuitePolicy::GoalSeeker => None,
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.jobs.max(1))
        .build()
        .context("cannot start worker threads")?;
    let done = std::sync::atomic::AtomicUsize::new(0);
    let per_file: Vec<Result<Vec<TaskEpisode>>> = pool.install(|| {
        opts.files
            .par_iter()
            .map(|f| {
                let r = run_file(f, opts.episodes, actor.as_ref(), &opts.perturb);
                let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                progress(n, opts.files.len());
                r
            })
            .collect()
    });
    let mut files = Vec::with_capacity(per_file.len());
    let mut all = Vec::new();
    for (f, r) in opts.files.iter().zip(per_file) {
        let eps = r?;
        files.push(FileResult {
            file: f.clone(),
            metrics: SuiteMetrics::of(&eps),
        });
        all.extend(eps);
    }
    Ok(SuiteReport {
        files,
        total: SuiteMetrics::of(&all),
    })
}

impl TaskEpisode {
    /// The episode as the random-episode evaluation counts it.
    pub fn as_episode_result(&self) -> navsim::episode::EpisodeResult {
        navsim::episode::EpisodeResult {
            reward: self.reward,
            reached: self.reached,
            collided: self.collided,
            steps: self.steps,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    const OPEN: &str =
        "[world]\nwidth = 6.0\nheight = 6.0\n[task]\nstart = [-2.0, 0.0, 0.0]\ngoal = [2.0, 0.0]\n";

    #[test]
    fn an_open_room_task_scores_against_its_straight_line() {
        let dir = tempfile::tempdir().unwrap();
        let f = write(dir.path(), "open.toml", OPEN);
        let r = run_suite(
            &SuiteOptions {
                files: vec![f.clone(), f],
                episodes: 2,
                policy: SuitePolicy::GoalSeeker,
                jobs: 2,
                perturb: Default::default(),
            },
            &|_, _| {},
        )
        .unwrap();
        assert_eq!(r.files.len(), 2);
        assert_eq!(r.total.episodes, 4);
        let m = &r.files[0].metrics;
        // Nothing in the way: T_opt is the 4 m line at 1 m/s.
        assert!((m.t_opt_s - 4.0).abs() < 1e-9, "{}", m.t_opt_s);
        assert_eq!(m.success_rate, 1.0);
        let t = m.time_to_goal_s.unwrap();
        // The robot needs at least (4 m - 0.3 m tolerance) / 1 m/s.
        assert!(t >= 3.7 - 1e-9, "{t}");
        assert!((m.barn_score - 4.0 / t.clamp(8.0, 32.0)).abs() < 1e-12);
        assert!(m.path_length_m.unwrap() >= 3.7 - 1e-9);
        // Same tasks, same numbers.
        assert_eq!(r.files[0].metrics, r.files[1].metrics);
    }

    #[test]
    fn files_without_a_task_and_empty_suites_are_errors() {
        let dir = tempfile::tempdir().unwrap();
        let f = write(
            dir.path(),
            "free.toml",
            "[world]\nwidth = 6.0\nheight = 6.0\n",
        );
        let opts = SuiteOptions {
            files: vec![f],
            episodes: 1,
            policy: SuitePolicy::GoalSeeker,
            jobs: 1,
            perturb: Default::default(),
        };
        let e = run_suite(&opts, &|_, _| {}).unwrap_err().to_string();
        assert!(e.contains("free.toml") && e.contains("[task]"), "{e}");
        let empty = SuiteOptions {
            files: vec![],
            ..opts
        };
        assert!(run_suite(&empty, &|_, _| {}).is_err());
    }

    #[test]
    fn paths_expand_from_files_folders_and_patterns() {
        let dir = tempfile::tempdir().unwrap();
        let a = write(dir.path(), "a.toml", OPEN);
        let b = write(dir.path(), "b.toml", OPEN);
        write(dir.path(), "notes.txt", "not a scenario");
        let pattern = dir.path().join("*.toml");
        assert_eq!(
            expand_paths(&[dir.path().to_path_buf()]).unwrap(),
            vec![a.clone(), b.clone()]
        );
        assert_eq!(expand_paths(&[pattern]).unwrap(), vec![a.clone(), b]);
        assert_eq!(expand_paths(std::slice::from_ref(&a)).unwrap(), vec![a]);
        let e = expand_paths(&[dir.path().join("nope-*.toml")])
            .unwrap_err()
            .to_string();
        assert!(e.contains("no file matches"), "{e}");
    }
}
