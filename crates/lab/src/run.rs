//! The paper's system end to end with one model (what `photonav run` does): evaluation on
//! the arena and the moving-obstacle scenario, co-inference on the laser array, energy and
//! latency, the neuron figures, and one report.

use crate::coinfer::{CoinferOptions, study};
use crate::figures::{
    self,
    world::{Gallery, WorldFigure, start_track},
};
use crate::report::{self, Provenance, Section};
use crate::runs::{new_run_dir, write_atomic};
use anyhow::{Context, Result};
use navsim::{Env, EvalSummary, Scenario};
use serde::{Deserialize, Serialize};
use snn::SpikingActor;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What to run.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Actor model file (safetensors).
    pub model: PathBuf,
    /// Main evaluation scenario.
    pub scenario: PathBuf,
    /// Scenario with moving obstacles, evaluated too.
    pub dynamic: PathBuf,
    /// Evaluation episodes per scenario.
    pub episodes: usize,
    /// Seed of the evaluation episodes.
    pub seed: u64,
    /// The model's training metrics (for the training-curve figure), if at hand.
    pub training_metrics: PathBuf,
    /// Run folder; `None`: a new `runs/<time>-run`.
    pub out: Option<PathBuf>,
    /// The command line, for the report's provenance.
    pub command: String,
}

impl Default for RunOptions {
    /// The bundled model on the bundled scenarios, 100 episodes, seed 0.
    fn default() -> Self {
        RunOptions {
            model: "models/spiking-td3-default.safetensors".into(),
            scenario: "scenarios/arena.toml".into(),
            dynamic: "scenarios/dynamic.toml".into(),
            episodes: 100,
            seed: 0,
            training_metrics: "docs/results/train-h256/seed3/metrics.csv".into(),
            out: None,
            command: "photonav run".into(),
        }
    }
}

/// Progress of a run, for a spinner.
#[derive(Debug)]
pub enum RunEvent<'a> {
    /// A stage begins.
    Stage(&'a str),
    /// The current stage's progress line.
    Message(String),
    /// The current stage ended, with a closing line.
    Done(String),
    /// Something the reader should know that is not an error.
    Note(String),
}

/// The paper's figures (Chen et al. 2026) set beside ours.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PaperFigures {
    /// Navigation success.
    pub success_rate: f64,
    /// Average reward.
    pub avg_reward: f64,
    /// Co-inference error rate of Task 1.
    pub task1_error_rate: f64,
    /// Co-inference error rate of Task 2.
    pub task2_error_rate: f64,
    /// Energy per inference, nJ.
    pub energy_nj_per_inference: f64,
    /// Latency per inference, ps.
    pub latency_ps: f64,
}

impl Default for PaperFigures {
    fn default() -> Self {
        PaperFigures {
            success_rate: 0.80,
            avg_reward: 58.22,
            task1_error_rate: 3.0 / 5888.0,
            task2_error_rate: 7.0 / 11904.0,
            energy_nj_per_inference: 0.78,
            latency_ps: 191.20,
        }
    }
}

/// One co-inference task's result in a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TaskScore {
    /// Counts and error rate.
    #[serde(flatten)]
    pub score: coinfer::Score,
    /// Figure stems, relative to the run folder.
    pub figures: Vec<String>,
    /// Channel-samples within the margin of V_th.
    pub near_threshold: usize,
}

/// The photonic energy and latency estimate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnergyFigures {
    /// Lasers in the array: one per layer-2 neuron of the model.
    #[serde(default = "paper_lasers")]
    pub lasers: usize,
    /// One chip, mW.
    pub chip_power_mw: f64,
    /// The array, W.
    pub array_power_w: f64,
    /// Latency per inference, ps.
    pub latency_ps: f64,
    /// Energy per inference, nJ.
    pub energy_nj_per_inference: f64,
}

/// The paper's array size, which every run folder written before `lasers` was recorded used.
fn paper_lasers() -> usize {
    dfbsa::EnergyModel::default().devices
}

/// `summary.json` of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// Always `"run"` (tells `report` what the folder is).
    pub kind: String,
    /// The model file.
    pub model: String,
    /// Seed of the evaluation episodes.
    pub seed: u64,
    /// Episodes per scenario.
    pub episodes: usize,
    /// The arena.
    pub arena: EvalSummary,
    /// The moving-obstacle scenario.
    pub dynamic: EvalSummary,
    /// Co-inference per task (`task1`, `task2`).
    pub coinfer: BTreeMap<String, TaskScore>,
    /// Energy and latency.
    pub energy: EnergyFigures,
    /// Wall time of the run, s.
    pub wall_s: f64,
    /// The paper's figures.
    pub paper: PaperFigures,
}

/// What a run left behind.
#[derive(Clone, Debug)]
pub struct RunOutcome {
    /// The run folder.
    pub dir: PathBuf,
    /// Whether the training-curve figure was drawn.
    pub curves: bool,
    /// The summary (also in `summary.json`).
    pub summary: RunSummary,
}

/// Evaluates `episodes` episodes; returns the summary and the pictures of the first four.
fn evaluate_with_tracks(
    actor: &mut SpikingActor,
    scenario: &Scenario,
    episodes: usize,
    seed: u64,
    on: &mut dyn FnMut(RunEvent),
) -> Result<(EvalSummary, Vec<WorldFigure>)> {
    let mut env = Env::new(scenario.clone(), seed);
    navsim::episode::fit_observation(&mut env, actor.config.history, actor.config.obs_dim())?;
    let mut results = Vec::with_capacity(episodes);
    let mut panels = Vec::new();
    for k in 0..episodes {
        env.reset()?;
        let mut track = start_track(&env);
        let r = td3::run_episode(actor, &mut env, |e, o| {
            let p = e.pose();
            track.path.push((p.x, p.y));
            track.collided |= o.collided;
            track.reached |= o.reached;
        });
        if k < 4 {
            let outcome = if r.reached {
                "goal"
            } else if r.collided {
                "collision"
            } else {
                "timeout"
            };
            let mut fig = WorldFigure::new(
                &env,
                &format!("episode {} — {outcome}, {} steps", k + 1, r.steps),
            );
            fig.tracks.push(track);
            panels.push(fig);
        }
        results.push(r);
        on(RunEvent::Message(format!(
            "evaluating {} ({}/{episodes})",
            scenario.source,
            k + 1
        )));
    }
    Ok((navsim::episode::summarise(&results), panels))
}

/// Runs the whole paper: writes the run folder and returns its summary.
pub fn run(opts: &RunOptions, on: &mut dyn FnMut(RunEvent)) -> Result<RunOutcome> {
    let t0 = Instant::now();
    let mut actor = SpikingActor::load(&opts.model).with_context(|| {
        format!(
            "loading the model {} (run from the repository root, or pass --model)",
            opts.model.display()
        )
    })?;
    if opts.episodes == 0 {
        anyhow::bail!("--episodes must be at least 1");
    }
    limits::EPISODES
        .check(opts.episodes as u64)
        .map_err(|e| anyhow::anyhow!("--episodes: {e}"))?;
    let dir = match &opts.out {
        Some(d) => {
            std::fs::create_dir_all(d).with_context(|| format!("cannot create {}", d.display()))?;
            d.clone()
        }
        None => new_run_dir("run")?,
    };

    // 1. Navigation: the arena and the moving-obstacle scenario.
    on(RunEvent::Stage("evaluating"));
    let arena = Scenario::from_file(&opts.scenario)?;
    let (arena_eval, panels) =
        evaluate_with_tracks(&mut actor, &arena, opts.episodes, opts.seed, on)?;
    figures::save(&Gallery { panels, columns: 2 }, &dir.join("trajectories"))?;
    let dynamic = Scenario::from_file(&opts.dynamic)?;
    let (dyn_eval, dyn_panels) =
        evaluate_with_tracks(&mut actor, &dynamic, opts.episodes, opts.seed, on)?;
    figures::save(
        &Gallery {
            panels: dyn_panels,
            columns: 2,
        },
        &dir.join("trajectories-dynamic"),
    )?;
    on(RunEvent::Done(format!(
        "evaluated {} + {} episodes",
        opts.episodes, opts.episodes
    )));

    // 2. Training curves of the model's recorded run, when it is at hand.
    let curves = match report::curves_figure(
        &opts.training_metrics,
        &dir,
        "training-curves",
        "Training of the bundled model",
    ) {
        Ok(()) => true,
        Err(e) => {
            on(RunEvent::Note(format!("no training curves ({e:#})")));
            false
        }
    };

    // 3. Co-inference on the simulated laser array.
    on(RunEvent::Stage("co-inference on the laser array"));
    let coinfer = coinfer_stage(&opts.model, &dir)?;
    on(RunEvent::Done("co-inference done".into()));

    // 4. Energy and latency; the neuron demo figures.
    on(RunEvent::Stage("laser neuron figures"));
    // One laser per layer-2 neuron: a wider Actor needs a larger array and more power.
    let lasers = actor.config.h2;
    let energy = dfbsa::EnergyModel::with_devices(lasers).report()?;
    crate::laser::demo(&crate::laser::DemoOptions::defaults_into(
        &dir.join("laser"),
    ))?;
    on(RunEvent::Done("laser figures done".into()));

    let summary = RunSummary {
        kind: "run".into(),
        model: opts.model.display().to_string(),
        seed: opts.seed,
        episodes: opts.episodes,
        arena: arena_eval,
        dynamic: dyn_eval,
        coinfer,
        energy: EnergyFigures {
            lasers,
            chip_power_mw: energy.chip_power_mw,
            array_power_w: energy.array_power_w,
            latency_ps: energy.latency_ps,
            energy_nj_per_inference: energy.energy_nj_per_inference,
        },
        wall_s: t0.elapsed().as_secs_f64(),
        paper: PaperFigures::default(),
    };
    write_atomic(
        &dir.join("summary.json"),
        crate::to_sorted_json_pretty(&summary)?.as_bytes(),
    )?;
    write_run_report(
        &dir,
        &summary,
        curves,
        &Provenance {
            command: opts.command.clone(),
            seed: opts.seed,
            wall_s: summary.wall_s,
        },
    )?;
    Ok(RunOutcome {
        dir,
        curves,
        summary,
    })
}

/// Reads a run folder's `summary.json`.
pub fn load_summary(path: &Path) -> Result<RunSummary> {
    let text =
        limits::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    serde_json::from_str(&text)
        .with_context(|| format!("{}: not a `photonav run` summary", path.display()))
}

fn pct(x: f64) -> String {
    format!("{:.1}%", 100.0 * x)
}
fn pct3(x: f64) -> String {
    format!("{:.3}%", 100.0 * x)
}
fn num(x: f64, digits: usize) -> String {
    format!("{x:.digits$}")
}

/// The short table of ours beside the paper's.
pub fn comparison_table(s: &RunSummary) -> String {
    let p = &s.paper;
    let task = |t: &str| {
        s.coinfer
            .get(t)
            .map_or("—".into(), |t| pct3(t.score.error_rate))
    };
    let energy_row = format!(
        "energy per inference (nJ; {} lasers, the paper's {})",
        s.energy.lasers,
        paper_lasers()
    );
    let rows = [
        (
            "navigation success (arena)",
            pct(s.arena.success_rate),
            pct(p.success_rate),
        ),
        (
            "average reward (arena)",
            num(s.arena.avg_reward, 2),
            num(p.avg_reward, 2),
        ),
        (
            "navigation success (moving obstacles)",
            pct(s.dynamic.success_rate),
            "—".into(),
        ),
        // The run's array is noiseless, a sharp threshold that agrees with software by
        // construction: a check of calibration and integrator, not a figure to set beside
        // the paper's lab measurement (that is `photonav coinfer --noise paper`).
        (
            "co-inference error, Task 1, noiseless array (consistency check)",
            task("task1"),
            "—".into(),
        ),
        (
            "co-inference error, Task 2, noiseless array (consistency check)",
            task("task2"),
            "—".into(),
        ),
        (
            energy_row.as_str(),
            num(s.energy.energy_nj_per_inference, 3),
            num(p.energy_nj_per_inference, 2),
        ),
        (
            "latency per inference (ps)",
            num(s.energy.latency_ps, 2),
            num(p.latency_ps, 2),
        ),
    ];
    let mut t = String::from("| quantity | photonav | paper |\n|---|---:|---:|\n");
    for (q, ours, paper) in rows {
        t.push_str(&format!("| {q} | {ours} | {paper} |\n"));
    }
    t
}

/// Writes the report of a run folder (`report.md`, `report.html`).
pub fn write_run_report(dir: &Path, s: &RunSummary, curves: bool, prov: &Provenance) -> Result<()> {
    let mut sections = vec![Section {
        title: "Ours beside the paper".into(),
        body: format!(
            "{}\nSuccess and reward over {} evaluation episodes of the bundled model (random start and goal, \
             seed {}); the paper's figures are mean ± std over the last 20% of its training epochs. \
             The paper's measured co-inference errors ({} in Task 1, {} in Task 2) compare with a noisy \
             array: `photonav coinfer --task task1 --noise paper`.",
            comparison_table(s),
            s.episodes,
            s.seed,
            pct3(s.paper.task1_error_rate),
            pct3(s.paper.task2_error_rate)
        ),
        figures: vec![],
    }];
    if curves {
        sections.push(Section {
            title: "Training".into(),
            body: "Average reward and success rate per evaluation epoch of the run that produced the bundled \
                   model; the shaded band is the last 20% of epochs, over which the summary is taken."
                .into(),
            figures: vec!["training-curves".into()],
        });
    }
    let ev = |e: &EvalSummary| {
        format!(
            "success {}, collision {}, timeout {}, average reward {}",
            pct(e.success_rate),
            pct(e.collision_rate),
            pct(e.timeout_rate),
            num(e.avg_reward, 2)
        )
    };
    sections.push(Section {
        title: "Navigation".into(),
        body: format!(
            "Arena: {}.\n\nMoving obstacles: {}.\n\nThe first four episodes of each:",
            ev(&s.arena),
            ev(&s.dynamic)
        ),
        figures: vec!["trajectories".into(), "trajectories-dynamic".into()],
    });
    let mut body = String::from(
        "| task | samples | mismatches | error rate | false positives | false negatives |\n|---|---:|---:|---:|---:|---:|\n",
    );
    let mut figs = Vec::new();
    for task in ["task1", "task2"] {
        if let Some(t) = s.coinfer.get(task) {
            let c = &t.score;
            body.push_str(&format!(
                "| {task} | {} | {} | {} | {} | {} |\n",
                c.samples,
                c.mismatches,
                pct3(c.error_rate),
                c.false_positives,
                c.false_negatives
            ));
            figs.extend(t.figures.iter().cloned());
        }
    }
    sections.push(Section {
        title: "Co-inference on the laser array".into(),
        body,
        figures: figs,
    });
    sections.push(Section {
        title: "Energy and latency".into(),
        body: format!(
            "Chip power {} mW, array {} W, latency {} ps per inference (1 / self-pulsation frequency), energy {} nJ \
             per inference. The paper compares Eyeriss (2083 ps/inf) and PopSAN (11.98 µJ/inf).",
            num(s.energy.chip_power_mw, 2),
            num(s.energy.array_power_w, 3),
            num(s.energy.latency_ps, 2),
            num(s.energy.energy_nj_per_inference, 3)
        ),
        figures: vec![],
    });
    sections.push(Section {
        title: "The laser neuron".into(),
        body: "The DFB-SA neuron of the array (Yamada model, Table 1): threshold, temporal integration, \
               refractory period, self-pulsation frequency against bias."
            .into(),
        figures: ["fig2e_threshold", "fig2f_integration", "fig2g_refractory", "frequency_vs_bias"]
            .iter()
            .map(|f| format!("laser/{f}"))
            .collect(),
    });
    report::write(dir, "photonav run", prov, &sections)
}

/// Noiseless co-inference of `model` on task1 and task2 into `dir/coinfer-taskN/`.
fn coinfer_stage(model: &Path, dir: &Path) -> Result<BTreeMap<String, TaskScore>> {
    let mut out = BTreeMap::new();
    for task in ["task1", "task2"] {
        let sub = format!("coinfer-{task}");
        let s = study(&CoinferOptions::noiseless(model, task, &dir.join(&sub)))?;
        let mut figures: Vec<String> = s.figures.iter().map(|f| format!("{sub}/{f}")).collect();
        figures.sort();
        out.insert(
            task.to_string(),
            TaskScore {
                score: s.score,
                figures,
                near_threshold: s.near_threshold,
            },
        );
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Run folders written before `lasers` was recorded all used the paper's 128 lasers, so
    /// `photonav report` reads them as 128; newer ones keep their own count.
    #[test]
    fn energy_figures_without_a_laser_count_are_the_papers_128() {
        let old = r#"{"chip_power_mw": 32.0731, "array_power_w": 4.1053568,
                      "latency_ps": 191.2046, "energy_nj_per_inference": 0.784963}"#;
        let e: EnergyFigures = serde_json::from_str(old).unwrap();
        assert_eq!(e.lasers, 128);
        let new = serde_json::to_string(&EnergyFigures { lasers: 256, ..e }).unwrap();
        let e: EnergyFigures = serde_json::from_str(&new).unwrap();
        assert_eq!(e.lasers, 256);
    }
}
