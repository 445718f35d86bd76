//! An array of N independent lasers, each fed a time-multiplexed sequence of samples.
//!
//! Sample `j` of a channel is a pulse starting at `j·period` with peak S_ext = k·u, where
//! u ≥ 0 is the layer input and k is calibrated per device so that u = V_th sits at that
//! device's measured excitation threshold — without run-time noise, by bisection; with it,
//! at the device's 50 %-firing point under that same noise ([`crate::calibrate`]). A spike
//! belongs to the sample whose slot `[j·period, (j+1)·period)` holds its peak. Channels
//! are simulated in parallel (rayon), and without traces eight at a time on SIMD lanes
//! ([`crate::lanes`]; so are the calibration's trials); results do not depend on the
//! thread count or the grouping. [`LaserArray::run_channel`] runs one channel on the
//! one-laser integrator, which the lanes agree with to rounding.

use crate::calibrate::{Fifty, Plan, fifty_percent_point};
use crate::detect::{Detector, OnlineDetector, Spike};
use crate::drive::{Drive, Pulse, PulseShape, PulseTrain, check_slot};
use crate::error::{Error, Result};
use crate::integrate::{StepInfo, Tolerances};
use crate::lanes::{Job, LANES, simulate_lanes};
use crate::model::Yamada;
use crate::neuron::{MAX_PROBE_AMPLITUDE, Neuron, PROBE_WATCH};
use crate::noise::{Langevin, NoiseConfig, Stream, normal, rng};
use crate::params::{Bias, DeviceParams};
use crate::quiet::QuietSkip;
use crate::sim::{Record, RunOptions, RunResult, Trace, simulate_piecewise};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// Settings of a [`LaserArray`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArrayConfig {
    /// Number of lasers.
    pub channels: usize,
    /// Pulse width, s (FWHM for Gaussian pulses).
    pub width: f64,
    /// Sample period (time-multiplexing slot), s; must exceed the pulse's extent.
    pub period: f64,
    /// Pulse shape.
    pub shape: PulseShape,
    /// Input that sits at the excitation threshold (V_th).
    pub v_th: f64,
    /// Bias of every device (before any spread).
    pub bias: Bias,
    /// Spike detector.
    pub detector: Detector,
    /// Integrator tolerances.
    pub tol: Tolerances,
    /// Non-idealities (all off by default).
    pub noise: NoiseConfig,
    /// How hard calibration under run-time noise looks for each 50 %-firing point.
    pub calibration: Plan,
}

impl Default for ArrayConfig {
    /// 128 lasers at 0.95 I_th, 100 ps rectangular pulses every 5 ns, V_th = 1.
    fn default() -> Self {
        ArrayConfig {
            channels: 128,
            width: 100e-12,
            period: 5e-9,
            shape: PulseShape::Rectangular,
            v_th: 1.0,
            bias: Bias::default(),
            detector: Detector::default(),
            tol: Tolerances::default(),
            noise: NoiseConfig::default(),
            calibration: Plan::default(),
        }
    }
}

impl ArrayConfig {
    /// Checks every field's range.
    pub fn validate(&self) -> Result<()> {
        if self.channels == 0 {
            return Err(Error::range("array", "channels", 0.0, "must be >= 1"));
        }
        check_slot(self.shape, self.width, self.period)?;
        if !(self.v_th.is_finite() && self.v_th > 0.0) {
            return Err(Error::range("array", "v_th", self.v_th, "must be > 0"));
        }
        if !(self.detector.threshold.is_finite() && self.detector.threshold > 0.0) {
            return Err(Error::range(
                "array",
                "detector.threshold",
                self.detector.threshold,
                "must be > 0",
            ));
        }
        self.noise.validate()
    }
}

/// One calibrated device of the array.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Channel {
    /// The device at its (possibly spread) bias.
    pub neuron: Neuron,
    /// Measured excitation threshold for the array's pulse without run-time noise, photons.
    pub threshold_photons: f64,
    /// Calibration S_ext = k·u, photons per unit input: u = V_th gives the noiseless
    /// threshold, or under run-time noise the 50 %-firing point.
    pub k: f64,
    /// The 50 %-firing point under the run-time noise (photons), when there is any.
    pub fifty: Option<Fifty>,
}

/// What one channel produced.
#[derive(Debug, Clone, Default)]
pub struct ChannelOutput {
    /// Spikes per sample.
    pub spikes: Vec<u32>,
    /// The trace, when asked for.
    pub trace: Option<Trace>,
}

/// What the whole array produced.
#[derive(Debug, Clone, Default)]
pub struct ArrayOutput {
    /// Spike counts, `[sample][channel]` (the layout of the inputs).
    pub spikes: Vec<Vec<u32>>,
    /// Per-channel traces when asked for, `[channel]`.
    pub traces: Option<Vec<Trace>>,
}

impl ArrayOutput {
    /// True where a sample made a channel spike, `[sample][channel]`.
    pub fn spiked(&self) -> Vec<Vec<bool>> {
        self.spikes
            .iter()
            .map(|r| r.iter().map(|&n| n > 0).collect())
            .collect()
    }
}

/// N calibrated DFB-SA lasers.
#[derive(Debug, Clone)]
pub struct LaserArray {
    config: ArrayConfig,
    channels: Vec<Channel>,
}

impl LaserArray {
    /// Builds and calibrates the array: applies the seeded per-device spread (if any) and
    /// finds each device's excitation threshold by bisection.
    pub fn new(params: &DeviceParams, config: ArrayConfig) -> Result<LaserArray> {
        config.validate()?;
        let opts = RunOptions {
            tol: config.tol,
            detector: config.detector,
            record: Record::None,
        };
        let ns = &config.noise;
        let make = |c: usize| -> Result<Neuron> {
            let mut p = *params;
            let mut bias = config.bias;
            if ns.bias_spread_rel > 0.0 || ns.gain_spread_rel > 0.0 {
                let mut r = rng(ns.seed, c as u64, Stream::Device);
                // Clamped so a 3σ+ draw cannot make a parameter non-positive.
                let fb = (1.0 + ns.bias_spread_rel * normal(&mut r)).max(0.1);
                let fg = (1.0 + ns.gain_spread_rel * normal(&mut r)).max(0.1);
                bias = Bias::MilliAmps(config.bias.current(params)? * 1e3 * fb);
                p.gain_region.gain_coefficient *= fg;
            }
            Ok(Neuron::new(&p, bias)?.with_options(opts))
        };
        let calibrate = |c: usize, neuron: Neuron| -> Result<Channel> {
            let threshold_photons = neuron.excitation_threshold(config.shape, config.width)?;
            let mut ch = Channel {
                neuron,
                threshold_photons,
                k: threshold_photons / config.v_th,
                fifty: None,
            };
            if ns.has_run_noise() {
                // One slot from rest, as every sample sees it, with trial-numbered noise.
                let t_end = config.shape.extent(config.width) + PROBE_WATCH;
                let f = fifty_percent_point(
                    threshold_photons,
                    MAX_PROBE_AMPLITUDE,
                    &config.calibration,
                    |batch| {
                        let runs: Vec<_> = batch
                            .iter()
                            .map(|&(a, trial)| (c, &ch, vec![a], trial_seed(ns.seed, trial)))
                            .collect();
                        let outs = run_amplitudes_on_lanes(&config, &runs, t_end)?;
                        Ok(outs.iter().map(|o| o.spikes[0] > 0).collect())
                    },
                )
                .map_err(|e| match e {
                    Error::NotFound(m) => {
                        Error::NotFound(format!("channel {c}: calibration under noise: {m}"))
                    }
                    other => other,
                })?;
                ch.k = f.amplitude / config.v_th;
                ch.fifty = Some(f);
            }
            Ok(ch)
        };
        let channels = if ns.has_spread() {
            (0..config.channels)
                .into_par_iter()
                .map(|c| calibrate(c, make(c)?))
                .collect::<Result<_>>()?
        } else {
            // Identical devices: one calibration serves all.
            vec![calibrate(0, make(0)?)?; config.channels]
        };
        Ok(LaserArray { config, channels })
    }

    /// The configuration.
    pub fn config(&self) -> &ArrayConfig {
        &self.config
    }

    /// The calibrated channels.
    pub fn channels(&self) -> &[Channel] {
        &self.channels
    }

    /// The same calibrated devices (spread included) with the run-time noise streams
    /// (injection, Langevin, detector) drawn from `seed` instead: successive independent
    /// runs, e.g. one per control step, then see fresh noise without recalibrating.
    pub fn with_run_seed(&self, seed: u64) -> LaserArray {
        let mut a = self.clone();
        a.config.noise.seed = seed;
        a
    }

    /// Runs channel `c` on its input sequence `u` (one value per sample), recording a
    /// trace as asked.
    pub fn run_channel(&self, c: usize, u: &[f64], record: Record) -> Result<ChannelOutput> {
        let cfg = &self.config;
        let ch = self.channels.get(c).ok_or_else(|| {
            Error::range(
                "array",
                "channel",
                c as f64,
                &format!("must be < {}", cfg.channels),
            )
        })?;
        let amps = amplitudes(ch, c, u.iter().copied())?;
        let t_end = u.len() as f64 * cfg.period;
        run_amplitudes(cfg, c, ch, &amps, cfg.noise.seed, t_end, record)
    }

    /// Runs the whole array on `inputs[sample][channel]` (u ≥ 0), channels in parallel;
    /// with `record` other than [`Record::None`] also returns every channel's trace.
    pub fn run(&self, inputs: &[Vec<f64>], record: Record) -> Result<ArrayOutput> {
        let n = self.config.channels;
        if let Some((j, row)) = inputs.iter().enumerate().find(|(_, r)| r.len() != n) {
            return Err(Error::Invalid {
                source_name: "array input".into(),
                message: format!(
                    "sample {j} has {} values, expected {n} (one per channel)",
                    row.len()
                ),
            });
        }
        let outs: Vec<ChannelOutput> = if record == Record::None {
            self.run_on_lanes(inputs)?
        } else {
            (0..n)
                .into_par_iter()
                .map(|c| {
                    let u: Vec<f64> = inputs.iter().map(|row| row[c]).collect();
                    self.run_channel(c, &u, record)
                })
                .collect::<Result<_>>()?
        };
        let mut spikes = vec![vec![0u32; n]; inputs.len()];
        for (c, o) in outs.iter().enumerate() {
            for (j, &s) in o.spikes.iter().enumerate() {
                spikes[j][c] = s;
            }
        }
        let traces = match record {
            Record::None => None,
            _ => Some(
                outs.into_iter()
                    .map(|o| o.trace.unwrap_or_default())
                    .collect(),
            ),
        };
        Ok(ArrayOutput { spikes, traces })
    }

    /// Every channel without traces on [`crate::lanes`]: groups of [`CHANNELS_PER_TASK`]
    /// channels in parallel, each group [`LANES`] at a time.
    fn run_on_lanes(&self, inputs: &[Vec<f64>]) -> Result<Vec<ChannelOutput>> {
        let cfg = &self.config;
        let t_end = inputs.len() as f64 * cfg.period;
        let channels: Vec<usize> = (0..cfg.channels).collect();
        let groups = channels
            .par_chunks(CHANNELS_PER_TASK)
            .map(|group| {
                let runs = group
                    .iter()
                    .map(|&c| {
                        let ch = &self.channels[c];
                        let amps = amplitudes(ch, c, inputs.iter().map(|row| row[c]))?;
                        Ok((c, ch, amps, cfg.noise.seed))
                    })
                    .collect::<Result<Vec<_>>>()?;
                run_amplitudes_on_lanes(cfg, &runs, t_end)
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(groups.into_iter().flatten().collect())
    }
}

/// Channel `c`'s inputs `u` (one per sample, each ≥ 0) as injected peak photons.
fn amplitudes(ch: &Channel, c: usize, u: impl Iterator<Item = f64>) -> Result<Vec<f64>> {
    u.enumerate()
        .map(|(j, v)| {
            if v.is_finite() && v >= 0.0 {
                Ok(ch.k * v)
            } else {
                Err(Error::range(
                    "array input",
                    &format!("u[{j}][{c}]"),
                    v,
                    "must be >= 0",
                ))
            }
        })
        .collect()
}

/// Channels per parallel task of [`LaserArray::run`]: four lane groups, so a lane whose
/// channel ends early takes another and the tail where lanes idle stays short.
const CHANNELS_PER_TASK: usize = 4 * LANES;

/// Seed of calibration trial `trial`: apart from every run seed (SplitMix64 of both).
fn trial_seed(seed: u64, trial: u64) -> u64 {
    let mut z =
        (seed ^ 0xC0DE_CA1B_0000_0000).wrapping_add(trial.wrapping_mul(0x9E37_79B9_7F4A_7C15));
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Channel `c`'s drive, bias segments and run-time noise for one run: everything
/// [`run_amplitudes`] and [`run_amplitudes_on_lanes`] integrate, apart from the integrator.
struct ChannelRun {
    train: PulseTrain,
    segments: Vec<(f64, Yamada)>,
    t0: f64,
    slots: usize,
    langevin: Option<Langevin>,
    scope: Option<Scope>,
}

/// Detector noise: the output is sampled like a scope, noise added, then detected.
struct Scope {
    det: OnlineDetector,
    rng: ChaCha8Rng,
    /// Index of the next scope sample.
    k: u64,
    found: Vec<Spike>,
}

impl Scope {
    /// Takes the scope samples that fall inside the accepted step `st`.
    fn observe(&mut self, st: &StepInfo, ns: &NoiseConfig, t0: f64, train: &PulseTrain) {
        loop {
            let ts = t0 + self.k as f64 * ns.detector_dt;
            if ts > st.t {
                break;
            }
            if st.skipped {
                // Near rest the output is far below the decision threshold: no
                // detector draws inside a skipped stretch (see `crate::quiet`).
                self.k += 1;
                continue;
            }
            let y = st.at(ts);
            let noisy = y.s + ns.detector_sigma * normal(&mut self.rng);
            if let Some(s) = self.det.push(ts, noisy, train.s_ext(ts)) {
                self.found.push(s);
            }
            self.k += 1;
        }
    }
}

/// Channel `c` (device `ch`) driven with peak photons `amps`, one per slot, from rest until
/// `t_end`, with the run-time noise of `cfg` drawn from `seed`: amplitude noise, edge
/// jitter, per-slot bias noise, spontaneous emission and a noisy detector, as switched on.
fn channel_run(
    cfg: &ArrayConfig,
    c: usize,
    ch: &Channel,
    amps: &[f64],
    seed: u64,
    t_end: f64,
) -> Result<ChannelRun> {
    let ns = &cfg.noise;
    let period = cfg.period;
    let mut amps = amps.to_vec();
    if ns.injection_rel_sigma > 0.0 {
        let mut r = rng(seed, c as u64, Stream::Injection);
        for a in &mut amps {
            *a *= (1.0 + ns.injection_rel_sigma * normal(&mut r)).max(0.0);
        }
    }
    let mut pulses: Vec<Pulse> = amps
        .iter()
        .enumerate()
        .map(|(j, &amplitude)| Pulse {
            start: j as f64 * period,
            amplitude,
        })
        .collect();
    let mut widths = vec![cfg.width; pulses.len()];
    if ns.timing_jitter > 0.0 {
        let mut r = rng(seed, c as u64, Stream::Jitter);
        // Edges stay inside [slot − ¼ period, slot + ½ period]: no overlap, ever.
        let max_width = 0.75 * period / cfg.shape.extent(1.0);
        for (j, (p, w)) in pulses.iter_mut().zip(&mut widths).enumerate() {
            let slot = j as f64 * period;
            let lead = (slot + ns.timing_jitter * normal(&mut r)).max(slot - 0.25 * period);
            let trail = slot + cfg.width + ns.timing_jitter * normal(&mut r);
            p.start = lead;
            *w = (trail - lead).clamp(1e-3 * cfg.width, max_width);
        }
    }
    let t0 = pulses.first().map_or(0.0, |p| p.start.min(0.0));
    let train = PulseTrain::with_widths(cfg.shape, cfg.width, pulses, widths)?;
    let model = ch.neuron.model();
    // Bias noise: one current per slot, switched half a slot before its pulse.
    let segments: Vec<(f64, Yamada)> = if ns.bias_noise_rel > 0.0 {
        let mut r = rng(seed, c as u64, Stream::BiasNoise);
        let slots = ((t_end / period).ceil() as usize).max(1);
        (0..slots)
            .map(|j| {
                let f = (1.0 + ns.bias_noise_rel * normal(&mut r)).max(0.1);
                let start = if j == 0 {
                    t0
                } else {
                    (j as f64 - 0.5) * period
                };
                Ok((
                    start,
                    Yamada::new(model.params(), Bias::MilliAmps(model.current() * 1e3 * f))?,
                ))
            })
            .collect::<Result<_>>()?
    } else {
        vec![(t0, *model)]
    };
    let langevin = (ns.langevin > 0.0)
        .then(|| Langevin::new(ns.langevin, rng(seed, c as u64, Stream::Langevin)));
    let scope = (ns.detector_sigma > 0.0).then(|| Scope {
        det: OnlineDetector::new(cfg.detector),
        rng: rng(seed, c as u64, Stream::Detector),
        k: 1,
        found: Vec::new(),
    });
    Ok(ChannelRun {
        train,
        segments,
        t0,
        slots: amps.len(),
        langevin,
        scope,
    })
}

impl ArrayConfig {
    /// The run options of one channel of the array (what the one-laser integrator needs to
    /// reproduce a channel): only the spikes leave it, so the last stretch may settle
    /// analytically.
    pub fn channel_options(&self, record: Record) -> RunOptions {
        let tol = Tolerances {
            quiet: self.tol.quiet.map(|q| QuietSkip {
                settle_at_end: Some(0.5),
                ..q
            }),
            ..self.tol
        };
        RunOptions {
            tol,
            detector: self.detector,
            record,
        }
    }
}

/// Spikes per slot (a spike belongs to the slot holding its peak), from the scope when
/// there is one.
fn channel_output(scope: Option<Scope>, r: RunResult, slots: usize, period: f64) -> ChannelOutput {
    let spikes_found = match scope {
        Some(mut s) => {
            s.found.extend(s.det.finish());
            s.found
        }
        None => r.spikes,
    };
    let mut spikes = vec![0u32; slots];
    for s in spikes_found {
        let j = ((s.time / period).floor().max(0.0) as usize).min(slots.saturating_sub(1));
        if !spikes.is_empty() {
            spikes[j] += 1;
        }
    }
    ChannelOutput {
        spikes,
        trace: r.trace,
    }
}

/// One channel's run (see [`channel_run`]) on the one-laser integrator, recording as asked.
fn run_amplitudes(
    cfg: &ArrayConfig,
    c: usize,
    ch: &Channel,
    amps: &[f64],
    seed: u64,
    t_end: f64,
    record: Record,
) -> Result<ChannelOutput> {
    let ChannelRun {
        train,
        segments,
        t0,
        slots,
        mut langevin,
        mut scope,
    } = channel_run(cfg, c, ch, amps, seed, t_end)?;
    let opts = cfg.channel_options(record);
    let r = simulate_piecewise(
        &segments,
        segments[0].1.rest_state(),
        t_end,
        &train,
        &opts,
        langevin.as_mut(),
        |st| {
            if let Some(s) = scope.as_mut() {
                s.observe(st, &cfg.noise, t0, &train);
            }
        },
    )?;
    Ok(channel_output(scope, r, slots, cfg.period))
}

/// [`run_amplitudes`] without traces for several runs at once, on [`crate::lanes`]:
/// `runs[i] = (channel, device, amplitudes, noise seed)`, one output each, in order.
fn run_amplitudes_on_lanes(
    cfg: &ArrayConfig,
    runs: &[(usize, &Channel, Vec<f64>, u64)],
    t_end: f64,
) -> Result<Vec<ChannelOutput>> {
    let mut setups = runs
        .iter()
        .map(|(c, ch, amps, seed)| channel_run(cfg, *c, ch, amps, *seed, t_end))
        .collect::<Result<Vec<_>>>()?;
    let mut scopes: Vec<Option<Scope>> = setups.iter_mut().map(|s| s.scope.take()).collect();
    let mut langevins: Vec<Option<Langevin>> =
        setups.iter_mut().map(|s| s.langevin.take()).collect();
    let jobs = setups
        .iter()
        .zip(langevins.iter_mut())
        .map(|(s, noise)| Job {
            segments: &s.segments,
            y0: s.segments[0].1.rest_state(),
            t1: t_end,
            drive: &s.train,
            noise: noise.as_mut(),
        })
        .collect();
    let opts = cfg.channel_options(Record::None);
    // Without a scope nothing watches the steps: a closure that does nothing lets the
    // compiler drop the step records it would be handed.
    let results = if scopes.iter().all(Option::is_none) {
        simulate_lanes(jobs, &opts, |_, _| {})?
    } else {
        simulate_lanes(jobs, &opts, |i, st| {
            if let Some(s) = scopes[i].as_mut() {
                s.observe(st, &cfg.noise, setups[i].t0, &setups[i].train);
            }
        })?
    };
    Ok(results
        .into_iter()
        .zip(scopes)
        .zip(&setups)
        .map(|((r, scope), s)| channel_output(scope, r, s.slots, cfg.period))
        .collect())
}

/// The standard speed workload's inputs: `samples × channels` values in [0, 2·V_th) from a
/// fixed hash, so about half the samples spike.
pub fn standard_workload(channels: usize, samples: usize, v_th: f64) -> Vec<Vec<f64>> {
    (0..samples)
        .map(|j| {
            (0..channels)
                .map(|c| {
                    // SplitMix64 of (j, c): deterministic, no RNG state to share.
                    let mut z = ((j as u64) << 32 | c as u64).wrapping_add(0x9E37_79B9_7F4A_7C15);
                    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
                    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
                    z ^= z >> 31;
                    2.0 * v_th * (z >> 11) as f64 / (1u64 << 53) as f64
                })
                .collect()
        })
        .collect()
}
