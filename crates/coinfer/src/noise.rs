//! Non-ideality presets for co-inference: `none`, `lab`, `paper`, or a TOML file.
//!
//! # The named-source noise model
//!
//! Each run-time source is a physical non-ideality of the paper's bench (Fig. 2a: FPGA →
//! amplifier → MZM on a tunable laser → DFB-SA laser → photodetector → oscilloscope), with
//! a unit and a value at **level 1** ("datasheet-typical"). The paper publishes none of
//! these numbers, so each says where it comes from:
//!
//! | source | file key | unit | level 1 | where the value comes from |
//! |---|---|---|---|---|
//! | injected-pulse amplitude noise (AWG/modulator) | `injection_rel_sigma` | relative σ per pulse | 0.004 | datasheet-typical tunable-laser RIN (≤ −145 dB/Hz) integrated over the 5 GHz noise bandwidth of a 100 ps pulse: √(10^−14.5 · 5·10⁹) = 0.40 %; the FPGA/amplifier/MZM chain is assumed to add less and is folded in |
//! | timing jitter of each pulse edge | `timing_jitter_ps` | ps rms | 0.5 | assumption: random jitter of an FPGA serial transmitter or AWG, typically specified at 0.2–1 ps rms; edges jitter independently, so the 100 ps width varies by 0.7 ps |
//! | bias-current noise | `bias_noise_ua` | µA rms, per slot | 2 | assumption: a low-noise laser-diode current source (a few µA rms); slow next to a pulse, one value per slot |
//! | spontaneous emission | `langevin` | × the physical Langevin force | 1 | the rate equations' own noise, √(2·β_sp·N₁V₁/τ_s·S) per √s with β_sp = 10⁻⁴ (`dfbsa`'s device default; the paper does not give β_sp) |
//! | detector noise | `detector_sigma` | photons (intracavity-equivalent), σ per sample | 1000 | assumption: a few µW rms from photodetector and scope over 15 GHz, referred to the laser (10⁶ photons ≈ 6 mW at the detector after ≈ 6 dB of coupling loss) |
//! | detector sampling | `detector_dt_ps` | ps | 12.5 | assumption: the scope at 80 GS/s |
//! | decision threshold | `detector_threshold` | photons | 10⁶ | `dfbsa`'s default: between sub-threshold responses (≲ 10⁵) and spike peaks (≳ 10⁷) |
//! | device spread of the bias | `bias_spread_rel` | relative σ per device | 0.002 | assumption: current-source set-point accuracy across 128 channels |
//! | device spread of the gain | `gain_spread_rel` | relative σ per device | 0.01 | assumption: wafer-level variation of the gain coefficient |
//!
//! `level` multiplies every run-time σ (amplitude, jitter, bias noise, spontaneous
//! emission, detector), not the device spread or the decision threshold. Per-device
//! calibration absorbs the spread; every device is calibrated at its 50 %-firing point
//! under the same run-time noise (`dfbsa::calibrate`), so a noisy run is centred.
//!
//! # Presets
//!
//! - `none`: the ideal array. A **consistency check** (the simulator agrees with software
//!   by construction, to the calibration's 10⁻⁴), not a prediction of a lab's error rate.
//! - `paper`: the named-source model above at level [`PAPER_LEVEL`] = 0.05, where the
//!   bundled model of then (`models/paper-td3-seed1.safetensors`, hardware-unaware) gave
//!   about the paper's 0.051 % / 0.059 %: `photonav coinfer sweep --task task1` crossed
//!   0.051 % at level 0.047 (2 seeds pooled per level). The preset's values:
//!
//!   | source | value at level 0.05 |
//!   |---|---|
//!   | injected-pulse amplitude noise | 0.02 % per pulse |
//!   | timing jitter | 0.025 ps rms per edge |
//!   | bias-current noise | 0.1 µA rms per slot |
//!   | spontaneous emission | 0.05 × the physical Langevin force (its variance 0.0025×, as from β_sp = 2.5·10⁻⁷ with the mean emission left at β_sp = 10⁻⁴) |
//!   | detector noise | 50 photons per 12.5 ps sample |
//!   | decision threshold | 10⁶ photons |
//!   | device spread | 0.2 % bias, 1 % gain (not scaled; absorbed by per-device calibration) |
//!
//!   Level 1 is far noisier than the paper's bench: the spontaneous emission alone spreads
//!   a nominal device's firing band over a logistic scale of 2.8 % of its threshold
//!   (`cargo run --release -p dfbsa --example noise_sources`), and at level 1 some
//!   spread devices, biased nearer self-pulsation, have no 50 % point at all. Measured
//!   rates and the sweep are in `docs/results/coinfer.md`.
//! - `lab`: the earlier plausible bench (1 % amplitude noise, 1 % gain and 0.2 % bias
//!   spread, spontaneous emission ×1, detector σ = 10⁵ photons at 80 GS/s), now calibrated
//!   under its noise like every preset.
//!
//! # Noise files
//!
//! A noise file holds any of the keys above, plus `seed`, `level`, `preset` (the preset the
//! file starts from: `none`, the default, `paper` or `lab`) and `calibration =
//! "per-device" | "shared"`. Unknown keys are errors naming the key and line; a negative or
//! non-finite value is an error naming the file, key and value.
//! ```toml
//! preset = "paper"
//! level = 2.0
//! calibration = "shared"
//! ```

use crate::drive::{Calibration, CoinferArray};
use crate::error::{Error, Result};
use dfbsa::{ArrayConfig, Bias, DeviceParams, NoiseConfig};
use serde::Deserialize;
use std::path::Path;

/// The level of the `paper` preset (chosen by `photonav coinfer sweep`, see the module docs).
pub const PAPER_LEVEL: f64 = 0.05;

/// The run-time sources of the named-source model at level 1, in their file units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sources {
    /// Relative σ of each injected pulse's amplitude.
    pub injection_rel_sigma: f64,
    /// σ of each pulse edge, ps.
    pub timing_jitter_ps: f64,
    /// σ of the gain-region bias current, µA.
    pub bias_noise_ua: f64,
    /// Spontaneous-emission noise, × the physical strength.
    pub langevin: f64,
    /// σ of the detector noise, photons.
    pub detector_sigma: f64,
    /// Detector sample interval, ps.
    pub detector_dt_ps: f64,
    /// Decision threshold of the detector, photons.
    pub detector_threshold: f64,
    /// Relative σ of each device's bias.
    pub bias_spread_rel: f64,
    /// Relative σ of each device's gain coefficient.
    pub gain_spread_rel: f64,
}

impl Sources {
    /// Every source off; the detector at `dfbsa`'s defaults.
    pub fn off() -> Sources {
        Sources {
            injection_rel_sigma: 0.0,
            timing_jitter_ps: 0.0,
            bias_noise_ua: 0.0,
            langevin: 0.0,
            detector_sigma: 0.0,
            detector_dt_ps: 6.25,
            detector_threshold: dfbsa::detect::DEFAULT_THRESHOLD,
            bias_spread_rel: 0.0,
            gain_spread_rel: 0.0,
        }
    }

    /// The named-source model at level 1 (the table in the module docs).
    pub fn datasheet() -> Sources {
        Sources {
            injection_rel_sigma: 0.004,
            timing_jitter_ps: 0.5,
            bias_noise_ua: 2.0,
            langevin: 1.0,
            detector_sigma: 1e3,
            detector_dt_ps: 12.5,
            detector_threshold: dfbsa::detect::DEFAULT_THRESHOLD,
            bias_spread_rel: 0.002,
            gain_spread_rel: 0.01,
        }
    }

    /// The earlier `lab` bench.
    pub fn lab() -> Sources {
        Sources {
            injection_rel_sigma: 0.01,
            timing_jitter_ps: 0.0,
            bias_noise_ua: 0.0,
            langevin: 1.0,
            detector_sigma: 1e5,
            detector_dt_ps: 12.5,
            detector_threshold: dfbsa::detect::DEFAULT_THRESHOLD,
            bias_spread_rel: 0.002,
            gain_spread_rel: 0.01,
        }
    }

    /// Each key with its value, in file order.
    pub fn entries(&self) -> [(&'static str, f64); 9] {
        [
            ("injection_rel_sigma", self.injection_rel_sigma),
            ("timing_jitter_ps", self.timing_jitter_ps),
            ("bias_noise_ua", self.bias_noise_ua),
            ("langevin", self.langevin),
            ("detector_sigma", self.detector_sigma),
            ("detector_dt_ps", self.detector_dt_ps),
            ("detector_threshold", self.detector_threshold),
            ("bias_spread_rel", self.bias_spread_rel),
            ("gain_spread_rel", self.gain_spread_rel),
        ]
    }

    /// Errors unless every value is finite and ≥ 0 (the sample interval and the decision
    /// threshold > 0, the spreads < 0.5); `name` names the file.
    fn validate(&self, name: &str) -> Result<()> {
        for (key, v) in self.entries() {
            let positive = matches!(key, "detector_dt_ps" | "detector_threshold");
            let spread = key.ends_with("spread_rel");
            let ok =
                v.is_finite() && if positive { v > 0.0 } else { v >= 0.0 } && (!spread || v < 0.5);
            if !ok {
                let allowed = if positive {
                    "a finite number > 0"
                } else if spread {
                    "a number in [0, 0.5)"
                } else {
                    "a finite number >= 0"
                };
                return Err(Error::file(name, format!("{key} = {v}: must be {allowed}")));
            }
        }
        Ok(())
    }
}

/// A named set of non-idealities and how the array is calibrated.
#[derive(Debug, Clone, PartialEq)]
pub struct NoiseSpec {
    /// `none`, `lab`, `paper` or the file name.
    pub name: String,
    /// The sources at level 1, in file units.
    pub sources: Sources,
    /// Multiplier of every run-time σ.
    pub level: f64,
    /// Seed of every random stream.
    pub seed: u64,
    /// How the injection scale is calibrated.
    pub calibration: Calibration,
}

impl NoiseSpec {
    fn preset(name: &str, sources: Sources, level: f64) -> NoiseSpec {
        NoiseSpec {
            name: name.into(),
            sources,
            level,
            seed: 0,
            calibration: Calibration::PerDevice,
        }
    }

    /// The ideal array (a consistency check, see the module docs).
    pub fn none() -> NoiseSpec {
        NoiseSpec::preset("none", Sources::off(), 1.0)
    }

    /// The earlier `lab` preset (see the module docs).
    pub fn lab() -> NoiseSpec {
        NoiseSpec::preset("lab", Sources::lab(), 1.0)
    }

    /// The named-source model at [`PAPER_LEVEL`].
    pub fn paper() -> NoiseSpec {
        NoiseSpec::preset("paper", Sources::datasheet(), PAPER_LEVEL)
    }

    /// The named-source model at `level` (what `photonav coinfer sweep` varies).
    pub fn datasheet_at(level: f64) -> NoiseSpec {
        NoiseSpec::preset(&format!("datasheet×{level}"), Sources::datasheet(), level)
    }

    /// True for the ideal array.
    pub fn is_none(&self) -> bool {
        self.noise().is_ideal()
    }

    /// `none`, `lab`, `paper`, or a TOML file path.
    pub fn from_arg(arg: &str) -> Result<NoiseSpec> {
        match arg {
            "none" => Ok(NoiseSpec::none()),
            "lab" => Ok(NoiseSpec::lab()),
            "paper" => Ok(NoiseSpec::paper()),
            path => NoiseSpec::load(Path::new(path)),
        }
    }

    /// Reads a noise file.
    pub fn load(path: &Path) -> Result<NoiseSpec> {
        let name = path.display().to_string();
        let text = limits::read_to_string(path)
            .map_err(|e| Error::file(&name, format!("cannot read: {e}")))?;
        NoiseSpec::parse(&text, &name)
    }

    /// Parses a noise file's text; `name` names it in errors.
    pub fn parse(text: &str, name: &str) -> Result<NoiseSpec> {
        let f: NoiseFile = toml::from_str(text).map_err(|e| {
            let line = e.span().map_or(1, |s| {
                text[..s.start.min(text.len())].matches('\n').count() + 1
            });
            Error::line(name, line, e.message().to_string())
        })?;
        let base = match f.preset.as_deref() {
            None | Some("none") => NoiseSpec::none(),
            Some("paper") => NoiseSpec::paper(),
            Some("lab") => NoiseSpec::lab(),
            Some(other) => {
                return Err(Error::file(
                    name,
                    format!("preset = \"{other}\": must be \"none\", \"paper\" or \"lab\""),
                ));
            }
        };
        let b = base.sources;
        let sources = Sources {
            injection_rel_sigma: f.injection_rel_sigma.unwrap_or(b.injection_rel_sigma),
            timing_jitter_ps: f.timing_jitter_ps.unwrap_or(b.timing_jitter_ps),
            bias_noise_ua: f.bias_noise_ua.unwrap_or(b.bias_noise_ua),
            langevin: f.langevin.unwrap_or(b.langevin),
            detector_sigma: f.detector_sigma.unwrap_or(b.detector_sigma),
            detector_dt_ps: f.detector_dt_ps.unwrap_or(b.detector_dt_ps),
            detector_threshold: f.detector_threshold.unwrap_or(b.detector_threshold),
            bias_spread_rel: f.bias_spread_rel.unwrap_or(b.bias_spread_rel),
            gain_spread_rel: f.gain_spread_rel.unwrap_or(b.gain_spread_rel),
        };
        sources.validate(name)?;
        let level = f.level.unwrap_or(base.level);
        if !(level.is_finite() && level >= 0.0) {
            return Err(Error::file(
                name,
                format!("level = {level}: must be a finite number >= 0"),
            ));
        }
        let spec = NoiseSpec {
            name: name.into(),
            sources,
            level,
            seed: f.seed.unwrap_or(0),
            calibration: f.calibration.unwrap_or_default(),
        };
        spec.noise().validate().map_err(|e| e.with_source(name))?;
        Ok(spec)
    }

    /// The same spec with every random stream seeded by `seed`.
    pub fn with_seed(mut self, seed: u64) -> NoiseSpec {
        self.seed = seed;
        self
    }

    /// The same sources at another level.
    pub fn with_level(mut self, level: f64) -> NoiseSpec {
        self.level = level;
        self
    }

    /// The dfbsa non-idealities at this level (SI units; bias noise relative to the
    /// nominal bias of 0.95 I_th).
    pub fn noise(&self) -> NoiseConfig {
        let s = &self.sources;
        let l = self.level;
        let bias_a = Bias::default()
            .current(&DeviceParams::default())
            .unwrap_or(57e-3);
        NoiseConfig {
            seed: self.seed,
            langevin: l * s.langevin,
            injection_rel_sigma: l * s.injection_rel_sigma,
            timing_jitter: l * s.timing_jitter_ps * 1e-12,
            bias_noise_rel: l * s.bias_noise_ua * 1e-6 / bias_a,
            bias_spread_rel: s.bias_spread_rel,
            gain_spread_rel: s.gain_spread_rel,
            detector_sigma: l * s.detector_sigma,
            detector_dt: s.detector_dt_ps * 1e-12,
        }
    }

    /// `base` with this spec's noise and decision threshold.
    pub fn array_config(&self, base: ArrayConfig) -> ArrayConfig {
        ArrayConfig {
            noise: self.noise(),
            detector: dfbsa::Detector {
                threshold: self.sources.detector_threshold,
                ..base.detector
            },
            ..base
        }
    }

    /// Builds and calibrates the array for `base` under this spec. A level at which some
    /// device has no 50 %-firing point is an error naming the spec, its level and the
    /// device.
    pub fn build_array(&self, params: &DeviceParams, base: ArrayConfig) -> Result<CoinferArray> {
        CoinferArray::new(params, self.array_config(base), self.calibration).map_err(|e| match e {
            Error::Laser(dfbsa::Error::NotFound(m)) => {
                Error::file(&self.name, format!("level = {}: {m}", self.level))
            }
            other => other,
        })
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct NoiseFile {
    preset: Option<String>,
    level: Option<f64>,
    seed: Option<u64>,
    langevin: Option<f64>,
    injection_rel_sigma: Option<f64>,
    timing_jitter_ps: Option<f64>,
    bias_noise_ua: Option<f64>,
    bias_spread_rel: Option<f64>,
    gain_spread_rel: Option<f64>,
    detector_sigma: Option<f64>,
    detector_dt_ps: Option<f64>,
    detector_threshold: Option<f64>,
    calibration: Option<Calibration>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_keys_and_errors() {
        let s = NoiseSpec::parse(
            "injection_rel_sigma = 0.02\ncalibration = \"shared\"\n",
            "n.toml",
        )
        .unwrap();
        assert_eq!(s.noise().injection_rel_sigma, 0.02);
        assert_eq!(s.calibration, Calibration::Shared);
        let e = NoiseSpec::parse("seed = 1\n\ninjection_sigma = 0.1\n", "n.toml").unwrap_err();
        let m = e.to_string();
        assert!(
            m.starts_with("n.toml, line 3:") && m.contains("injection_sigma"),
            "{m}"
        );
        let e = NoiseSpec::parse("gain_spread_rel = 0.7\n", "n.toml").unwrap_err();
        assert!(
            e.to_string().contains("n.toml") && e.to_string().contains("0.5"),
            "{e}"
        );
    }

    #[test]
    fn negative_or_non_finite_values_name_file_key_and_value() {
        for (text, key, value) in [
            (
                "injection_rel_sigma = -0.01\n",
                "injection_rel_sigma",
                "-0.01",
            ),
            ("timing_jitter_ps = nan\n", "timing_jitter_ps", "NaN"),
            ("bias_noise_ua = inf\n", "bias_noise_ua", "inf"),
            ("langevin = -1.0\n", "langevin", "-1"),
            ("detector_threshold = 0.0\n", "detector_threshold", "0"),
            ("preset = \"paper\"\nlevel = -2.0\n", "level", "-2"),
        ] {
            let m = NoiseSpec::parse(text, "bad.toml").unwrap_err().to_string();
            assert!(
                m.starts_with("bad.toml: ") && m.contains(&format!("{key} = {value}")),
                "{text}: {m}"
            );
        }
        let m = NoiseSpec::parse("preset = \"bench\"\n", "bad.toml")
            .unwrap_err()
            .to_string();
        assert!(
            m.contains("preset = \"bench\"") && m.contains("paper"),
            "{m}"
        );
    }

    #[test]
    fn level_scales_run_time_noise_not_spread_or_threshold() {
        let p = NoiseSpec::paper();
        let s = NoiseSpec::parse("preset = \"paper\"\nlevel = 2.0\n", "n.toml").unwrap();
        let (a, b) = (p.noise(), s.noise());
        assert_eq!(s.level, 2.0);
        for (x, y) in [
            (a.injection_rel_sigma, b.injection_rel_sigma),
            (a.timing_jitter, b.timing_jitter),
            (a.bias_noise_rel, b.bias_noise_rel),
            (a.langevin, b.langevin),
            (a.detector_sigma, b.detector_sigma),
        ] {
            assert!(
                (y - 2.0 * x / PAPER_LEVEL).abs() <= 1e-12 * y.abs(),
                "{x} {y}"
            );
        }
        assert_eq!(a.gain_spread_rel, b.gain_spread_rel);
        assert_eq!(a.bias_spread_rel, b.bias_spread_rel);
        // 2 µA on 0.95 · 59.953 mA.
        let d = NoiseSpec::datasheet_at(1.0).noise();
        assert!((d.bias_noise_rel - 2e-6 / (0.95 * 59.953e-3)).abs() < 1e-9);
        assert_eq!(d.timing_jitter, 0.5e-12);
        assert!(NoiseSpec::none().is_none() && !NoiseSpec::paper().is_none());
    }
}
