//! Training runs: a TD3 run with the spiking Actor into a run folder, resumable, with the
//! paper's summary (mean ± std over the last 20% of epochs).

use crate::metrics_csv;
use crate::runs::{new_run_dir, write_atomic};
use anyhow::{Context, Result, bail};
use navsim::Scenario;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use td3::{EpochMetrics, TrainConfig, Trainer, Validation, tail_mean_std};

/// Files of a run folder.
pub const CONFIG_FILE: &str = "config.toml";
/// Per-epoch metrics.
pub const METRICS_FILE: &str = "metrics.csv";
/// The full learner state, for `--resume`.
pub const CHECKPOINT_FILE: &str = "checkpoint.safetensors";
/// The trained Actor alone (what `eval`, `act` and `coinfer` load).
pub const MODEL_FILE: &str = "model.safetensors";
/// The Actor of the best evaluation epoch (ties: the later epoch).
pub const BEST_MODEL_FILE: &str = "best.safetensors";
/// Run summary.
pub const SUMMARY_FILE: &str = "summary.json";
/// The Actor of the epoch with the best validation success (`[[validation]]` runs only).
pub const SELECTED_MODEL_FILE: &str = "selected.safetensors";
/// One row per validated epoch (`[[validation]]` runs only).
pub const VALIDATION_FILE: &str = "validation.csv";
/// The replay buffer at the last saved epoch, so that `--resume` continues with it.
pub const REPLAY_FILE: &str = "replay.safetensors";

/// Reads and validates a training config file.
pub fn load_config(path: &Path) -> Result<TrainConfig> {
    let text = limits::read_to_string(path)
        .with_context(|| format!("cannot read config {}", path.display()))?;
    TrainConfig::from_toml_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
}

/// What to train and where.
#[derive(Clone, Debug, Default)]
pub struct TrainOptions {
    /// Hyperparameters (TOML); ignored when resuming (the run folder's copy is used).
    pub config: PathBuf,
    /// Run folder; `None`: a new `runs/<time>-train`.
    pub out: Option<PathBuf>,
    /// Continue the run in `out` from its last checkpoint.
    pub resume: bool,
    /// Override the config's seed.
    pub seed: Option<u64>,
    /// Override the config's total environment steps.
    pub steps: Option<u64>,
}

/// Progress of a training run, for a progress bar or a log.
#[derive(Debug)]
pub enum TrainEvent<'a> {
    /// The run is set up: its total steps and where it starts (non-zero when resumed).
    Start {
        /// The run folder.
        dir: &'a Path,
        /// Steps the run will reach.
        total_steps: u64,
        /// Steps already done.
        env_steps: u64,
    },
    /// Environment steps so far (every 256 steps).
    Steps(u64),
    /// An evaluation epoch ended (its row is saved already).
    Epoch(&'a EpochMetrics),
}

/// `summary.json` of a training run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainSummary {
    /// Evaluation epochs.
    pub epochs: usize,
    /// Environment steps at the last epoch.
    pub env_steps: u64,
    /// Training wall time, s.
    pub wall_s: f64,
    /// The config's seed.
    pub seed: u64,
    /// Fraction of the last epochs the means are taken over.
    pub summary_fraction: f64,
    /// Mean success rate over that tail (NaN, written `null`, without epochs).
    pub success_rate_mean: Option<f64>,
    /// Its sample std.
    pub success_rate_std: Option<f64>,
    /// Mean evaluation reward over the tail.
    pub avg_reward_mean: Option<f64>,
    /// Its sample std.
    pub avg_reward_std: Option<f64>,
    /// The best epoch's success rate.
    pub best_success_rate: f64,
    /// Stopped before `total_steps` (Ctrl-C): `resume` continues it.
    pub interrupted: bool,
    /// Where it trained (the last stretch, if resumed): CPU, cores and SIMD level. The same
    /// seed repeats its numbers only on the same SIMD level. Absent in older summaries.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub machine: Option<String>,
    /// With `[[validation]]`: the epoch whose Actor is `selected.safetensors`, and its
    /// validation success.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub selected_epoch: Option<u64>,
    /// The selected epoch's validation success rate.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub selected_validation_success: Option<f64>,
}

/// What a training run left behind.
#[derive(Clone, Debug)]
pub struct TrainOutcome {
    /// The run folder.
    pub dir: PathBuf,
    /// Its summary (also in `summary.json`).
    pub summary: TrainSummary,
}

/// Trains (or resumes) a run; checks `stop` after every step and, once it is set, returns
/// an interrupted summary (every finished epoch is already saved; see `td3::resume`).
pub fn train(
    opts: &TrainOptions,
    stop: &AtomicBool,
    on: &mut dyn FnMut(TrainEvent),
) -> Result<TrainOutcome> {
    let (dir, mut cfg) = if opts.resume {
        let Some(dir) = opts.out.clone() else {
            bail!("--resume needs --out RUN_DIR (the run to continue)")
        };
        let cfg = load_config(&dir.join(CONFIG_FILE))?;
        (dir, cfg)
    } else {
        let cfg = load_config(&opts.config)?;
        let dir = match &opts.out {
            Some(d) => {
                // A checkpoint alone (a kill after the first commit) is a run too.
                if d.join(METRICS_FILE).exists() || d.join(CHECKPOINT_FILE).exists() {
                    bail!(
                        "{} already holds a run (use --resume to continue it, or another --out)",
                        d.display()
                    );
                }
                std::fs::create_dir_all(d)
                    .with_context(|| format!("cannot create {}", d.display()))?;
                d.clone()
            }
            None => new_run_dir("train")?,
        };
        (dir, cfg)
    };
    // One process per run folder, held until this function returns; a lock left by a killed
    // process is free again (the operating system released it) and is taken over.
    let lock = runfs::RunLock::acquire(&dir)?;
    if let Some(pid) = lock.previous_owner().filter(|&p| p != std::process::id()) {
        eprintln!(
            "{}: taking over from process {pid}, which was killed while it held the run",
            lock.path().display()
        );
    }
    if let Some(s) = opts.seed {
        cfg.seed = s;
    }
    if let Some(s) = opts.steps {
        cfg.total_steps = s;
    }
    cfg.validate().map_err(|e| anyhow::anyhow!("config: {e}"))?;
    nn::matmul::set_threads(cfg.threads);
    let scenario = Scenario::from_file(&cfg.scenario)?;
    write_atomic(&dir.join(CONFIG_FILE), cfg.to_toml_string().as_bytes())?;

    let mut trainer = Trainer::new(cfg.clone(), scenario).with_context(|| {
        format!(
            "training with {}",
            if opts.resume {
                dir.join(CONFIG_FILE)
            } else {
                opts.config.clone()
            }
            .display()
        )
    })?;
    let mut rows = Vec::new();
    let mut validations = Vec::new();
    if opts.resume {
        rows = resume(&dir, &mut trainer)?;
        validations = resume_validation(&dir, &mut trainer, &rows)?;
    }
    on(TrainEvent::Start {
        dir: &dir,
        total_steps: cfg.total_steps,
        env_steps: trainer.env_steps(),
    });
    // The best model is the epoch with the highest success so far, resumed runs included;
    // a tie goes to the later epoch: with 10 episodes per epoch, 100% is often reached
    // early (seed 1 of docs/results/train-select.md at 35k steps), and the longer trained
    // Actor of the same score did far better on 100-episode evaluations.
    let mut best = rows
        .iter()
        .map(|r| r.success_rate)
        .fold(f64::NEG_INFINITY, f64::max);
    while !trainer.finished() && !stop.load(Ordering::SeqCst) {
        let epoch = trainer.step()?;
        if trainer.env_steps() % 256 == 0 {
            on(TrainEvent::Steps(trainer.env_steps()));
        }
        if let Some(m) = epoch {
            let improved = m.success_rate >= best;
            best = best.max(m.success_rate);
            rows.push(m);
            save_run(&dir, &trainer, &rows, improved)?;
            if trainer.validates_now() {
                let v = trainer.validate()?;
                record_validation(&dir, &trainer, &mut validations, v)?;
            }
            on(TrainEvent::Epoch(rows.last().expect("just pushed")));
        }
    }
    // Every epoch's save already committed the weights; steps after the last epoch (an
    // interrupt) are not saved, since a checkpoint must match a metrics row.
    let mut summary = summarise(&cfg, &rows, trainer.wall_s(), !trainer.finished());
    let m = crate::bench::machine();
    summary.machine = Some(format!("{} ({} cores, {})", m.cpu, m.cores, m.simd));
    if let Some(v) = selected(&validations) {
        summary.selected_epoch = Some(v.epoch);
        summary.selected_validation_success = Some(v.success_rate);
    }
    write_atomic(
        &dir.join(SUMMARY_FILE),
        crate::to_sorted_json_pretty(&summary)?.as_bytes(),
    )?;
    Ok(TrainOutcome { dir, summary })
}

/// The files of a run folder an interrupted save can leave a temporary copy of.
const SAVED_FILES: [&str; 9] = [
    CONFIG_FILE,
    REPLAY_FILE,
    METRICS_FILE,
    CHECKPOINT_FILE,
    MODEL_FILE,
    BEST_MODEL_FILE,
    SUMMARY_FILE,
    SELECTED_MODEL_FILE,
    VALIDATION_FILE,
];

/// The validation row whose Actor is the selected one: the highest success, a tie going
/// to the later (longer trained) epoch.
fn selected(validations: &[Validation]) -> Option<&Validation> {
    validations
        .iter()
        .max_by(|a, b| a.success_rate.total_cmp(&b.success_rate))
}

/// Adds an epoch's validation `v` (the Actor in `trainer` is that epoch's): the Actor goes
/// to `selected.safetensors` when it is the selected one, then `validation.csv` is
/// rewritten. Both after the epoch's commit point, so a kill in between leaves a row
/// missing that [`resume_validation`] computes again (the validation is deterministic).
fn record_validation(
    dir: &Path,
    trainer: &Trainer,
    validations: &mut Vec<Validation>,
    v: Validation,
) -> Result<()> {
    validations.push(v);
    if selected(validations).is_some_and(|s| s.epoch == v.epoch) {
        trainer.agent.actor.save(&dir.join(SELECTED_MODEL_FILE))?;
    }
    write_validation(&dir.join(VALIDATION_FILE), validations)
}

fn write_validation(path: &Path, rows: &[Validation]) -> Result<()> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r)?;
    }
    write_atomic(path, &w.into_inner()?)
}

/// Reads `validation.csv` (empty when absent).
pub fn read_validation(path: &Path) -> Result<Vec<Validation>> {
    if !path.exists() {
        return Ok(Vec::new());
    }
    let text =
        limits::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    csv::Reader::from_reader(text.as_bytes())
        .deserialize()
        .enumerate()
        .map(|(i, r)| r.with_context(|| format!("{}: row {}", path.display(), i + 1)))
        .collect()
}

/// The validation rows of a resumed run, brought in line with its last committed epoch:
/// rows past it are dropped (all of them with `selected.safetensors` if the selected one
/// was among them: its Actor is gone with the epoch, so selection starts again), and a
/// validated last epoch without its row (a kill after the commit point) is validated
/// again from the loaded Actor.
fn resume_validation(
    dir: &Path,
    trainer: &mut Trainer,
    rows: &[EpochMetrics],
) -> Result<Vec<Validation>> {
    let path = dir.join(VALIDATION_FILE);
    let mut v = read_validation(&path)?;
    let last = rows.last().map_or(0, |r| r.epoch);
    let before = selected(&v).map(|s| s.epoch);
    v.retain(|r| r.epoch <= last);
    if before.is_some_and(|e| e > last) {
        v.clear();
        let p = dir.join(SELECTED_MODEL_FILE);
        if p.exists() {
            std::fs::remove_file(&p).with_context(|| format!("cannot remove {}", p.display()))?;
        }
        eprintln!(
            "{}: the selected Actor was of an epoch past the last checkpoint; removed",
            p.display()
        );
    }
    if last > 0 && trainer.validates_now() && v.last().is_none_or(|r| r.epoch < last) {
        let again = trainer.validate()?;
        record_validation(dir, trainer, &mut v, again)?;
    } else if path.exists() {
        write_validation(&path, &v)?;
    }
    Ok(v)
}

/// Saves one epoch in the order `td3::resume` relies on, each file crash-safely: the
/// replay buffer (before the commit point, so that a checkpoint always has it; see
/// [`resume_replay`]), the checkpoint (the commit point, carrying the epoch's row), the
/// Actor, the best Actor when `improved`, and `metrics.csv` last.
fn save_run(dir: &Path, trainer: &Trainer, rows: &[EpochMetrics], improved: bool) -> Result<()> {
    let last = rows.last().expect("an epoch was just pushed");
    let replay = trainer.replay();
    // A buffer too large to read back (limits::FILE_BYTES, less a MiB for the header) is
    // not written: that resume refills instead. At the project's sizes (200k steps) it is
    // 42 MB.
    if limits::FILE_BYTES
        .max()
        .is_ok_and(|max| replay.saved_bytes() as u64 + (1 << 20) < max)
    {
        replay.save(&dir.join(REPLAY_FILE), last.env_steps)?;
    }
    trainer
        .agent
        .save_epoch_checkpoint(&dir.join(CHECKPOINT_FILE), last)?;
    trainer.agent.actor.save(&dir.join(MODEL_FILE))?;
    if improved {
        trainer.agent.actor.save(&dir.join(BEST_MODEL_FILE))?;
    }
    metrics_csv::write(&dir.join(METRICS_FILE), rows)?;
    Ok(())
}

/// Brings `dir` to its last consistent epoch (see `td3::resume`), loads that epoch into
/// `trainer`, rewrites the files derived from the checkpoint, and returns the metrics rows.
fn resume(dir: &Path, trainer: &mut Trainer) -> Result<Vec<EpochMetrics>> {
    use td3::resume::{CheckpointState, Repair, reconcile, remove_stale_temps};
    let removed = remove_stale_temps(dir, &SAVED_FILES)
        .with_context(|| format!("cleaning {}", dir.display()))?;
    for p in removed {
        eprintln!("removed {} (left by an interrupted save)", p.display());
    }
    let metrics = dir.join(METRICS_FILE);
    let rows = if metrics.exists() {
        metrics_csv::read(&metrics)?
    } else {
        Vec::new()
    };
    let ckpt = dir.join(CHECKPOINT_FILE);
    let state = if ckpt.exists() {
        match td3::checkpoint::read_epoch_row(&ckpt)? {
            Some(row) => CheckpointState::At(row),
            None => CheckpointState::Legacy,
        }
    } else {
        CheckpointState::Missing
    };
    let (rows, repair) =
        reconcile(rows, &state).with_context(|| format!("resuming {}", dir.display()))?;
    if repair != Repair::Consistent {
        eprintln!("{}: {repair}", dir.display());
    }
    if matches!(repair, Repair::Fresh { .. }) {
        // Nothing committed: a fresh start with the folder's config.
        if metrics.exists() {
            std::fs::remove_file(&metrics)
                .with_context(|| format!("cannot remove {}", metrics.display()))?;
        }
        return Ok(rows);
    }
    trainer
        .agent
        .load_checkpoint(&ckpt)
        .with_context(|| format!("resuming {}", dir.display()))?;
    if let Some(last) = rows.last() {
        let radius = (last.goal_radius > 0.0).then_some(last.goal_radius);
        trainer.restore_progress(last.env_steps, last.epoch, radius, last.wall_s)?;
        resume_replay(dir, trainer, last.env_steps);
        // The files after the commit point are copies of it: write them again so a kill
        // between them leaves nothing stale.
        trainer.agent.actor.save(&dir.join(MODEL_FILE))?;
        let earlier_best = rows[..rows.len() - 1]
            .iter()
            .map(|r| r.success_rate)
            .fold(f64::NEG_INFINITY, f64::max);
        if last.success_rate >= earlier_best {
            trainer.agent.actor.save(&dir.join(BEST_MODEL_FILE))?;
        }
        metrics_csv::write(&metrics, &rows)?;
    }
    Ok(rows)
}

/// Loads the replay buffer saved with the checkpoint of step `env_steps`, so that the
/// resumed run trains on the transitions it had. Without one (a run from before replay
/// files, a buffer too large to save, a kill between the replay file and the checkpoint,
/// or a file that does not fit this run) it says why, and the buffer refills for
/// `learning_starts` steps as before.
fn resume_replay(dir: &Path, trainer: &mut Trainer, env_steps: u64) {
    if let Err(why) = load_replay(&dir.join(REPLAY_FILE), trainer, env_steps) {
        eprintln!(
            "{}: {why}; the replay buffer refills for learning_starts steps",
            dir.display()
        );
    }
}

/// [`resume_replay`]'s load, with the reason as text when there is nothing to load.
fn load_replay(
    path: &Path,
    trainer: &mut Trainer,
    env_steps: u64,
) -> std::result::Result<(), String> {
    if !path.exists() {
        return Err("no replay buffer saved".into());
    }
    let file = nn::TensorFile::load(path).map_err(|e| e.to_string())?;
    let at: u64 = file.meta_parse("env_steps").map_err(|e| e.to_string())?;
    if at != env_steps {
        return Err(format!(
            "{} is from step {at}, not {env_steps}",
            path.display()
        ));
    }
    trainer
        .replay_mut()
        .load(&file)
        .map_err(|e| e.to_string())?;
    Ok(())
}

/// Mean ± std over the last `summary_fraction` of epochs (the paper's metric).
pub fn summarise(
    cfg: &TrainConfig,
    rows: &[EpochMetrics],
    wall_s: f64,
    interrupted: bool,
) -> TrainSummary {
    let col = |f: fn(&EpochMetrics) -> f64| rows.iter().map(f).collect::<Vec<f64>>();
    let tail = |v: Vec<f64>| tail_mean_std(&v, cfg.summary_fraction);
    let finite = |x: f64| x.is_finite().then_some(x);
    let (sr, sr_std) =
        tail(col(|r| r.success_rate)).map_or((None, None), |(m, s)| (finite(m), finite(s)));
    let (rw, rw_std) =
        tail(col(|r| r.avg_reward)).map_or((None, None), |(m, s)| (finite(m), finite(s)));
    TrainSummary {
        epochs: rows.len(),
        env_steps: rows.last().map(|r| r.env_steps).unwrap_or(0),
        wall_s,
        seed: cfg.seed,
        summary_fraction: cfg.summary_fraction,
        success_rate_mean: sr,
        success_rate_std: sr_std,
        avg_reward_mean: rw,
        avg_reward_std: rw_std,
        best_success_rate: rows.iter().map(|r| r.success_rate).fold(0.0, f64::max),
        interrupted,
        machine: None,
        selected_epoch: None,
        selected_validation_success: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(epoch: u64, success_rate: f64, avg_reward: f64) -> EpochMetrics {
        EpochMetrics {
            epoch,
            env_steps: 1000 * epoch,
            success_rate,
            avg_reward,
            ..EpochMetrics::default()
        }
    }

    #[test]
    fn the_summary_is_the_tail_mean_and_sample_std() {
        let cfg = TrainConfig {
            summary_fraction: 0.5,
            ..TrainConfig::default()
        };
        // Tail of 2 of 4 epochs: success 0.5 and 1.0 (mean 0.75, std √0.125), reward 10, 20.
        let rows = [
            row(1, 0.0, -5.0),
            row(2, 0.9, 0.0),
            row(3, 0.5, 10.0),
            row(4, 1.0, 20.0),
        ];
        let s = summarise(&cfg, &rows, 12.5, true);
        assert_eq!((s.epochs, s.env_steps), (4, 4000));
        assert!((s.success_rate_mean.unwrap() - 0.75).abs() < 1e-12);
        assert!((s.success_rate_std.unwrap() - 0.125f64.sqrt()).abs() < 1e-12);
        assert!((s.avg_reward_mean.unwrap() - 15.0).abs() < 1e-12);
        assert_eq!(s.best_success_rate, 1.0);
        assert!(s.interrupted);
    }

    #[test]
    fn a_run_without_epochs_writes_null_means_in_sorted_json() {
        let s = summarise(&TrainConfig::default(), &[], 0.0, false);
        let text = crate::to_sorted_json_pretty(&s).unwrap();
        assert!(text.contains("\"success_rate_mean\": null"), "{text}");
        let keys: Vec<&str> = text
            .lines()
            .filter_map(|l| l.trim().strip_prefix('"')?.split('"').next())
            .collect();
        let mut sorted = keys.clone();
        sorted.sort();
        assert_eq!(keys, sorted);
        let back: TrainSummary = serde_json::from_str(&text).unwrap();
        assert_eq!(back, s);
    }
}
