//! The laser as a neuron: threshold current, regime, self-pulsation frequency, excitation
//! threshold, refractory period and temporal integration — all computed from the model.
//!
//! Probing experiments start from the resting state ([`Yamada::rest_state`]) with the
//! first pulse at [`PROBE_ONSET`] and watch for [`PROBE_WATCH`] after the last pulse.

use crate::detect::Detector;
use crate::drive::{Pulse, PulseShape, PulseTrain};
use crate::error::{Error, Result};
use crate::integrate::Tolerances;
use crate::model::Yamada;
use crate::params::{Bias, DeviceParams};
use crate::sim::{Record, RunOptions, RunResult, simulate};
use rayon::prelude::*;

/// Time of the first probe pulse after the start of a probing run, s.
pub const PROBE_ONSET: f64 = 0.2e-9;
/// How long a probing run watches after the last pulse ends, s.
pub const PROBE_WATCH: f64 = 3e-9;
/// Largest pulse amplitude probed when searching for an excitation threshold, photons.
pub const MAX_PROBE_AMPLITUDE: f64 = 1e7;

/// The dynamical regime of a laser at its bias.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Regime {
    /// At rest, and no input pulse (up to [`MAX_PROBE_AMPLITUDE`]) gives an all-or-none
    /// spike: the response grows gradually with the input (below the excitable window).
    Quiescent,
    /// At rest, and pulses above a sharp threshold give a full spike (all-or-none).
    Excitable {
        /// Excitation threshold for a 100 ps rectangular pulse, photons.
        threshold_photons: f64,
    },
    /// Spiking on its own at a steady rate.
    SelfPulsing {
        /// Pulsation frequency, Hz.
        frequency_hz: f64,
    },
    /// Lasing steadily (stimulated emission dominates, no pulsation).
    ContinuousWave,
}

impl Regime {
    /// A short lower-case name ("quiescent", "excitable", "self-pulsing", "cw").
    pub fn name(&self) -> &'static str {
        match self {
            Regime::Quiescent => "quiescent",
            Regime::Excitable { .. } => "excitable",
            Regime::SelfPulsing { .. } => "self-pulsing",
            Regime::ContinuousWave => "cw",
        }
    }
}

/// One injection pulse's outcome in [`Neuron::respond`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PulseResponse {
    /// Peak injected photons of the pulse.
    pub amplitude: f64,
    /// Spikes whose peak falls between this pulse's onset and the next one's.
    pub spikes: usize,
    /// Largest S − S_ext in that window, photons.
    pub peak_photons: f64,
}

/// A laser at a bias, with the integrator and detector settings used to probe it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Neuron {
    model: Yamada,
    opts: RunOptions,
}

impl Neuron {
    /// A neuron with `params` at `bias` and default tolerances and detector.
    pub fn new(params: &DeviceParams, bias: Bias) -> Result<Neuron> {
        Ok(Neuron {
            model: Yamada::new(params, bias)?,
            opts: RunOptions::default(),
        })
    }

    /// The same neuron with other run options (tolerances, detector); recording is ignored.
    pub fn with_options(mut self, opts: RunOptions) -> Neuron {
        self.opts = RunOptions {
            record: Record::None,
            ..opts
        };
        self
    }

    /// The same neuron with another spike detector.
    pub fn with_detector(mut self, detector: Detector) -> Neuron {
        self.opts.detector = detector;
        self
    }

    /// The same neuron with other integrator tolerances.
    pub fn with_tolerances(mut self, tol: Tolerances) -> Neuron {
        self.opts.tol = tol;
        self
    }

    /// The underlying rate-equation model.
    pub fn model(&self) -> &Yamada {
        &self.model
    }

    /// The run options used by the probes.
    pub fn options(&self) -> &RunOptions {
        &self.opts
    }

    /// Threshold current of the device, mA.
    pub fn threshold_current_ma(&self) -> f64 {
        self.model.threshold_current() * 1e3
    }

    /// Bias current, mA.
    pub fn bias_ma(&self) -> f64 {
        self.model.current() * 1e3
    }

    /// Runs a pulse train from rest over [0, t_end], recording as asked.
    pub fn run(&self, train: &PulseTrain, t_end: f64, record: Record) -> Result<RunResult> {
        let opts = RunOptions {
            record,
            ..self.opts
        };
        simulate(
            &self.model,
            self.model.rest_state(),
            0.0,
            t_end,
            train,
            &opts,
            None,
            |_| {},
        )
    }

    /// Drives the neuron from rest with `train` until `t_end` and reports, per pulse, the
    /// spikes and the peak output between its onset and the next pulse's.
    pub fn respond(&self, train: &PulseTrain, t_end: f64) -> Result<Vec<PulseResponse>> {
        let pulses = train.pulses();
        let mut peaks = vec![f64::NEG_INFINITY; pulses.len()];
        let window = |t: f64| pulses.partition_point(|p| p.start <= t).checked_sub(1);
        let r = simulate(
            &self.model,
            self.model.rest_state(),
            0.0,
            t_end,
            train,
            &self.opts,
            None,
            |st| {
                if let Some(i) = window(st.t) {
                    peaks[i] = peaks[i].max(st.y.s - st.s_ext);
                }
            },
        )?;
        let mut out: Vec<PulseResponse> = pulses
            .iter()
            .zip(peaks)
            .map(|(p, pk)| PulseResponse {
                amplitude: p.amplitude,
                spikes: 0,
                peak_photons: pk.max(0.0),
            })
            .collect();
        for s in &r.spikes {
            if let Some(i) = window(s.time) {
                out[i].spikes += 1;
            }
        }
        Ok(out)
    }

    /// Spikes produced by pulses of `amplitudes` starting at `starts` (from rest).
    fn probe(&self, shape: PulseShape, width: f64, pulses: &[(f64, f64)]) -> Result<RunResult> {
        let train = PulseTrain::new(
            shape,
            width,
            pulses
                .iter()
                .map(|&(start, amplitude)| Pulse { start, amplitude })
                .collect(),
        )?;
        let last = pulses.iter().map(|p| p.0).fold(0.0, f64::max);
        self.run(
            &train,
            last + shape.extent(width) + PROBE_WATCH,
            Record::None,
        )
    }

    /// Largest S − S_ext after a single pulse, and whether it was a spike.
    fn single(&self, shape: PulseShape, width: f64, amplitude: f64) -> Result<(bool, f64)> {
        let train = PulseTrain::new(
            shape,
            width,
            vec![Pulse {
                start: PROBE_ONSET,
                amplitude,
            }],
        )?;
        let r = self.respond(&train, PROBE_ONSET + shape.extent(width) + PROBE_WATCH)?;
        Ok((r[0].spikes > 0, r[0].peak_photons))
    }

    /// True when a single pulse of `amplitude` photons fires the neuron from rest.
    pub fn fires(&self, shape: PulseShape, width: f64, amplitude: f64) -> Result<bool> {
        Ok(self.single(shape, width, amplitude)?.0)
    }

    /// The excitation threshold: the smallest peak S_ext of a single pulse (shape, width)
    /// that fires the neuron from rest, by bisection to 0.01 % (photons). Errors when even
    /// [`MAX_PROBE_AMPLITUDE`] does not fire, or when the neuron fires with no input.
    pub fn excitation_threshold(&self, shape: PulseShape, width: f64) -> Result<f64> {
        if self.fires(shape, width, 0.0)? {
            return Err(Error::NotFound(format!(
                "no excitation threshold at {:.3} mA: the laser spikes without input",
                self.bias_ma()
            )));
        }
        let (mut lo, mut hi) = (0.0, 1e3);
        while !self.fires(shape, width, hi)? {
            lo = hi;
            hi *= 2.0;
            if hi > MAX_PROBE_AMPLITUDE {
                return Err(Error::NotFound(format!(
                    "no excitation threshold at {:.3} mA: pulses up to {MAX_PROBE_AMPLITUDE:e} \
                     photons do not fire",
                    self.bias_ma()
                )));
            }
        }
        while hi - lo > 1e-4 * hi {
            let mid = 0.5 * (lo + hi);
            if self.fires(shape, width, mid)? {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        Ok(hi)
    }

    /// The self-pulsation frequency (Hz), or `None` when the laser does not pulse on its
    /// own. Starts from rest with a small kick, lets 15 ns of transient pass and counts
    /// spikes over the next 25 ns (those that peak before the end).
    pub fn self_pulsation_frequency(&self) -> Result<Option<f64>> {
        Ok(self.free_run()?.0)
    }

    fn free_run(&self) -> Result<(Option<f64>, RunResult)> {
        const SETTLE: f64 = 15e-9;
        const WATCH: f64 = 25e-9;
        let mut y0 = self.model.rest_state();
        // Above the saddle-node the "rest" state is an unstable fixed point: kick it.
        y0.s *= 1.5;
        let r = simulate(
            &self.model,
            y0,
            0.0,
            SETTLE + WATCH,
            &crate::drive::NoDrive,
            &self.opts,
            None,
            |_| {},
        )?;
        let late: Vec<f64> = r
            .spikes
            .iter()
            .map(|s| s.time)
            // A spike still rising when the run ends is reported with the run's end as its
            // time: not its peak, so it would shorten the last interval (by up to a period).
            .filter(|&t| (SETTLE..SETTLE + WATCH).contains(&t))
            .collect();
        let f = if late.len() >= 3 {
            Some((late.len() - 1) as f64 / (late[late.len() - 1] - late[0]))
        } else {
            None
        };
        Ok((f, r))
    }

    /// The regime at this bias (see [`Regime`]); excitability is probed with 100 ps
    /// rectangular pulses.
    pub fn regime(&self) -> Result<Regime> {
        let (f, r) = self.free_run()?;
        if let Some(frequency_hz) = f {
            return Ok(Regime::SelfPulsing { frequency_hz });
        }
        // Lasing: cavity losses fed mostly by stimulated, not spontaneous, emission.
        let loss = r.end.s / self.model.params().photon_lifetime;
        if loss > 100.0 * self.model.spontaneous_rate(r.end.n1) {
            return Ok(Regime::ContinuousWave);
        }
        let (shape, width) = (PulseShape::Rectangular, 100e-12);
        let threshold = match self.excitation_threshold(shape, width) {
            Ok(t) => t,
            Err(Error::NotFound(_)) => return Ok(Regime::Quiescent),
            Err(e) => return Err(e),
        };
        // All-or-none: just above threshold the response jumps to a full spike. Below the
        // excitable window it only grows gradually and crosses the detector level.
        let (_, below) = self.single(shape, width, threshold * 0.99)?;
        let (_, above) = self.single(shape, width, threshold * 1.01)?;
        if above > 2.0 * below {
            Ok(Regime::Excitable {
                threshold_photons: threshold,
            })
        } else {
            Ok(Regime::Quiescent)
        }
    }

    /// The absolute refractory period: after a first pulse of `amplitude` fires a spike, the
    /// shortest delay from that spike's peak to the onset of a second, identical pulse that
    /// still fires (bisection to 1 ps), s.
    pub fn refractory_period(&self, shape: PulseShape, width: f64, amplitude: f64) -> Result<f64> {
        let first = self.probe(shape, width, &[(PROBE_ONSET, amplitude)])?;
        let Some(spike) = first.spikes.first() else {
            return Err(Error::NotFound(format!(
                "refractory period: a pulse of {amplitude:e} photons does not fire"
            )));
        };
        let t_spike = spike.time;
        let min_delay = (PROBE_ONSET + shape.extent(width) - t_spike).max(0.0);
        let fires_after = |d: f64| -> Result<bool> {
            let onset = t_spike + d;
            let r = self.probe(
                shape,
                width,
                &[(PROBE_ONSET, amplitude), (onset, amplitude)],
            )?;
            Ok(r.spikes.iter().any(|s| s.time > onset))
        };
        let (mut lo, mut hi) = (min_delay, 10e-9);
        if !fires_after(hi)? {
            return Err(Error::NotFound(
                "refractory period: no second spike within 10 ns".into(),
            ));
        }
        if fires_after(lo)? {
            return Ok(lo);
        }
        while hi - lo > 1e-12 {
            let mid = 0.5 * (lo + hi);
            if fires_after(mid)? {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        Ok(hi)
    }

    /// True when two pulses of `amplitude`, onsets `separation` apart, make the neuron
    /// spike (temporal integration when each alone is sub-threshold).
    pub fn pair_fires(
        &self,
        shape: PulseShape,
        width: f64,
        amplitude: f64,
        separation: f64,
    ) -> Result<bool> {
        let r = self.probe(
            shape,
            width,
            &[
                (PROBE_ONSET, amplitude),
                (PROBE_ONSET + separation, amplitude),
            ],
        )?;
        Ok(!r.spikes.is_empty())
    }

    /// The temporal-integration window: the largest onset separation at which two pulses of
    /// `amplitude` still fire (bisection to 1 ps, searched up to 10 ns), s; `None` when
    /// they do not fire even back to back.
    pub fn integration_window(
        &self,
        shape: PulseShape,
        width: f64,
        amplitude: f64,
    ) -> Result<Option<f64>> {
        let (mut lo, mut hi) = (shape.extent(width), 10e-9);
        if !self.pair_fires(shape, width, amplitude, lo)? {
            return Ok(None);
        }
        if self.pair_fires(shape, width, amplitude, hi)? {
            return Ok(Some(hi));
        }
        while hi - lo > 1e-12 {
            let mid = 0.5 * (lo + hi);
            if self.pair_fires(shape, width, amplitude, mid)? {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Ok(Some(lo))
    }
}

/// One point of a bias sweep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BiasPoint {
    /// Bias current, mA.
    pub bias_ma: f64,
    /// Regime at that bias.
    pub regime: Regime,
}

impl BiasPoint {
    /// Self-pulsation frequency, Hz (0 unless self-pulsing).
    pub fn frequency_hz(&self) -> f64 {
        match self.regime {
            Regime::SelfPulsing { frequency_hz } => frequency_hz,
            _ => 0.0,
        }
    }
}

/// Regime and self-pulsation frequency at each bias in `biases_ma` (in parallel).
pub fn sweep_bias(params: &DeviceParams, biases_ma: &[f64]) -> Result<Vec<BiasPoint>> {
    biases_ma
        .par_iter()
        .map(|&ma| {
            let regime = Neuron::new(params, Bias::MilliAmps(ma))?.regime()?;
            Ok(BiasPoint {
                bias_ma: ma,
                regime,
            })
        })
        .collect()
}
