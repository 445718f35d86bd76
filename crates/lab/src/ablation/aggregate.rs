//! Aggregation of an ablation folder: per seed the mean ± std over the last 20% of epochs,
//! per setting across seeds, and the reports (`ablation.md`, `.csv`, figure).

use super::claims::{self, Interval, Judgement};
use super::{LOG_FILE, Plan, PlanSetting, RunState, grid::run_rel_dir, run_state};
use crate::figures::ablation::{AblationFigure, Curves};
use crate::runs::write_atomic;
use crate::train::{CONFIG_FILE, METRICS_FILE, MODEL_FILE, load_config};
use anyhow::{Context, Result};
use navsim::episode::EvalSummary;
use serde::{Deserialize, Serialize};
use std::fmt::Write;
use std::path::Path;
use td3::{EpochMetrics, tail_mean_std};

/// Markdown report.
pub const MD_FILE: &str = "ablation.md";
/// One row per setting.
pub const CSV_FILE: &str = "ablation.csv";
/// One row per finished run.
pub const SEEDS_CSV_FILE: &str = "ablation-seeds.csv";
/// Figure stem (`.png`, `.svg`).
pub const FIGURE_STEM: &str = "ablation";
/// Each finished run's evaluation of its final Actor (written by `collect`, kept).
pub const FINAL_EVAL_FILE: &str = "final-eval.json";
/// Success rate whose first epoch `collect` reports ("time to first reach 80%").
pub const REACH_SUCCESS: f64 = 0.8;

/// How `collect` evaluates each finished run's final Actor: `episodes` fresh episodes of the
/// run's scenario from `seed`, the same for every run (so settings meet the same episodes).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct FinalEvalSpec {
    /// Episodes.
    pub episodes: usize,
    /// Seed of the episodes.
    pub seed: u64,
}

impl Default for FinalEvalSpec {
    /// 100 episodes from seed 0 (issue 16's "100 fresh evaluation episodes").
    fn default() -> Self {
        FinalEvalSpec {
            episodes: 100,
            seed: 0,
        }
    }
}

/// `final-eval.json`: what was run and how it went.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FinalEval {
    /// Episodes and seed.
    pub spec: FinalEvalSpec,
    /// The scenario file evaluated (the run's training scenario).
    pub scenario: String,
    /// The outcome.
    pub summary: EvalSummary,
}

/// The final evaluation of the finished run in `dir`: read from its `final-eval.json` when
/// that holds `spec`; otherwise, when `announce` is given and the run has a
/// `model.safetensors`, announced, run (on the config's scenario) and written there;
/// otherwise `None`.
fn final_eval(
    dir: &Path,
    cfg: &td3::TrainConfig,
    spec: FinalEvalSpec,
    announce: Option<&dyn Fn()>,
) -> Result<Option<FinalEval>> {
    let path = dir.join(FINAL_EVAL_FILE);
    if let Ok(text) = limits::read_to_string(&path)
        && let Ok(found) = serde_json::from_str::<FinalEval>(&text)
        && found.spec == spec
    {
        return Ok(Some(found));
    }
    let Some(announce) = announce.filter(|_| dir.join(MODEL_FILE).is_file()) else {
        return Ok(None);
    };
    announce();
    let summary = crate::eval::evaluate_model(&crate::eval::EvalOptions {
        model: dir.join(MODEL_FILE),
        scenario: cfg.scenario.clone().into(),
        episodes: spec.episodes,
        seed: spec.seed,
        perturb: Default::default(),
    })
    .with_context(|| format!("final evaluation of {}", dir.display()))?;
    let found = FinalEval {
        spec,
        scenario: cfg.scenario.clone(),
        summary,
    };
    write_atomic(&path, serde_json::to_string_pretty(&found)?.as_bytes())?;
    Ok(Some(found))
}

/// Epochs in the tail window, exactly as [`tail_mean_std`] counts them.
pub fn tail_len(n: usize, fraction: f64) -> usize {
    ((n as f64 * fraction).ceil() as usize).clamp(1, n.max(1))
}

/// Mean and sample std (n − 1; 0 for one value) of all `values`.
fn mean_std(values: &[f64]) -> (f64, f64) {
    tail_mean_std(values, 1.0).unwrap_or((f64::NAN, f64::NAN))
}

/// A metric of one setting across its finished seeds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stat {
    /// Mean over seeds of each seed's last-20% mean.
    pub mean: f64,
    /// Sample std of all seeds' last-20% epochs taken together (the paper's ± is this over
    /// one run).
    pub pooled_std: f64,
    /// Sample std of the per-seed means (seed-to-seed spread; 0 with one seed).
    pub seed_std: f64,
}

/// [`Stat`] of one metric, given each seed's per-epoch values (`None` without seeds).
pub fn stat(per_seed: &[Vec<f64>], fraction: f64) -> Option<Stat> {
    let per_seed: Vec<&Vec<f64>> = per_seed.iter().filter(|v| !v.is_empty()).collect();
    if per_seed.is_empty() {
        return None;
    }
    let mut means = Vec::new();
    let mut pooled = Vec::new();
    for v in per_seed {
        means.push(tail_mean_std(v, fraction)?.0);
        pooled.extend_from_slice(&v[v.len() - tail_len(v.len(), fraction)..]);
    }
    Some(Stat {
        mean: means.iter().sum::<f64>() / means.len() as f64,
        pooled_std: mean_std(&pooled).1,
        seed_std: mean_std(&means).1,
    })
}

/// One finished run.
#[derive(Clone, Debug)]
pub struct SeedResult {
    /// Its seed.
    pub seed: u64,
    /// Its evaluation epochs.
    pub rows: Vec<EpochMetrics>,
    /// Fraction of final epochs summarised (its config's `summary_fraction`).
    pub fraction: f64,
    /// Its config's `learning_starts`: the epochs up to it are the warm-up, not a resume.
    pub learning_starts: u64,
    /// Its final Actor on fresh episodes, when evaluated.
    pub final_eval: Option<FinalEval>,
}

impl SeedResult {
    fn column(&self, f: fn(&EpochMetrics) -> f64) -> Vec<f64> {
        self.rows.iter().map(f).collect()
    }
    /// Last-fraction (mean, std) of the average reward.
    pub fn reward(&self) -> (f64, f64) {
        tail_mean_std(&self.column(|r| r.avg_reward), self.fraction).unwrap_or((f64::NAN, 0.0))
    }
    /// Last-fraction (mean, std) of the success rate.
    pub fn success(&self) -> (f64, f64) {
        tail_mean_std(&self.column(|r| r.success_rate), self.fraction).unwrap_or((f64::NAN, 0.0))
    }
    /// Wall-clock seconds of the run.
    pub fn wall_s(&self) -> f64 {
        self.rows.last().map_or(0.0, |r| r.wall_s)
    }
    /// The first epoch whose success rate reaches `threshold`: (env steps, wall seconds).
    pub fn first_reach(&self, threshold: f64) -> Option<(u64, f64)> {
        self.rows
            .iter()
            .find(|r| r.success_rate >= threshold)
            .map(|r| (r.env_steps, r.wall_s))
    }
    /// Layer-1 and layer-2 firing rates at the last epoch that trained (a refill epoch
    /// records none; see [`SeedResult::refills`]), else at the last epoch.
    pub fn firing(&self) -> (f64, f64) {
        self.rows
            .iter()
            .rev()
            .find(|r| !without_updates(r))
            .or(self.rows.last())
            .map_or((f64::NAN, f64::NAN), |r| (r.firing_l1, r.firing_l2))
    }
    /// How often the run was resumed without its replay buffer, read from its curve. Such
    /// a resume (every resume before replay files, 2026-12-25) starts with an empty buffer
    /// and refills it for `learning_starts` steps without an update (README, "What a crash
    /// can and cannot lose"), so each leaves a stretch of epochs without updates that ends
    /// past `learning_starts` (the warm-up's own epochs end at or before it). A lower bound
    /// when `learning_starts` is shorter than an epoch: such a refill epoch still trains.
    pub fn refills(&self) -> usize {
        let refill = |r: &EpochMetrics| without_updates(r) && r.env_steps > self.learning_starts;
        (0..self.rows.len())
            .filter(|&i| refill(&self.rows[i]) && (i == 0 || !refill(&self.rows[i - 1])))
            .count()
    }
}

/// True for an epoch without a single TD3 update: its loss and Q means are exactly 0 (no
/// update averages to exactly 0.0).
fn without_updates(r: &EpochMetrics) -> bool {
    r.critic_loss == 0.0 && r.actor_loss == 0.0 && r.mean_q == 0.0
}

/// One setting's finished seeds and their aggregate.
#[derive(Clone, Debug)]
pub struct SettingResult {
    /// The setting.
    pub setting: PlanSetting,
    /// Seeds in the plan.
    pub seeds_total: usize,
    /// Finished seeds.
    pub seeds: Vec<SeedResult>,
    /// Average reward across seeds.
    pub reward: Option<Stat>,
    /// Success rate (fraction) across seeds.
    pub success: Option<Stat>,
}

/// A setting's per-seed values of one metric, their mean and its bootstrap interval.
#[derive(Clone, Debug, PartialEq)]
pub struct SeedValues {
    /// One value per seed that has it.
    pub values: Vec<f64>,
    /// Their mean (NaN without values).
    pub mean: f64,
    /// The 95% bootstrap interval of the mean ([`claims::MIN_SEEDS`] seeds or more).
    pub interval: Option<Interval>,
}

impl SeedValues {
    fn of(values: Vec<f64>) -> SeedValues {
        let mean = if values.is_empty() {
            f64::NAN
        } else {
            values.iter().sum::<f64>() / values.len() as f64
        };
        SeedValues {
            interval: claims::mean_interval(&values),
            mean,
            values,
        }
    }
}

/// The metrics that claims are judged on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Metric {
    /// Success over the last 20% of epochs (the paper's metric).
    TailSuccess,
    /// Average reward over the last 20% of epochs.
    TailReward,
    /// Success of the final Actor on the fresh episodes.
    FinalSuccess,
    /// Average reward of the final Actor on the fresh episodes.
    FinalReward,
}

impl SettingResult {
    /// Aggregates the finished seeds of a setting.
    pub fn new(setting: PlanSetting, seeds_total: usize, seeds: Vec<SeedResult>) -> Self {
        let fraction = seeds.first().map_or(0.2, |s| s.fraction);
        let col = |f: fn(&EpochMetrics) -> f64| -> Vec<Vec<f64>> {
            seeds.iter().map(|s| s.column(f)).collect()
        };
        SettingResult {
            reward: stat(&col(|r| r.avg_reward), fraction),
            success: stat(&col(|r| r.success_rate), fraction),
            setting,
            seeds_total,
            seeds,
        }
    }

    /// The per-seed values of `metric` (seeds without a final evaluation are left out of
    /// the final-Actor metrics).
    pub fn values(&self, metric: Metric) -> SeedValues {
        let v = self
            .seeds
            .iter()
            .filter_map(|s| match metric {
                Metric::TailSuccess => Some(s.success().0),
                Metric::TailReward => Some(s.reward().0),
                Metric::FinalSuccess => s.final_eval.as_ref().map(|f| f.summary.success_rate),
                Metric::FinalReward => s.final_eval.as_ref().map(|f| f.summary.avg_reward),
            })
            .collect();
        SeedValues::of(v)
    }

    /// Seeds whose success first reached [`REACH_SUCCESS`], and their mean env steps and
    /// wall seconds to that epoch.
    pub fn reach(&self) -> (usize, f64, f64) {
        let hits: Vec<(u64, f64)> = self
            .seeds
            .iter()
            .filter_map(|s| s.first_reach(REACH_SUCCESS))
            .collect();
        let n = hits.len();
        if n == 0 {
            return (0, f64::NAN, f64::NAN);
        }
        let steps = hits.iter().map(|h| h.0 as f64).sum::<f64>() / n as f64;
        let wall = hits.iter().map(|h| h.1).sum::<f64>() / n as f64;
        (n, steps, wall)
    }

    /// Mean layer-1 and layer-2 firing rates at the seeds' last epochs.
    pub fn firing(&self) -> (f64, f64) {
        let n = self.seeds.len() as f64;
        let (a, b) = self
            .seeds
            .iter()
            .map(SeedResult::firing)
            .fold((0.0, 0.0), |(a, b), (x, y)| (a + x, b + y));
        if n == 0.0 {
            (f64::NAN, f64::NAN)
        } else {
            (a / n, b / n)
        }
    }

    /// The cells `ablation.csv` has after `wall_s`.
    fn extra_cells(&self) -> Vec<String> {
        let ci = |v: &SeedValues| match v.interval {
            Some(i) => [num(i.lo), num(i.hi)],
            None => [String::new(), String::new()],
        };
        let (ts, tr) = (
            self.values(Metric::TailSuccess),
            self.values(Metric::TailReward),
        );
        let (fs, fr) = (
            self.values(Metric::FinalSuccess),
            self.values(Metric::FinalReward),
        );
        let (reached, steps, _) = self.reach();
        let (l1, l2) = self.firing();
        let mut c = Vec::new();
        c.extend(ci(&ts));
        c.extend(ci(&tr));
        c.push(fs.values.len().to_string());
        c.push(num(fs.mean));
        c.extend(ci(&fs));
        c.push(num(fr.mean));
        c.extend(ci(&fr));
        c.extend([reached.to_string(), num(steps), num(l1), num(l2)]);
        c
    }

    /// Per-epoch mean and std across seeds (over the epochs every seed has).
    pub fn curves(&self) -> Curves {
        let n = self.seeds.iter().map(|s| s.rows.len()).min().unwrap_or(0);
        let mut c = Curves {
            label: format!("{} ({} seeds)", self.setting.label, self.seeds.len()),
            ..Curves::default()
        };
        for k in 0..n {
            let at = |f: fn(&EpochMetrics) -> f64| -> Vec<f64> {
                self.seeds.iter().map(|s| f(&s.rows[k])).collect()
            };
            c.steps.push(self.seeds[0].rows[k].env_steps as f64);
            let (m, s) = mean_std(&at(|r| r.avg_reward));
            c.reward.push((m, s));
            let (m, s) = mean_std(&at(|r| r.success_rate));
            c.success.push((m, s));
        }
        c
    }
}

/// Everything `collect` found in an ablation folder.
#[derive(Clone, Debug)]
pub struct Report {
    /// The plan.
    pub plan: Plan,
    /// One per setting, in grid order.
    pub settings: Vec<SettingResult>,
    /// Runs not finished: `setting/seed-s` and what state they are in.
    pub unfinished: Vec<(String, String)>,
    /// The final evaluations asked for.
    pub final_spec: FinalEvalSpec,
}

/// Reads every run of the ablation folder `out` (only finished runs are aggregated), with
/// their final evaluations where `final-eval.json` holds them. [`collect_evaluating`] also
/// runs the missing ones.
pub fn collect(out: &Path) -> Result<Report> {
    collect_evaluating(out, FinalEvalSpec::default(), false, &|_| {})
}

/// [`collect`], evaluating (when `evaluate`) every finished run's final Actor as `spec` says
/// unless its `final-eval.json` already holds that; `on_eval` hears of each evaluation
/// before it runs.
pub fn collect_evaluating(
    out: &Path,
    spec: FinalEvalSpec,
    evaluate: bool,
    on_eval: &dyn Fn(&str),
) -> Result<Report> {
    let plan = Plan::load(out)?;
    let mut settings = Vec::new();
    let mut unfinished = Vec::new();
    for s in &plan.settings {
        let mut seeds = Vec::new();
        for &seed in &plan.seeds {
            let rel = run_rel_dir(&s.name, seed);
            let dir = out.join(&rel);
            let id = rel.display().to_string();
            let Ok(cfg) = load_config(&dir.join(CONFIG_FILE)) else {
                unfinished.push((id, "not prepared (no config.toml)".into()));
                continue;
            };
            match run_state(&dir, cfg.total_steps) {
                RunState::Finished => {
                    let announce = || on_eval(&id);
                    let final_eval =
                        final_eval(&dir, &cfg, spec, evaluate.then_some(&announce as &dyn Fn()))?;
                    seeds.push(SeedResult {
                        seed,
                        rows: crate::metrics_csv::read(&dir.join(METRICS_FILE))?,
                        fraction: cfg.summary_fraction,
                        learning_starts: cfg.learning_starts,
                        final_eval,
                    })
                }
                RunState::Started => {
                    let rows = crate::metrics_csv::read(&dir.join(METRICS_FILE))?;
                    let at = rows.last().map_or(0, |r| r.env_steps);
                    unfinished.push((id, format!("started: {at} of {} steps", cfg.total_steps)));
                }
                RunState::New => {
                    let how = if dir.join(LOG_FILE).exists() {
                        format!("no epoch yet (see {LOG_FILE})")
                    } else {
                        "not started".into()
                    };
                    unfinished.push((id, how));
                }
            }
        }
        settings.push(SettingResult::new(s.clone(), plan.seeds.len(), seeds));
    }
    Ok(Report {
        plan,
        settings,
        unfinished,
        final_spec: spec,
    })
}

/// `42 s`, `12.5 min` or `3.2 h`.
fn duration(secs: f64) -> String {
    if secs < 120.0 {
        format!("{secs:.0} s")
    } else if secs < 7200.0 {
        format!("{:.1} min", secs / 60.0)
    } else {
        format!("{:.1} h", secs / 3600.0)
    }
}

fn num(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        String::new()
    }
}

fn pm(mean: f64, std: f64, percent: bool) -> String {
    if percent {
        format!("{:.1}% ± {:.1}%", 100.0 * mean, 100.0 * std)
    } else {
        format!("{mean:.2} ± {std:.2}")
    }
}

fn ours(s: Option<Stat>, percent: bool) -> String {
    match s {
        None => "—".into(),
        Some(s) => {
            let spread = if percent {
                format!("{:.1}%", 100.0 * s.seed_std)
            } else {
                format!("{:.2}", s.seed_std)
            };
            format!("{} (seeds ± {spread})", pm(s.mean, s.pooled_std, percent))
        }
    }
}

/// `m [lo, hi]` with `percent` (success) or two decimals (reward); `—` without values.
fn with_interval(v: &SeedValues, percent: bool) -> String {
    if v.values.is_empty() {
        return "—".into();
    }
    let f = |x: f64| {
        if percent {
            format!("{:.1}%", 100.0 * x)
        } else {
            format!("{x:.2}")
        }
    };
    match v.interval {
        Some(i) => format!("{} [{}, {}]", f(v.mean), f(i.lo), f(i.hi)),
        None if v.values.len() == 1 => format!("{} (one seed)", f(v.mean)),
        None => format!(
            "{} ({} seeds, too few for an interval)",
            f(v.mean),
            v.values.len()
        ),
    }
}

/// How a report is laid out: as its own page (`ablation.md` in the grid folder) or as a
/// section of a page that holds several grids.
struct Layout {
    /// The report's heading.
    title: String,
    /// Its heading level (1 = `#`); its sections are one level below.
    level: usize,
    /// Prefix of links to the grid folder's files (`""` inside it).
    base: String,
    /// List each unfinished run's state (a page lists only the missing seeds).
    run_states: bool,
}

impl Layout {
    fn h2(&self) -> String {
        "#".repeat(self.level + 1)
    }
}

/// A final-Actor cell: [`with_interval`], and how many of the finished seeds it covers when
/// some lack a final evaluation (their model was not kept).
fn final_cell(r: &SettingResult, metric: Metric, percent: bool) -> String {
    let v = r.values(metric);
    let cell = with_interval(&v, percent);
    if v.values.len() == r.seeds.len() {
        cell
    } else {
        format!("{cell} ({} of {} seeds)", v.values.len(), r.seeds.len())
    }
}

/// One page holding several grids' reports, each a section: the grids in `reports`
/// (folder, report), the page at `page` (links to each folder's files are made relative to
/// the page's folder), the command that regenerates it, and a hand-written `preface`
/// (markdown placed under the title: what the grids are for, what the numbers say).
pub fn page_markdown(
    reports: &[(&Path, &Report)],
    page: &Path,
    command: &str,
    preface: &str,
) -> String {
    let here = page.parent().unwrap_or(Path::new(""));
    let mut s = String::new();
    let _ = writeln!(s, "# The paper's Table 2, rerun\n");
    if !preface.trim().is_empty() {
        let _ = writeln!(s, "{}\n", preface.trim_end());
    }
    let _ = writeln!(
        s,
        "## The grids\n\nThis page is generated from the committed per-run files by\n\n    {command}\n\nEach grid's folder \
         holds its runs (`config.toml`, `metrics.csv`, `summary.json`, `{FINAL_EVAL_FILE}`), its \
         own `{MD_FILE}`, `{CSV_FILE}`, `{SEEDS_CSV_FILE}` and figure.\n"
    );
    for (dir, report) in reports {
        let rel = dir.strip_prefix(here).unwrap_or(dir);
        let base = format!("{}/", rel.display());
        let _ = writeln!(
            s,
            "- [`{}`]({base}{MD_FILE}): grid `{}`",
            rel.display(),
            report.plan.grid
        );
    }
    let _ = writeln!(s);
    for (dir, report) in reports {
        let rel = dir.strip_prefix(here).unwrap_or(dir);
        s.push_str(&report.markdown_with(&Layout {
            title: format!(
                "Grid `{}` ([`{}/`]({}/))",
                report.plan.grid,
                rel.display(),
                rel.display()
            ),
            level: 2,
            base: format!("{}/", rel.display()),
            run_states: false,
        }));
        s.push('\n');
    }
    s
}

impl Report {
    /// The setting named `name`.
    pub fn setting(&self, name: &str) -> Option<&SettingResult> {
        self.settings.iter().find(|r| r.setting.name == name)
    }

    /// Every claim of the plan judged on `metric`.
    pub fn judgements(&self, metric: Metric) -> Vec<Judgement> {
        let values: Vec<(String, Vec<f64>)> = self
            .settings
            .iter()
            .map(|r| (r.setting.name.clone(), r.values(metric).values))
            .collect();
        self.plan
            .claims
            .iter()
            .map(|c| {
                claims::judge(c, |name| {
                    values
                        .iter()
                        .find(|(n, _)| n == name)
                        .map(|(_, v)| v.as_slice())
                })
            })
            .collect()
    }

    /// Pairs of settings for which the paper reports identical numbers (all four).
    pub fn duplicated_paper_rows(&self) -> Vec<(&str, &str)> {
        let mut out = Vec::new();
        for (i, a) in self.settings.iter().enumerate() {
            for b in &self.settings[i + 1..] {
                if let (Some(pa), Some(pb)) = (&a.setting.paper, &b.setting.paper)
                    && pa == pb
                {
                    out.push((a.setting.label.as_str(), b.setting.label.as_str()));
                }
            }
        }
        out
    }

    /// The markdown sections on intervals, speed, claims and the paper's table.
    fn markdown_analysis(&self, s: &mut String, l: &Layout) {
        let n = self.final_spec.episodes;
        let _ = writeln!(s, "{} Intervals, speed and firing\n", l.h2());
        let _ = writeln!(
            s,
            "Brackets: 95% percentile-bootstrap interval of the mean over seeds ({} \
             resamples, fixed seed; {} seeds at least: with two, it would only be their \
             range). \"Final Actor\": each run's \
             `model.safetensors` on {n} fresh episodes of its scenario from seed {} (the same \
             episodes for every run; `{FINAL_EVAL_FILE}` in each run folder). \"First at 80%\": \
             the first evaluation epoch with success ≥ 80%, averaged over the seeds that \
             reached it.\n",
            claims::RESAMPLES,
            claims::MIN_SEEDS,
            self.final_spec.seed
        );
        let _ = writeln!(
            s,
            "| Setting | Success, last 20% | Reward, last 20% | Final Actor: success | Final Actor: reward | First at 80% | Firing L1 / L2 |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|---|");
        for r in &self.settings {
            let (reached, steps, wall) = r.reach();
            let reach = if r.seeds.is_empty() {
                "—".to_string()
            } else if reached == 0 {
                format!("never (0 of {})", r.seeds.len())
            } else {
                format!(
                    "{}k steps, {:.1} min ({reached} of {} seeds)",
                    (steps / 1000.0).round(),
                    wall / 60.0,
                    r.seeds.len()
                )
            };
            let (l1, l2) = r.firing();
            let firing = if l1.is_finite() && l2.is_finite() {
                format!("{l1:.2} / {l2:.2}")
            } else {
                "—".to_string()
            };
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {reach} | {firing} |",
                r.setting.label,
                with_interval(&r.values(Metric::TailSuccess), true),
                with_interval(&r.values(Metric::TailReward), false),
                final_cell(r, Metric::FinalSuccess, true),
                final_cell(r, Metric::FinalReward, false),
            );
        }
        if !self.plan.claims.is_empty() {
            self.markdown_claims(s, l);
        }
        let dups = self.duplicated_paper_rows();
        if !dups.is_empty() {
            let _ = writeln!(s, "\n{} The paper's table\n", l.h2());
            for (a, b) in dups {
                let _ = writeln!(
                    s,
                    "- The paper reports the same four numbers (reward mean and std, success \
                     mean and std) for **{a}** and **{b}**, which are different trainings: two \
                     independent runs agreeing to every digit is implausible, so one row was \
                     probably not measured on its own. Here each is trained and reported on its \
                     own."
                );
            }
        }
        let _ = writeln!(s);
    }

    /// Finished runs, and runs in the plan.
    fn run_counts(&self) -> (usize, usize) {
        let finished = self.settings.iter().map(|r| r.seeds.len()).sum();
        let total = self.settings.iter().map(|r| r.seeds_total).sum();
        (finished, total)
    }

    /// The claims section: each claim's verdicts and the differences behind them.
    fn markdown_claims(&self, s: &mut String, l: &Layout) {
        let _ = writeln!(s, "\n{} The paper's claims\n", l.h2());
        let _ = writeln!(
            s,
            "Judged on success (the paper's metric, then the final Actor): a claim **holds** \
             when every difference's 95% interval lies on its side (above 0 for \"beats\", \
             inside ± the margin for \"equal\"), **does not hold** when one lies on the other \
             side (below 0; away from 0 for \"equal\"), and **cannot be decided** otherwise.\n"
        );
        let (finished, total) = self.run_counts();
        if finished < total {
            // A verdict on part of the seeds can move either way as the rest arrive.
            let _ = writeln!(
                s,
                "**Interim: {finished} of {total} runs finished.** These verdicts can still \
                 change as the other runs arrive.\n"
            );
        }
        let tail = self.judgements(Metric::TailSuccess);
        let fin = self.judgements(Metric::FinalSuccess);
        let label = |name: &str| {
            self.setting(name)
                .map_or(name.to_string(), |r| r.setting.label.clone())
        };
        let show = |x: &claims::Comparison| match x.interval {
            Some(i) => format!(
                "{:+.1} points [{:+.1}, {:+.1}]",
                100.0 * x.difference,
                100.0 * i.lo,
                100.0 * i.hi
            ),
            None if x.difference.is_finite() => {
                format!("{:+.1} points (too few seeds)", 100.0 * x.difference)
            }
            None => "no seeds".to_string(),
        };
        for ((c, t), f) in self.plan.claims.iter().zip(&tail).zip(&fin) {
            let margin = c.margin.map_or(String::new(), |m| {
                format!(" (margin ±{:.0} points)", 100.0 * m)
            });
            let _ = writeln!(
                s,
                "- **{}**{margin}: {} on the paper's metric; {} on the final Actor.",
                c.text,
                t.verdict.words(),
                f.verdict.words()
            );
            for (ct, cf) in t.comparisons.iter().zip(&f.comparisons) {
                let _ = writeln!(
                    s,
                    "  - {} − {}: {} (paper's metric), {} (final Actor)",
                    label(&ct.a),
                    label(&ct.b),
                    show(ct),
                    show(cf)
                );
            }
        }
    }

    /// `ablation.csv`: one row per setting (success as a fraction; empty = no finished seed).
    pub fn csv(&self) -> String {
        let mut s = String::from(
            "setting,label,seeds_finished,seeds_total,tail_epochs,reward_mean,reward_pooled_std,\
             reward_seed_std,success_mean,success_pooled_std,success_seed_std,paper_reward_mean,\
             paper_reward_std,paper_success_mean,paper_success_std,wall_s,success_ci_lo,\
             success_ci_hi,reward_ci_lo,reward_ci_hi,final_seeds,final_success_mean,\
             final_success_ci_lo,final_success_ci_hi,final_reward_mean,final_reward_ci_lo,\
             final_reward_ci_hi,reach80_seeds,reach80_env_steps_mean,firing_l1_mean,\
             firing_l2_mean\n",
        );
        for r in &self.settings {
            let st = |x: Option<Stat>| match x {
                None => [f64::NAN; 3],
                Some(x) => [x.mean, x.pooled_std, x.seed_std],
            };
            let p = r.setting.paper.as_ref().map_or([f64::NAN; 4], |p| {
                [
                    p.avg_reward,
                    p.avg_reward_std,
                    p.success_rate,
                    p.success_rate_std,
                ]
            });
            let tail: usize = r
                .seeds
                .iter()
                .map(|s| tail_len(s.rows.len(), s.fraction))
                .sum();
            let wall: f64 = r.seeds.iter().map(SeedResult::wall_s).sum();
            let cells: Vec<String> = [
                r.setting.name.clone(),
                format!("\"{}\"", r.setting.label.replace('"', "\"\"")),
                r.seeds.len().to_string(),
                r.seeds_total.to_string(),
                tail.to_string(),
            ]
            .into_iter()
            .chain(st(r.reward).into_iter().map(num))
            .chain(st(r.success).into_iter().map(num))
            .chain(p.into_iter().map(num))
            .chain([num(wall)])
            .chain(r.extra_cells())
            .collect();
            s.push_str(&cells.join(","));
            s.push('\n');
        }
        s
    }

    /// `ablation-seeds.csv`: one row per finished run.
    pub fn seeds_csv(&self) -> String {
        let mut s = String::from(
            "setting,seed,epochs,tail_epochs,env_steps,wall_s,reward_mean,reward_std,success_mean,\
             success_std,final_success,final_reward,reach80_env_steps,firing_l1,firing_l2,refills\n",
        );
        for r in &self.settings {
            for x in &r.seeds {
                let (rm, rs) = x.reward();
                let (sm, ss) = x.success();
                let fe = x.final_eval.as_ref().map(|f| f.summary);
                let (l1, l2) = x.firing();
                let _ = writeln!(
                    s,
                    "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                    r.setting.name,
                    x.seed,
                    x.rows.len(),
                    tail_len(x.rows.len(), x.fraction),
                    x.rows.last().map_or(0, |r| r.env_steps),
                    num(x.wall_s()),
                    num(rm),
                    num(rs),
                    num(sm),
                    num(ss),
                    fe.map_or(String::new(), |f| num(f.success_rate)),
                    fe.map_or(String::new(), |f| num(f.avg_reward)),
                    x.first_reach(REACH_SUCCESS)
                        .map_or(String::new(), |(n, _)| n.to_string()),
                    num(l1),
                    num(l2),
                    x.refills()
                );
            }
        }
        s
    }

    /// `ablation.md`: our table beside the paper's, per-seed numbers, unfinished runs.
    pub fn markdown(&self, out: &Path) -> String {
        self.markdown_with(&Layout {
            title: format!("Ablation: {}", out.display()),
            level: 1,
            base: String::new(),
            run_states: true,
        })
    }

    /// The report laid out as `l` says (its own page, or a section of a page).
    fn markdown_with(&self, l: &Layout) -> String {
        let mut s = String::new();
        let (finished, total) = self.run_counts();
        let wall: f64 = self
            .settings
            .iter()
            .flat_map(|r| r.seeds.iter().map(SeedResult::wall_s))
            .sum();
        let fractions: Vec<f64> = self
            .settings
            .iter()
            .flat_map(|r| r.seeds.iter().map(|s| s.fraction))
            .collect();
        let fraction = fractions.first().copied().unwrap_or(0.2);
        let _ = writeln!(s, "{} {}\n", "#".repeat(l.level), l.title);
        let _ = writeln!(
            s,
            "Grid `{}`, seeds {:?}: {finished} of {total} runs finished, {} of training wall \
             time in all (summed over the finished runs).\n",
            self.plan.grid,
            self.plan.seeds,
            duration(wall)
        );
        let _ = writeln!(
            s,
            "| Setting | Changes | Seeds | Avg reward (ours) | Success rate (ours) | Avg reward (paper) | Success rate (paper) |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|---|");
        for r in &self.settings {
            let (pr, ps) = match &r.setting.paper {
                Some(p) => (
                    pm(p.avg_reward, p.avg_reward_std, false),
                    pm(p.success_rate, p.success_rate_std, true),
                ),
                None => ("—".into(), "—".into()),
            };
            let _ = writeln!(
                s,
                "| {} | {} | {}/{} | {} | {} | {pr} | {ps} |",
                r.setting.label,
                r.setting.changes.join(", ").replace('|', "\\|"),
                r.seeds.len(),
                r.seeds_total,
                ours(r.reward, false),
                ours(r.success, true),
            );
        }
        let _ = writeln!(
            s,
            "\nHow to read \"ours\", `m ± p (seeds ± s)`: for each finished seed take the mean \
             over its last {:.0}% of evaluation epochs (ceil({fraction} × epochs), at least one); \
             **m** is the mean of those per-seed means; **p** is the sample std (n − 1) of all \
             seeds' last-{:.0}% epochs pooled together — the analogue of the paper's ±, which is \
             over the last 20% of one run's epochs; **s** is the sample std of the per-seed \
             means, the seed-to-seed spread (0 with one seed). In `{CSV_FILE}` these are \
             `*_mean`, `*_pooled_std`, `*_seed_std` (success as a fraction). Paper: Table 2 of \
             the paper, as given in the grid file.\n",
            100.0 * fraction,
            100.0 * fraction
        );
        if fractions.iter().any(|&f| f != fraction) {
            let _ = writeln!(
                s,
                "Note: the runs' `summary_fraction` differs between runs; each seed uses its own.\n"
            );
        }
        let _ = writeln!(
            s,
            "![Curves per setting, mean ± std across seeds]({}{FIGURE_STEM}.png)\n",
            l.base
        );
        self.markdown_analysis(&mut s, l);
        let _ = writeln!(s, "{} Per seed\n", l.h2());
        let resumed = self
            .settings
            .iter()
            .flat_map(|r| &r.seeds)
            .filter(|x| x.refills() > 0)
            .count();
        let runs: usize = self.settings.iter().map(|r| r.seeds.len()).sum();
        let _ = writeln!(
            s,
            "\"Refills\": how often a run was resumed without its replay buffer, counted from \
             its curve. Such a resume (every resume before the buffer was saved with the \
             checkpoint, 2026-12-25) started with an empty buffer and refilled it for \
             `learning_starts` steps without an update: one epoch here, with zero losses in \
             `metrics.csv`. {resumed} of {runs} runs were resumed that way.\n"
        );
        let _ = writeln!(
            s,
            "| Setting | Seed | Epochs | Env steps | Wall (min) | Refills | Avg reward | Success rate |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
        for r in &self.settings {
            for x in &r.seeds {
                let (rm, rs) = x.reward();
                let (sm, ss) = x.success();
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | {} | {:.1} | {} | {} | {} |",
                    r.setting.label,
                    x.seed,
                    x.rows.len(),
                    x.rows.last().map_or(0, |r| r.env_steps),
                    x.wall_s() / 60.0,
                    x.refills(),
                    pm(rm, rs, false),
                    pm(sm, ss, true)
                );
            }
        }
        if !self.unfinished.is_empty() {
            let _ = writeln!(s, "\n{} Not finished (not in the numbers above)\n", l.h2());
            if l.run_states {
                for (id, how) in &self.unfinished {
                    let _ = writeln!(s, "- `{id}`: {how}");
                }
            } else {
                // Only what the finished runs imply, so the page depends on nothing but the
                // committed files (a run in progress elsewhere does not change it).
                for r in &self.settings {
                    let done: Vec<u64> = r.seeds.iter().map(|x| x.seed).collect();
                    let left: Vec<String> = self
                        .plan
                        .seeds
                        .iter()
                        .filter(|x| !done.contains(x))
                        .map(u64::to_string)
                        .collect();
                    if !left.is_empty() {
                        let word = if left.len() == 1 { "seed" } else { "seeds" };
                        let _ = writeln!(s, "- {}: {word} {}", r.setting.label, left.join(", "));
                    }
                }
            }
        }
        s
    }

    /// Writes `ablation.md`, `ablation.csv`, `ablation-seeds.csv` and the figure into `out`.
    pub fn write(&self, out: &Path) -> Result<()> {
        write_atomic(&out.join(MD_FILE), self.markdown(out).as_bytes())?;
        write_atomic(&out.join(CSV_FILE), self.csv().as_bytes())?;
        write_atomic(&out.join(SEEDS_CSV_FILE), self.seeds_csv().as_bytes())?;
        let fig = AblationFigure {
            title: format!("Ablation {}: mean ± std across seeds", out.display()),
            settings: self.settings.iter().map(SettingResult::curves).collect(),
        };
        crate::figures::save(&fig, &out.join(FIGURE_STEM))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The command that regenerates `docs/results/ablation.md` (also on the page).
    const PAGE_COMMAND: &str = "photonav ablate collect docs/results/table2-200k \
                                docs/results/table2-200k-clamp --page docs/results/ablation.md \
                                --preface docs/results/ablation-preface.md";

    #[test]
    fn the_committed_ablation_page_is_what_collect_writes_from_the_committed_runs() {
        let root = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
        let dirs = ["docs/results/table2-200k", "docs/results/table2-200k-clamp"];
        let reports: Vec<Report> = dirs
            .iter()
            .map(|d| collect(&root.join(d)).unwrap())
            .collect();
        // Every committed finished run counts (seed 0 of each unclamped setting is the
        // pilot's; seeds 0–3 of the clamp grid's constrained row are history-200k's).
        let finished: usize = reports
            .iter()
            .flat_map(|r| &r.settings)
            .map(|s| s.seeds.len())
            .sum();
        assert!(finished >= 10, "{finished}");
        let pairs: Vec<(&Path, &Report)> = dirs.iter().map(Path::new).zip(&reports).collect();
        let preface =
            std::fs::read_to_string(root.join("docs/results/ablation-preface.md")).unwrap();
        let want = page_markdown(
            &pairs,
            Path::new("docs/results/ablation.md"),
            PAGE_COMMAND,
            &preface,
        );
        let have = std::fs::read_to_string(root.join("docs/results/ablation.md")).unwrap();
        assert!(
            have == want,
            "docs/results/ablation.md is stale; regenerate it with `{PAGE_COMMAND}`"
        );
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    /// An epoch that trained (losses set, firing `l1`) or, with `l1` = 0, one without a
    /// single update, as a refill after a resume writes it.
    fn epoch(n: u64, l1: f64) -> EpochMetrics {
        let trained = l1 > 0.0;
        EpochMetrics {
            epoch: n,
            env_steps: 5000 * n,
            critic_loss: if trained { 120.0 } else { 0.0 },
            actor_loss: if trained { -3.5 } else { 0.0 },
            mean_q: if trained { 2.0 } else { 0.0 },
            firing_l1: l1,
            firing_l2: l1 / 2.0,
            ..EpochMetrics::default()
        }
    }

    #[test]
    fn refills_are_the_stretches_without_updates_after_the_warm_up() {
        let run = |l1: &[f64]| SeedResult {
            seed: 0,
            rows: (1..).zip(l1).map(|(n, &f)| epoch(n, f)).collect(),
            fraction: 0.2,
            learning_starts: 5000,
            final_eval: None,
        };
        // Epochs of 5000 steps, learning_starts 5000: the warm-up epoch, two trained, a
        // refill (a resume), one trained, two refill epochs in a row, one trained. Two
        // resumes back to back read the same as one, so this counts as two.
        let r = run(&[0.0, 0.3, 0.4, 0.0, 0.5, 0.0, 0.0, 0.6]);
        assert_eq!(
            r.refills(),
            2,
            "two stretches; back-to-back refills read as one"
        );
        assert_eq!(r.firing(), (0.6, 0.3));
        // Never stopped.
        assert_eq!(run(&[0.0, 0.3, 0.4]).refills(), 0);
        // Resumed right after the warm-up epoch: epoch 2 (10k steps) is a refill.
        assert_eq!(run(&[0.0, 0.0, 0.3]).refills(), 1);
        // Resumed just before the last epoch: firing from the last epoch that trained.
        let r = run(&[0.0, 0.3, 0.4, 0.0]);
        assert_eq!(r.refills(), 1);
        assert_eq!(r.firing(), (0.4, 0.2));
        // With a warm-up of two epochs, both are the warm-up.
        let long = SeedResult {
            learning_starts: 10_000,
            ..run(&[0.0, 0.0, 0.3])
        };
        assert_eq!(long.refills(), 0);
        assert_eq!(run(&[]).refills(), 0);
        assert_eq!(run(&[0.0]).firing(), (0.0, 0.0));
        assert!(run(&[]).firing().0.is_nan());
    }

    #[test]
    fn claims_on_an_unfinished_grid_are_marked_interim() {
        let setting = |name: &str| PlanSetting {
            name: name.into(),
            label: name.into(),
            changes: Vec::new(),
            paper: None,
        };
        let seed = |seed: u64| SeedResult {
            seed,
            rows: vec![epoch(1, 0.3)],
            fraction: 0.2,
            learning_starts: 5000,
            final_eval: None,
        };
        let report = |b_seeds: u64| Report {
            plan: Plan {
                grid: "g.toml".into(),
                seeds: vec![0, 1],
                settings: vec![setting("a"), setting("b")],
                claims: vec![claims::Claim {
                    text: "a equals b".into(),
                    best: None,
                    over: Vec::new(),
                    same: vec!["a".into(), "b".into()],
                    margin: Some(0.05),
                }],
            },
            settings: vec![
                SettingResult::new(setting("a"), 2, (0..2).map(seed).collect()),
                SettingResult::new(setting("b"), 2, (0..b_seeds).map(seed).collect()),
            ],
            unfinished: Vec::new(),
            final_spec: FinalEvalSpec::default(),
        };
        let md = |r: Report| r.markdown(Path::new("abl"));
        // Three of four runs: the verdicts are flagged as able to change.
        assert!(
            md(report(1)).contains("**Interim: 3 of 4 runs finished.**"),
            "{}",
            md(report(1))
        );
        // All four: no flag.
        let done = md(report(2));
        assert!(
            done.contains("a equals b") && !done.contains("Interim"),
            "{done}"
        );
    }

    #[test]
    fn last_20_percent_per_seed_then_across_seeds() {
        // Seed A: 10 epochs → tail 2 = [0.4, 0.6]: mean 0.5. Seed B: 5 epochs → tail
        // ceil(1.0) = 1 = [0.2]: mean 0.2. Mean of means 0.35; pooled [0.4, 0.6, 0.2]:
        // mean 0.4, var (0 + 0.04 + 0.04)/2 → std 0.2; seeds [0.5, 0.2]: var 0.045.
        let a = vec![0.9, 0.9, 0.9, 0.9, 0.9, 0.9, 0.9, 0.9, 0.4, 0.6];
        let b = vec![1.0, 1.0, 1.0, 1.0, 0.2];
        let s = stat(&[a, b], 0.2).unwrap();
        assert!(close(s.mean, 0.35), "{s:?}");
        assert!(close(s.pooled_std, 0.2), "{s:?}");
        assert!(close(s.seed_std, 0.045f64.sqrt()), "{s:?}");
        // One seed: no spread; no seed: nothing.
        let one = stat(&[vec![1.0, 3.0]], 1.0).unwrap();
        assert_eq!((one.mean, one.seed_std), (2.0, 0.0));
        assert!(close(one.pooled_std, 2f64.sqrt()));
        assert_eq!(stat(&[], 0.2), None);
        assert_eq!(
            (tail_len(10, 0.2), tail_len(7, 0.2), tail_len(1, 0.2)),
            (2, 2, 1)
        );
    }
}
