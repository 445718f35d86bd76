//! `photonav ablate`: a grid of training settings × seeds, run locally or as a Slurm array,
//! and aggregated the way the paper's Table 2 reports (mean ± std over the last 20% of epochs).
//!
//! An ablation folder `OUT/` holds `plan.json` (the expanded grid, so `collect` needs no grid
//! file), one run folder per setting and seed (`OUT/<setting>/seed-<s>/`, a normal
//! `photonav train` folder with its resolved `config.toml` and a `train.log`), and the reports
//! `ablation.md`, `ablation.csv`, `ablation-seeds.csv`, `ablation.png` / `.svg`.

pub mod aggregate;
pub mod claims;
pub mod grid;
pub mod local;
pub mod slurm;

use crate::runs::write_atomic;
use crate::train::{CHECKPOINT_FILE, CONFIG_FILE, METRICS_FILE, SUMMARY_FILE, load_config};
use anyhow::{Context, Result, bail};
use grid::{Grid, Paper, Run};
use serde::{Deserialize, Serialize};
use std::ffi::OsString;
use std::path::{Path, PathBuf};

/// The expanded grid, written to `OUT/plan.json`.
pub const PLAN_FILE: &str = "plan.json";
/// Each run's combined stdout and stderr (appended to on every attempt).
pub const LOG_FILE: &str = "train.log";

/// What `collect` needs to know about the grid, without the grid file.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Plan {
    /// The grid file it was expanded from (for the report).
    pub grid: String,
    /// Seeds of every setting.
    pub seeds: Vec<u64>,
    /// Settings in grid order.
    pub settings: Vec<PlanSetting>,
    /// The claims the grid tests (none in plans written before claims existed).
    #[serde(default)]
    pub claims: Vec<claims::Claim>,
}

/// A setting as recorded in the plan.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PlanSetting {
    /// Folder name.
    pub name: String,
    /// Human-readable label.
    pub label: String,
    /// `key = value` for each TrainConfig key the setting sets.
    pub changes: Vec<String>,
    /// The paper's numbers, if given.
    pub paper: Option<Paper>,
}

impl Plan {
    /// The plan of a grid.
    pub fn of(grid: &Grid) -> Plan {
        Plan {
            grid: grid.path.display().to_string(),
            seeds: grid.seeds.clone(),
            settings: grid
                .settings
                .iter()
                .map(|s| PlanSetting {
                    name: s.name.clone(),
                    label: s.label.clone(),
                    changes: s.changes.clone(),
                    paper: s.paper.clone(),
                })
                .collect(),
            claims: grid.claims.clone(),
        }
    }

    /// Writes `OUT/plan.json` atomically.
    pub fn save(&self, out: &Path) -> Result<()> {
        write_atomic(
            &out.join(PLAN_FILE),
            serde_json::to_string_pretty(self)?.as_bytes(),
        )
    }

    /// Reads `OUT/plan.json`.
    pub fn load(out: &Path) -> Result<Plan> {
        let path = out.join(PLAN_FILE);
        let text = limits::read_to_string(&path).with_context(|| {
            format!(
                "{} is not an ablation folder: cannot read {} (made by `photonav ablate --grid \
                 FILE --out {}`)",
                out.display(),
                path.display(),
                out.display()
            )
        })?;
        serde_json::from_str(&text).with_context(|| format!("{}: not a valid plan", path.display()))
    }
}

/// Where a run folder stands.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunState {
    /// `summary.json` says `"interrupted": false` and `metrics.csv` reached `total_steps`.
    Finished,
    /// Has metrics and a checkpoint but did not finish: continue with `--resume`.
    Started,
    /// Nothing to continue from: start from scratch.
    New,
}

/// The one field of a training `summary.json` that says whether the run stopped early.
#[derive(Deserialize)]
struct Interrupted {
    interrupted: Option<bool>,
}

/// The state of the run folder `dir` for a run of `total_steps`.
pub fn run_state(dir: &Path, total_steps: u64) -> RunState {
    let summary_done = std::fs::read_to_string(dir.join(SUMMARY_FILE))
        .ok()
        .and_then(|t| serde_json::from_str::<Interrupted>(&t).ok())
        .is_some_and(|s| s.interrupted == Some(false));
    let metrics = crate::metrics_csv::read(&dir.join(METRICS_FILE)).ok();
    let reached = metrics
        .as_ref()
        .and_then(|m| m.last())
        .is_some_and(|r| r.env_steps >= total_steps);
    if summary_done && reached {
        RunState::Finished
    } else if metrics.is_some() && dir.join(CHECKPOINT_FILE).is_file() {
        RunState::Started
    } else {
        RunState::New
    }
}

/// Readies a run's folder and says how to continue it: writes the resolved `config.toml`
/// (a started run must have been started with the same config, except that `total_steps`
/// may grow, which extends it).
pub fn prepare(run: &Run) -> Result<RunState> {
    let dir = &run.dir;
    let state = run_state(dir, run.config.total_steps);
    let cfg_path = dir.join(CONFIG_FILE);
    if state != RunState::New {
        let old = load_config(&cfg_path)
            .with_context(|| format!("{}: a started run without a usable config", dir.display()))?;
        let differ = config_diff(&old, &run.config);
        let extends = differ == ["total_steps"] && run.config.total_steps > old.total_steps;
        if !differ.is_empty() && !extends {
            bail!(
                "{} was started with a different config ({}): use another --out, or delete the \
                 folder to rerun it",
                dir.display(),
                differ.join(", ")
            );
        }
        if differ.is_empty() {
            return Ok(state);
        }
    } else if dir.join(METRICS_FILE).exists() {
        bail!(
            "{} holds a {METRICS_FILE} but no usable {CHECKPOINT_FILE} to resume from: delete the \
             folder to rerun it",
            dir.display()
        );
    }
    write_atomic(&cfg_path, run.config.to_toml_string().as_bytes())?;
    Ok(run_state(dir, run.config.total_steps))
}

/// Names of the config keys whose values differ.
fn config_diff(a: &td3::TrainConfig, b: &td3::TrainConfig) -> Vec<String> {
    let table = |c: &td3::TrainConfig| -> toml::Table {
        toml::from_str(&c.to_toml_string()).unwrap_or_default()
    };
    let (ta, tb) = (table(a), table(b));
    ta.iter()
        .filter(|(k, v)| tb.get(*k) != Some(v))
        .map(|(k, _)| k.clone())
        .collect()
}

/// The `photonav` arguments that run (or continue) a prepared run.
pub fn train_args(dir: &Path, state: RunState) -> Vec<OsString> {
    let mut a: Vec<OsString> = vec!["train".into()];
    if state == RunState::Started {
        a.push("--resume".into());
    } else {
        a.push("--config".into());
        a.push(dir.join(CONFIG_FILE).into());
    }
    a.extend(["--out".into(), dir.as_os_str().to_owned(), "--quiet".into()]);
    a
}

/// A run to execute: its folder, name for messages, and how to start it.
#[derive(Clone, Debug)]
pub struct Job {
    /// `setting/seed-s`.
    pub id: String,
    /// Run folder.
    pub dir: PathBuf,
    /// Its config's total steps (to tell finished from interrupted afterwards).
    pub total_steps: u64,
    /// New or started.
    pub state: RunState,
}

impl Job {
    /// The job of a prepared run.
    pub fn new(run: &Run, state: RunState) -> Job {
        Job {
            id: format!("{}/seed-{}", run.setting, run.seed),
            dir: run.dir.clone(),
            total_steps: run.config.total_steps,
            state,
        }
    }
}

/// An ablation folder made ready: the grid, every run, and the jobs still to run.
#[derive(Debug)]
pub struct Prepared {
    /// The grid.
    pub grid: Grid,
    /// Every run of the grid.
    pub runs: Vec<Run>,
    /// Runs not yet finished (new or to resume).
    pub jobs: Vec<Job>,
    /// Runs already finished.
    pub finished: usize,
}

/// Loads the grid, writes `OUT/plan.json` and every run's config, and lists what is left.
pub fn prepare_all(grid_path: &Path, out: &Path) -> Result<Prepared> {
    let grid = grid::load(grid_path)?;
    let runs = grid.expand(out);
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    Plan::of(&grid).save(out)?;
    let mut jobs = Vec::new();
    let mut finished = 0;
    for run in &runs {
        match prepare(run)? {
            RunState::Finished => finished += 1,
            state => jobs.push(Job::new(run, state)),
        }
    }
    Ok(Prepared {
        grid,
        runs,
        jobs,
        finished,
    })
}

/// Writes `dir/manifest.txt` and `dir/ablation.sbatch` (and `dir/logs/`) for a Slurm array
/// of `jobs`, run from `workdir` with the binary `exe`.
pub fn emit_slurm(
    dir: &Path,
    jobs: &[Job],
    res: &slurm::Resources,
    workdir: &Path,
    exe: &Path,
) -> Result<()> {
    std::fs::create_dir_all(dir.join("logs"))
        .with_context(|| format!("cannot create {}", dir.join("logs").display()))?;
    let abs =
        std::path::absolute(dir).with_context(|| format!("cannot resolve {}", dir.display()))?;
    write_atomic(
        &dir.join(slurm::MANIFEST_FILE),
        slurm::manifest(jobs)?.as_bytes(),
    )?;
    let script = slurm::script(res, jobs.len(), workdir, &abs, exe);
    write_atomic(&dir.join(slurm::SCRIPT_FILE), script.as_bytes())
}
