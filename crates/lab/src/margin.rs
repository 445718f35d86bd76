//! A hardware-aware layer 2 without retraining: the margin fit of `snn::margin` on the
//! states a trained Actor visits, written as a run folder (`photonav margin-fit`).
//!
//! The Actor drives episodes drawn from a world mix (the training worlds: never a
//! benchmark suite), with a little Gaussian noise on its actions so the states reach past
//! its own path; its layer-1 spikes on every visited state are the fit's data. A second,
//! separately seeded set of episodes only measures the fit: how many layer-2 currents
//! stay inside the band, and on how many states a decision (so the action) changed.
//!
//! The folder holds `model.safetensors` (the fitted Actor), `config.toml` (the resolved
//! settings) and `fit.json` (the [`FitSummary`]), each written atomically.

use anyhow::{Context, Result, bail};
use navsim::WorldMix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use snn::margin::{
    BandStats, MarginFit, band_stats, fit_layer2, layer1_spikes, layer2_decisions, near_threshold,
};
use snn::{ActorInference, SpikingActor};
use std::path::{Path, PathBuf};
use std::time::Instant;
use td3::MixEntry;

/// At most this many episodes per set (fit or held out).
pub const MAX_EPISODES: usize = 5_000;
/// At most this many states are kept per set (512 B of layer-1 spikes each, twice that
/// while fitting); collection stops there and the summary says so.
pub const MAX_STATES: usize = 500_000;

/// The settings of a margin fit (`configs/hw-margin.toml`; every key optional).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MarginFitConfig {
    /// Seed of the worlds, starts, goals and action noise.
    pub seed: u64,
    /// Episodes whose states are fitted.
    pub episodes: usize,
    /// Episodes (their own seed stream) whose states only measure the fit.
    pub heldout_episodes: usize,
    /// σ of the Gaussian noise added to each action component while collecting.
    pub action_noise: f64,
    /// Wanted distance of every layer-2 current from V_th, relative to V_th.
    pub margin: f32,
    /// Full-batch Adam steps.
    pub steps: usize,
    /// Adam's learning rate.
    pub lr: f32,
    /// Weight of the pull back to the original weights (0 = off).
    pub anchor: f32,
    /// `k > 0` puts the fitted weights on multiples of `V_th / (k + ½)`, so that no
    /// layer-2 current of any input lies within `V_th / (2k + 1)` of V_th; 0 = off.
    pub quantize: u32,
    /// Where the episodes come from (as a training config's `[[mix]]`).
    pub mix: Vec<MixEntry>,
}

impl Default for MarginFitConfig {
    fn default() -> Self {
        let fit = MarginFit::default();
        let entry = |scenario: Option<&str>, kind, weight| MixEntry {
            scenario: scenario.map(str::to_owned),
            kind,
            weight,
        };
        MarginFitConfig {
            seed: 0,
            episodes: 200,
            heldout_episodes: 50,
            action_noise: 0.1,
            margin: fit.margin,
            steps: fit.steps,
            lr: fit.lr,
            anchor: fit.anchor,
            quantize: fit.quantize,
            mix: vec![
                entry(Some("scenarios/arena.toml"), None, 2.0),
                entry(None, Some(td3::MixKind::Rooms), 1.0),
                entry(None, Some(td3::MixKind::Clutter), 1.0),
                entry(None, Some(td3::MixKind::Corridor), 1.0),
            ],
        }
    }
}

impl MarginFitConfig {
    /// Reads a config file; errors name the file and the key.
    pub fn from_file(path: &Path) -> Result<Self> {
        let text =
            limits::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        let cfg: MarginFitConfig =
            toml::from_str(&text).with_context(|| format!("{}", path.display()))?;
        cfg.validate()
            .with_context(|| format!("{}", path.display()))?;
        Ok(cfg)
    }

    /// Checks every value's range (the message names the key and what is allowed).
    pub fn validate(&self) -> Result<()> {
        for (key, n) in [
            ("episodes", self.episodes),
            ("heldout_episodes", self.heldout_episodes),
        ] {
            if n == 0 || n > MAX_EPISODES {
                bail!("`{key}` = {n}: must lie in 1..={MAX_EPISODES}");
            }
        }
        if !(self.action_noise.is_finite() && (0.0..=1.0).contains(&self.action_noise)) {
            bail!(
                "`action_noise` = {}: must be a number in [0, 1]",
                self.action_noise
            );
        }
        if self.steps == 0 || self.steps > 100_000 {
            bail!("`steps` = {}: must lie in 1..=100000", self.steps);
        }
        if self.mix.is_empty() {
            bail!("`mix`: needs at least one [[mix]] entry");
        }
        td3::config::validate_mix(&self.mix)?;
        self.fit().validate()?;
        Ok(())
    }

    /// The fit's optimiser settings.
    pub fn fit(&self) -> MarginFit {
        MarginFit {
            margin: self.margin,
            steps: self.steps,
            lr: self.lr,
            anchor: self.anchor,
            quantize: self.quantize,
        }
    }
}

/// One margin fit.
#[derive(Clone, Debug)]
pub struct MarginFitOptions {
    /// The Actor to fit (safetensors).
    pub model: PathBuf,
    /// The settings.
    pub config: MarginFitConfig,
    /// Run folder to write (created; an existing `model.safetensors` there is an error).
    pub out: PathBuf,
}

/// A set of states: where they came from and how layer 2 treats them.
#[derive(Clone, Debug, Serialize)]
pub struct StateSet {
    /// Episodes run.
    pub episodes: usize,
    /// States kept (capped at [`MAX_STATES`]).
    pub states: usize,
    /// Whether the cap cut the collection short.
    pub capped: bool,
    /// Layer 2 before the fit.
    pub before: Band,
    /// Layer 2 after the fit, decisions compared with the original ones.
    pub after: Band,
}

/// [`BandStats`] as written to `fit.json`.
#[derive(Clone, Debug, Serialize)]
pub struct Band {
    /// Channel-samples (states × 128).
    pub channel_samples: usize,
    /// Of them inside `|u − V_th| < margin · V_th`.
    pub in_band: usize,
    /// `in_band / channel_samples`.
    pub in_band_rate: f64,
    /// Decisions that differ from the original Actor's.
    pub flipped: usize,
    /// States on which at least one decision, and so the action, differs.
    pub states_changed: usize,
    /// Mean layer-2 firing rate.
    pub firing: f64,
    /// Share of channel-samples with `|u − V_th| < within · V_th`, for the edges of
    /// [`NEAR_EDGES`].
    pub near: Vec<Near>,
    /// The mismatch rate these currents would give under `--noise paper`, from the
    /// per-bin probabilities of [`PAPER_BIN_MISMATCH`]: a screening proxy, not a measurement.
    pub expected_mismatch_rate: f64,
}

/// One cumulative bin of [`Band::near`].
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Near {
    /// Relative distance from V_th.
    pub within: f32,
    /// Channel-samples closer than that.
    pub samples: usize,
    /// Their share of all channel-samples.
    pub rate: f64,
}

/// Edges of [`Band::near`], relative to V_th.
pub const NEAR_EDGES: [f32; 6] = [0.001, 0.002, 0.005, 0.01, 0.02, 0.05];

/// Mismatch probability of a channel-sample under `--noise paper` by `|u − V_th| / V_th`
/// bin (upper edges 0.1 %, 0.2 %, 0.5 %, 1 %; none beyond 1 %), pooled over task1 and task2
/// with three seeds each in `docs/results/coinfer.md` ("Error by margin"): 11/24, 3/18, 6/48
/// and 5/249.
pub const PAPER_BIN_MISMATCH: [f64; 4] = [11.0 / 24.0, 3.0 / 18.0, 6.0 / 48.0, 5.0 / 249.0];

impl Band {
    fn new(s: BandStats, near: &[usize]) -> Self {
        let total = s.samples.max(1) as f64;
        let mut expected = 0.0;
        let mut below = 0usize;
        for (&count, p) in near.iter().zip(PAPER_BIN_MISMATCH) {
            expected += (count - below) as f64 * p;
            below = count;
        }
        Band {
            channel_samples: s.samples,
            in_band: s.in_band,
            in_band_rate: s.in_band_rate(),
            flipped: s.flipped,
            states_changed: s.states_changed,
            firing: s.firing,
            near: NEAR_EDGES
                .iter()
                .zip(near)
                .map(|(&within, &samples)| Near {
                    within,
                    samples,
                    rate: samples as f64 / total,
                })
                .collect(),
            expected_mismatch_rate: expected / total,
        }
    }
}

/// `fit.json`: what was fitted and how it turned out.
#[derive(Clone, Debug, Serialize)]
pub struct FitSummary {
    /// The model fitted.
    pub model: String,
    /// The margin, relative to V_th.
    pub margin: f32,
    /// With `quantize > 0`: the weight grid's step relative to V_th, `1 / (quantize + ½)`.
    /// No layer-2 current of any input then lies within half of it from V_th.
    pub weight_step: Option<f32>,
    /// The states fitted.
    pub fit: StateSet,
    /// The held-out states (never fitted).
    pub heldout: StateSet,
    /// The loss every tenth step.
    pub loss: Vec<(usize, f32)>,
    /// Largest change of one `fc2` weight.
    pub max_weight_change: f32,
    /// Mean `fc2` weight before the fit.
    pub mean_weight_before: f32,
    /// Mean `fc2` weight after the fit.
    pub mean_weight_after: f32,
    /// Wall time of collection and fit (s).
    pub wall_s: f64,
}

/// Seed streams of the two sets (worlds and action noise), so a held-out episode never
/// replays a fitted one.
const FIT_STREAM: u64 = 0x6d61_7267_0001;
const HELDOUT_STREAM: u64 = 0x6d61_7267_0002;

/// Observations (`[n, 24]`, f32) the Actor meets in `episodes` episodes of the config's mix,
/// acting with its deterministic action plus `N(0, action_noise²)` per component (clipped to
/// [−1, 1]). Worlds and noise are drawn from the seed stream `stream`, so each set has its
/// own and the held-out states do not depend on how many episodes are fitted. Returns the
/// rows and whether [`MAX_STATES`] stopped the collection.
fn collect(
    actor: &SpikingActor,
    cfg: &MarginFitConfig,
    stream: u64,
    episodes: usize,
) -> Result<(Vec<f32>, bool)> {
    let mut mix: WorldMix =
        td3::train::mix_from_entries(&cfg.mix, cfg.seed ^ stream, Default::default())?
            .context("`mix`: needs at least one [[mix]] entry")?;
    let rng = &mut ChaCha8Rng::seed_from_u64(cfg.seed ^ stream);
    let noise = cfg.action_noise;
    let normal = rand_distr::Normal::new(0.0, noise.max(0.0)).expect("σ ≥ 0");
    let mut policy = ActorInference::new(actor);
    let mut rows: Vec<f32> = Vec::new();
    mix.set_history(actor.config.history);
    let mut obs32 = Vec::with_capacity(actor.config.obs_dim());
    for _ in 0..episodes {
        let mut ep = mix.next_episode(None)?;
        navsim::episode::check_obs_width(&ep.env, actor.config.obs_dim())?;
        let full = std::cell::Cell::new(false);
        navsim::episode::run_episode(
            &mut ep.env,
            None,
            |obs| {
                obs32.clear();
                obs32.extend(obs.iter().map(|&v| v as f32));
                if rows.len() / snn::OBS_DIM >= MAX_STATES {
                    full.set(true);
                    // Ends the episode: the cap is reached.
                    return Err(());
                }
                rows.extend_from_slice(&obs32);
                let a = policy.act(&obs32);
                let mut noisy = [0.0f64; 2];
                for (n, a) in noisy.iter_mut().zip(a) {
                    let jitter = if noise > 0.0 { rng.sample(normal) } else { 0.0 };
                    *n = (f64::from(a) + jitter).clamp(-1.0, 1.0);
                }
                Ok(noisy)
            },
            |_, _| {},
        )
        .ok();
        if full.get() {
            return Ok((rows, true));
        }
    }
    Ok((rows, false))
}

/// Runs the fit and writes the run folder. `progress(stage, step, loss)` reports the
/// collection (`"collect"`) and every tenth fit step (`"fit"`).
pub fn margin_fit(
    opts: &MarginFitOptions,
    mut progress: impl FnMut(&str, usize, f32),
) -> Result<FitSummary> {
    let started = Instant::now();
    opts.config.validate()?;
    let cfg = &opts.config;
    let model_out = opts.out.join("model.safetensors");
    if model_out.exists() {
        bail!("{} exists: choose a new --out folder", model_out.display());
    }
    let original = SpikingActor::load(&opts.model)
        .with_context(|| format!("loading model {}", opts.model.display()))?;
    if original.config.steps != 1 {
        bail!(
            "{}: the margin fit needs an Actor with T = 1 (this one has T = {})",
            opts.model.display(),
            original.config.steps
        );
    }
    progress("collect", 0, 0.0);
    let (fit_obs, fit_capped) = collect(&original, cfg, FIT_STREAM, cfg.episodes)?;
    let (held_obs, held_capped) = collect(&original, cfg, HELDOUT_STREAM, cfg.heldout_episodes)?;
    let n_fit = fit_obs.len() / snn::OBS_DIM;
    let n_held = held_obs.len() / snn::OBS_DIM;
    let s1_fit = layer1_spikes(&original, &fit_obs, n_fit)?;
    let s1_held = layer1_spikes(&original, &held_obs, n_held)?;
    drop((fit_obs, held_obs));
    let v_th = original.config.v_th;
    let held_ref = layer2_decisions(&original.fc2, &s1_held, n_held, v_th);
    let held_before = band_stats(&original.fc2, &s1_held, n_held, &held_ref, v_th, cfg.margin);
    let near =
        |fc2: &nn::Dense, s1: &[f32], n: usize| near_threshold(fc2, s1, n, v_th, &NEAR_EDGES);
    let (fit_near0, held_near0) = (
        near(&original.fc2, &s1_fit, n_fit),
        near(&original.fc2, &s1_held, n_held),
    );

    let mut fitted = original.clone();
    let report = fit_layer2(&mut fitted, &s1_fit, n_fit, &cfg.fit(), |step, loss| {
        progress("fit", step, loss)
    })?;
    let held_after = band_stats(&fitted.fc2, &s1_held, n_held, &held_ref, v_th, cfg.margin);
    let (fit_near1, held_near1) = (
        near(&fitted.fc2, &s1_fit, n_fit),
        near(&fitted.fc2, &s1_held, n_held),
    );

    let (w0, w1) = (&original.fc2.weight.value, &fitted.fc2.weight.value);
    let mean = |w: &[f32]| w.iter().sum::<f32>() / w.len() as f32;
    let summary = FitSummary {
        model: opts.model.display().to_string(),
        margin: cfg.margin,
        weight_step: cfg.fit().quantum(1.0),
        fit: StateSet {
            episodes: cfg.episodes,
            states: n_fit,
            capped: fit_capped,
            before: Band::new(report.before, &fit_near0),
            after: Band::new(report.after, &fit_near1),
        },
        heldout: StateSet {
            episodes: cfg.heldout_episodes,
            states: n_held,
            capped: held_capped,
            before: Band::new(held_before, &held_near0),
            after: Band::new(held_after, &held_near1),
        },
        loss: report.loss,
        max_weight_change: w0
            .iter()
            .zip(w1)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f32::max),
        mean_weight_before: mean(w0),
        mean_weight_after: mean(w1),
        wall_s: started.elapsed().as_secs_f64(),
    };

    std::fs::create_dir_all(&opts.out)
        .with_context(|| format!("creating {}", opts.out.display()))?;
    runfs::write_atomic(
        &opts.out.join("config.toml"),
        toml::to_string_pretty(cfg)?.as_bytes(),
    )?;
    runfs::write_atomic(
        &opts.out.join("fit.json"),
        crate::to_sorted_json_pretty(&summary)?.as_bytes(),
    )?;
    fitted
        .save(&model_out)
        .with_context(|| format!("writing {}", model_out.display()))?;
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(text: &str) -> (tempfile::TempDir, PathBuf) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("hw-margin.toml");
        std::fs::write(&path, text).unwrap();
        (dir, path)
    }

    fn error_of(text: &str) -> String {
        let (_dir, path) = write(text);
        format!("{:#}", MarginFitConfig::from_file(&path).unwrap_err())
    }

    #[test]
    fn a_partial_file_keeps_the_defaults() {
        let (_dir, path) = write("margin = 0.03\nsteps = 50\n");
        let cfg = MarginFitConfig::from_file(&path).unwrap();
        assert_eq!((cfg.margin, cfg.steps), (0.03, 50));
        assert_eq!(cfg.episodes, MarginFitConfig::default().episodes);
        assert_eq!(cfg.mix.len(), 4);
    }

    #[test]
    fn bad_values_name_the_file_and_key() {
        for (text, key) in [
            ("margni = 0.02\n", "margni"),
            ("margin = -0.01\n", "margin"),
            ("lr = nan\n", "lr"),
            ("episodes = 0\n", "episodes"),
            ("heldout_episodes = 100000\n", "heldout_episodes"),
            ("action_noise = 2.0\n", "action_noise"),
            ("steps = 0\n", "steps"),
            ("mix = []\n", "mix"),
        ] {
            let msg = error_of(text);
            assert!(msg.contains("hw-margin.toml"), "{text}: {msg}");
            assert!(msg.contains(key), "{text}: {msg}");
        }
    }

    #[test]
    fn band_weights_each_bin_by_its_paper_probability() {
        let s = BandStats {
            samples: 1000,
            in_band: 0,
            flipped: 0,
            states_changed: 0,
            firing: 0.5,
        };
        // Cumulative counts: 2 within 0.1 %, 2 more within 0.2 %, none more within 0.5 %,
        // 10 more within 1 %, the 2 % and 5 % edges carry no probability.
        let band = Band::new(s, &[2, 4, 4, 14, 30, 100]);
        let expected = (2.0 * 11.0 / 24.0 + 2.0 * 3.0 / 18.0 + 10.0 * 5.0 / 249.0) / 1000.0;
        assert!((band.expected_mismatch_rate - expected).abs() < 1e-15);
        assert_eq!(band.near[5].samples, 100);
        assert!((band.near[3].rate - 0.014).abs() < 1e-15);
    }
}
