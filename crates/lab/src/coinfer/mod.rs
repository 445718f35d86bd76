//! Co-inference experiments (the paper's Figs. 3–4): a task recorded with the Actor, its
//! layer 2 on the simulated DFB-SA array, the discrepancy map and figures; the noise sweep;
//! drive files for a lab.

mod plots;
pub mod text;

use crate::runs::{new_run_dir, write_atomic};
use anyhow::{Context, Result};
use coinfer::{CoinferArray, NoiseSpec, Recording, Score};
use dfbsa::{ArrayConfig, DeviceParams, EnergyModel};
use navsim::{Env, Scenario};
use serde::Serialize;
use serde_json::json;
use snn::SpikingActor;
use std::path::{Path, PathBuf};

/// Which task, which model, which slots.
#[derive(Clone, Debug)]
pub struct TaskOptions {
    /// Actor model file (safetensors).
    pub model: PathBuf,
    /// `task1`, `task2` (scenarios/taskN.toml) or a scenario file with a `[task]` section.
    pub task: String,
    /// Stop the task after this many control steps (`None`: when the episode ends).
    pub max_steps: Option<usize>,
    /// Slot period of the time-multiplexed samples, ns.
    pub period_ns: f64,
}

/// A co-inference run.
#[derive(Clone, Debug)]
pub struct CoinferOptions {
    /// The task.
    pub task: TaskOptions,
    /// Non-idealities: `none` (the ideal array: a consistency check), `paper` (the
    /// named-source model at the level that reproduces the paper's rates), `lab`, or a TOML
    /// file (see the coinfer crate's `noise` module).
    pub noise: String,
    /// Seed of every noise stream.
    pub seed: u64,
    /// Half-width of the near-threshold band, relative to V_th.
    pub margin: f64,
    /// Output folder; `None`: a new `runs/<time>-coinfer-<task>`.
    pub out: Option<PathBuf>,
}

impl CoinferOptions {
    /// The noiseless run of `model` on `task` into `out` (what `photonav run` does).
    pub fn noiseless(model: &Path, task: &str, out: &Path) -> CoinferOptions {
        CoinferOptions {
            task: TaskOptions {
                model: model.to_path_buf(),
                task: task.to_string(),
                max_steps: None,
                period_ns: 10.0,
            },
            noise: "none".into(),
            seed: 0,
            margin: coinfer::DEFAULT_MARGIN,
            out: Some(out.to_path_buf()),
        }
    }
}

/// What a co-inference run found (its folder holds `coinfer.json` with every mismatch).
#[derive(Clone, Debug, Serialize)]
pub struct CoinferStudy {
    /// The run folder.
    pub dir: PathBuf,
    /// The task's name (file stem).
    pub label: String,
    /// The noise preset's name.
    pub noise: String,
    /// True for the ideal array (`none`): a consistency check, not a lab prediction.
    pub noise_is_none: bool,
    /// Counts and error rate.
    pub score: Score,
    /// Mismatches per bin of |u − V_th| / V_th.
    pub error_by_margin: coinfer::compare::ErrorByMargin,
    /// Channel-samples within the margin of V_th.
    pub near_threshold: usize,
    /// Fraction of the software's layer-2 channel-samples that spike.
    pub layer2_firing: f64,
    /// Layer-2 channels that spike at every sample of the task.
    pub layer2_always_on_channels: usize,
    /// The margin.
    pub margin: f64,
    /// Per re-simulated channel: does the ideal laser agree with the expected spikes.
    pub resimulation_agrees: Vec<(usize, bool)>,
    /// Energy and latency, with this CPU's Actor time.
    pub energy: coinfer::energy::EnergySummary,
    /// Figure stems written into `dir`.
    pub figures: Vec<String>,
}

/// The scenario file of a task name.
fn task_path(task: &str) -> PathBuf {
    match task {
        "task1" | "task2" => PathBuf::from(format!("scenarios/{task}.toml")),
        other => PathBuf::from(other),
    }
}

/// The name of a task (`task1`, or a scenario file's stem).
pub fn task_label(task: &str) -> String {
    Path::new(task)
        .file_stem()
        .map_or_else(|| task.to_string(), |s| s.to_string_lossy().into_owned())
}

/// Loads the model, runs the task and returns the recording with the final environment.
pub fn record(t: &TaskOptions) -> Result<(SpikingActor, Env, Recording)> {
    let mut actor = SpikingActor::load(&t.model)
        .with_context(|| format!("loading model {}", t.model.display()))?;
    let path = task_path(&t.task);
    let scenario = Scenario::from_file(&path)?;
    let mut env = Env::new(scenario, 0);
    let rec = coinfer::record_task(&mut actor, &mut env, t.max_steps)?;
    if rec.samples() == 0 {
        anyhow::bail!("task {} recorded no samples", path.display());
    }
    Ok((actor, env, rec))
}

/// The array of a task's recording.
pub fn array_config(t: &TaskOptions, channels: usize, spec: &NoiseSpec) -> Result<ArrayConfig> {
    if !(t.period_ns.is_finite() && t.period_ns > 0.0) {
        anyhow::bail!("--period-ns = {} must be > 0", t.period_ns);
    }
    Ok(spec.array_config(ArrayConfig {
        channels,
        period: t.period_ns * 1e-9,
        ..coinfer::array_config()
    }))
}

/// `out`, created, or a new `runs/<time>-<label>`.
fn out_dir(out: &Option<PathBuf>, label: &str) -> Result<PathBuf> {
    match out {
        Some(d) => {
            std::fs::create_dir_all(d).with_context(|| format!("cannot create {}", d.display()))?;
            Ok(d.clone())
        }
        None => new_run_dir(label),
    }
}

/// One discrepancy row of `discrepancies.csv`.
#[derive(Serialize)]
struct DiscrepancyRow {
    sample: usize,
    channel: usize,
    sign: i8,
    u: f64,
}

/// Runs the co-inference study: `coinfer.json`, `discrepancies.csv`, `coinfer.md` and the
/// figures into its folder.
pub fn study(a: &CoinferOptions) -> Result<CoinferStudy> {
    if !(a.margin.is_finite() && a.margin >= 0.0) {
        anyhow::bail!("--margin = {} must be >= 0", a.margin);
    }
    let spec = NoiseSpec::from_arg(&a.noise)?.with_seed(a.seed);
    let (actor, env, rec) = record(&a.task)?;
    let params = DeviceParams::default();
    let config = array_config(&a.task, rec.channels(), &spec)?;
    // Calibrated under the spec's own noise; a level without a 50 % firing point is an
    // error here, before any folder exists.
    let array = spec.build_array(&params, config)?;
    let off = coinfer::run_offline(&rec, &array, a.margin)?;
    let by_margin = coinfer::compare::error_by_margin(
        &rec.inputs,
        &off.map,
        rec.v_th,
        &coinfer::compare::MARGIN_EDGES,
    )?;
    let (layer2_firing, layer2_always_on_channels) = (rec.firing_rate(), rec.always_on_channels());
    let cpu_us = coinfer::energy::cpu_inference_us(&actor, &rec.observations, 2000);
    // One laser per recorded layer-2 channel.
    let photonic = EnergyModel::with_devices(rec.channels()).report()?;
    let energy = coinfer::energy::EnergySummary::new(photonic, cpu_us);

    let label = task_label(&a.task.task);
    let dir = out_dir(&a.out, &format!("coinfer-{label}"))?;
    let mismatches = off.map.mismatches();
    let (resim, mut figures) =
        plots::figures(&dir, &label, &env, &rec, &off, &array, &params, &config)?;
    crate::figures::save(
        &crate::figures::coinfer::MarginFigure {
            title: format!(
                "{label}: mismatch probability vs distance from V_th (noise {})",
                spec.name
            ),
            series: vec![(spec.name.clone(), by_margin.clone())],
        },
        &dir.join("error_by_margin"),
    )?;
    figures.push("error_by_margin".to_string());
    let fifty: Vec<_> = array
        .array
        .channels()
        .iter()
        .filter_map(|c| c.fifty)
        .collect();
    let full = json!({
        "task": label,
        "model": a.task.model.display().to_string(),
        "noise": spec.name,
        "noise_role": if spec.is_none() {
            "consistency check: the ideal array agrees with software by construction"
        } else {
            "named-source noise model, each device calibrated at its 50% firing point under it"
        },
        "noise_level": spec.level,
        "noise_sources": spec.sources.entries().iter().map(|(k, v)| (k.to_string(), json!(v))).collect::<serde_json::Map<_, _>>(),
        "calibration": {
            "under_noise": !fifty.is_empty(),
            "mean_std_error_rel": mean(fifty.iter().map(|f| f.std_error / f.amplitude)),
            "mean_band_rel": mean(fifty.iter().map(|f| f.width / f.amplitude)),
            "trials_per_device": fifty.first().map(|f| f.trials),
        },
        "error_by_margin": by_margin,
        "seed": a.seed,
        "period_ns": a.task.period_ns,
        "score": off.score,
        "margin": a.margin,
        "near_threshold": off.near_threshold,
        "layer2_firing": layer2_firing,
        "layer2_always_on_channels": layer2_always_on_channels,
        "mismatches": mismatches.iter().map(|m| json!({
            "sample": m.sample, "channel": m.channel, "sign": m.sign,
            "u": rec.inputs[m.sample][m.channel],
        })).collect::<Vec<_>>(),
        "resimulation_agrees": resim.iter().map(|(c, ok)| json!({"channel": c, "agrees": ok})).collect::<Vec<_>>(),
        "reached": rec.reached,
        "collided": rec.collided,
        "energy": energy,
    });
    write_atomic(
        &dir.join("coinfer.json"),
        serde_json::to_string_pretty(&full)?.as_bytes(),
    )?;
    let mut csv = csv::Writer::from_writer(Vec::new());
    // An empty map still gets its header.
    if mismatches.is_empty() {
        csv.write_record(["sample", "channel", "sign", "u"])?;
    }
    for m in &mismatches {
        csv.serialize(DiscrepancyRow {
            sample: m.sample,
            channel: m.channel,
            sign: m.sign,
            u: rec.inputs[m.sample][m.channel],
        })?;
    }
    write_atomic(&dir.join("discrepancies.csv"), &csv.into_inner()?)?;
    write_atomic(
        &dir.join("coinfer.md"),
        plots::summary_md(a, &label, &spec, &rec, &off, &resim, &energy, &by_margin).as_bytes(),
    )?;
    Ok(CoinferStudy {
        dir,
        label,
        noise: spec.name.clone(),
        noise_is_none: spec.is_none(),
        score: off.score,
        error_by_margin: by_margin,
        near_threshold: off.near_threshold,
        layer2_firing,
        layer2_always_on_channels,
        margin: a.margin,
        resimulation_agrees: resim,
        energy,
        figures,
    })
}

/// The mean of `v`, or `None` when empty.
fn mean(v: impl Iterator<Item = f64>) -> Option<f64> {
    let (n, s) = v.fold((0usize, 0.0), |(n, s), x| (n + 1, s + x));
    (n > 0).then(|| s / n as f64)
}

/// "0.1–0.2%" for a bin of |u − V_th| / V_th (`hi = None`: the open last bin).
pub fn margin_label(lo: f64, hi: Option<f64>) -> String {
    match hi {
        Some(h) => format!("{}–{}%", 100.0 * lo, 100.0 * h),
        None => format!("≥ {}%", 100.0 * lo),
    }
}

/// A noise sweep.
#[derive(Clone, Debug)]
pub struct SweepOptions {
    /// The task.
    pub task: TaskOptions,
    /// Injection-noise σ values (relative).
    pub sigmas: Vec<f64>,
    /// Device spreads (relative σ of the gain coefficient).
    pub spreads: Vec<f64>,
    /// Noise model whose level is swept: `paper` (the named sources), `lab` or a TOML file.
    pub noise: String,
    /// Levels of that model (multiples of its level-1 σ's).
    pub levels: Vec<f64>,
    /// Noise seeds pooled at each level (`seed`, `seed + 1`, …; at least 1).
    pub seeds: u64,
    /// Seed of the noise.
    pub seed: u64,
    /// Output folder; `None`: a new `runs/<time>-coinfer-sweep-<task>`.
    pub out: Option<PathBuf>,
}

/// Where a task's level curve meets one of the paper's measured rates.
#[derive(Clone, Debug, Serialize)]
pub struct PaperLevel {
    /// The paper's task (`task1`, `task2`).
    pub task: String,
    /// Its measured error rate.
    pub rate: f64,
    /// The level at which this curve reaches it (`None`: not between the levels swept).
    pub level: Option<f64>,
}

/// What a sweep found.
#[derive(Debug)]
pub struct SweepStudy {
    /// The folder holding `sweep.csv`, `sweep_level.csv` and the figures.
    pub dir: PathBuf,
    /// The task's name.
    pub label: String,
    /// Name of the noise model whose level was swept.
    pub noise: String,
    /// Every injection/spread point, in sweep order.
    pub points: Vec<coinfer::sweep::SweepPoint>,
    /// Every level of the named-source model, in sweep order.
    pub levels: Vec<coinfer::sweep::LevelPoint>,
    /// The paper's two rates and the levels that reproduce them.
    pub paper: Vec<PaperLevel>,
}

/// Error rate against the level of a named-source noise model (the paper's rates marked),
/// against injection noise and against device spread: `sweep.csv`, `sweep_level.csv` and
/// figures.
pub fn sweep(a: &SweepOptions) -> Result<SweepStudy> {
    use crate::figures::coinfer::SweepFigure;
    for v in a.sigmas.iter().chain(&a.spreads).chain(&a.levels) {
        if !(v.is_finite() && *v >= 0.0) {
            anyhow::bail!("sweep values must be >= 0, got {v}");
        }
    }
    if a.seeds == 0 {
        anyhow::bail!("--seeds must be >= 1");
    }
    let spec = NoiseSpec::from_arg(&a.noise)?;
    let (_, _, rec) = record(&a.task)?;
    let base = array_config(&a.task, rec.channels(), &NoiseSpec::none())?;
    let points = coinfer::sweep::sweep(
        &rec,
        &DeviceParams::default(),
        base,
        &a.sigmas,
        &a.spreads,
        a.seed,
    )?;
    let seeds: Vec<u64> = (0..a.seeds).map(|k| a.seed + k).collect();
    let levels = coinfer::sweep::sweep_levels(
        &rec,
        &DeviceParams::default(),
        base,
        &spec,
        &a.levels,
        &seeds,
    )?;
    let label = task_label(&a.task.task);
    let dir = out_dir(&a.out, &format!("coinfer-sweep-{label}"))?;
    write_atomic(
        &dir.join("sweep.csv"),
        coinfer::sweep::to_csv(&points).as_bytes(),
    )?;
    write_atomic(
        &dir.join("sweep_level.csv"),
        coinfer::sweep::levels_to_csv(&levels).as_bytes(),
    )?;
    // The paper's two measured rates, and the level at which this task's curve meets each.
    let paper: Vec<PaperLevel> = coinfer::sweep::PAPER_ERRORS
        .iter()
        .map(|&(task, m, n)| {
            let rate = m as f64 / n as f64;
            PaperLevel {
                task: task.to_string(),
                rate,
                level: coinfer::sweep::level_for_rate(&levels, rate),
            }
        })
        .collect();
    crate::figures::save(
        &SweepFigure {
            title: format!("{label}: error rate vs noise level ({} sources)", spec.name),
            x_label: "Noise level (× the level-1 σ of every source)".into(),
            series: vec![(
                format!("{label}, {} seed(s) pooled", a.seeds),
                levels
                    .iter()
                    .filter_map(|p| {
                        p.score
                            .as_ref()
                            .ok()
                            .map(|s| (p.level, 100.0 * s.error_rate))
                    })
                    .collect(),
            )],
            marks: paper
                .iter()
                .map(|p| {
                    (
                        format!("paper {}: {:.3}%", p.task, 100.0 * p.rate),
                        100.0 * p.rate,
                        p.level,
                    )
                })
                .collect(),
        },
        &dir.join("sweep_level"),
    )?;
    let line = |kind: &str, cal: coinfer::Calibration| -> Vec<(f64, f64)> {
        points
            .iter()
            .filter(|p| p.kind == kind && p.calibration == cal)
            .filter_map(|p| {
                p.score
                    .as_ref()
                    .ok()
                    .map(|s| (100.0 * p.value, 100.0 * s.error_rate))
            })
            .collect()
    };
    crate::figures::save(
        &SweepFigure {
            title: format!("{label}: error rate vs injection amplitude noise"),
            x_label: "Injection amplitude noise σ (% of the pulse)".into(),
            series: vec![(
                "per-device calibration".into(),
                line("injection", coinfer::Calibration::PerDevice),
            )],
            marks: Vec::new(),
        },
        &dir.join("sweep_injection"),
    )?;
    crate::figures::save(
        &SweepFigure {
            title: format!("{label}: error rate vs device spread"),
            x_label: "Gain-coefficient spread σ (%)".into(),
            series: vec![
                (
                    "per-device calibration".into(),
                    line("spread", coinfer::Calibration::PerDevice),
                ),
                (
                    "one shared calibration".into(),
                    line("spread", coinfer::Calibration::Shared),
                ),
            ],
            marks: Vec::new(),
        },
        &dir.join("sweep_spread"),
    )?;
    Ok(SweepStudy {
        dir,
        label,
        noise: spec.name,
        points,
        levels,
        paper,
    })
}

/// Writes a task's AWG/FPGA drive waveforms and expected spikes into `out`.
pub fn export(
    task: &TaskOptions,
    out: &Path,
    sample_rate_gsps: f64,
    simulate_gsps: Option<f64>,
) -> Result<coinfer::export::ExportMeta> {
    let (_, _, rec) = record(task)?;
    let config = array_config(task, rec.channels(), &NoiseSpec::none())?;
    let array = CoinferArray::new(
        &DeviceParams::default(),
        config,
        coinfer::Calibration::PerDevice,
    )?;
    Ok(coinfer::export::write_export(
        out,
        &rec,
        &array,
        sample_rate_gsps,
        simulate_gsps,
    )?)
}
