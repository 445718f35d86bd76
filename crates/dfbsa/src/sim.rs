//! One simulation run: integrate, detect spikes on S − S_ext, optionally record a trace.

use crate::detect::{Detector, OnlineDetector, Spike};
use crate::drive::Drive;
use crate::error::{Error, Result};
use crate::integrate::{Integrator, Stats, StepInfo, Tolerances};
use crate::model::{State, Yamada};
use crate::noise::Langevin;

/// A recorded time series of one laser (uniformly sampled, or at every integrator step).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trace {
    /// Times, s.
    pub t: Vec<f64>,
    /// Injected photons S_ext.
    pub s_ext: Vec<f64>,
    /// Intracavity photons S.
    pub s: Vec<f64>,
    /// Gain-region carrier density N₁, m⁻³.
    pub n1: Vec<f64>,
    /// Absorber carrier density N₂, m⁻³.
    pub n2: Vec<f64>,
}

impl Trace {
    fn push(&mut self, t: f64, y: &State, s_ext: f64) {
        self.t.push(t);
        self.s_ext.push(s_ext);
        self.s.push(y.s);
        self.n1.push(y.n1);
        self.n2.push(y.n2);
    }

    /// The laser's output above the injection, S − S_ext, per sample.
    pub fn output(&self) -> Vec<f64> {
        self.s.iter().zip(&self.s_ext).map(|(s, e)| s - e).collect()
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// True when nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

/// How to record a trace.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Record {
    /// Nothing (fastest).
    None,
    /// Every accepted integrator step (non-uniform in time).
    Steps,
    /// Uniform samples every `dt` seconds (interpolated inside steps).
    Every(f64),
}

/// Options of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunOptions {
    /// Integrator tolerances.
    pub tol: Tolerances,
    /// Spike detector.
    pub detector: Detector,
    /// Trace recording.
    pub record: Record,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            tol: Tolerances::default(),
            detector: Detector::default(),
            record: Record::None,
        }
    }
}

/// What a run produced.
#[derive(Debug, Clone, Default)]
pub struct RunResult {
    /// Detected spikes (peak time, peak of S − S_ext).
    pub spikes: Vec<Spike>,
    /// The trace, when recorded.
    pub trace: Option<Trace>,
    /// State at the end.
    pub end: State,
    /// Integrator statistics.
    pub stats: Stats,
}

fn limit_error(what: &str, e: limits::LimitError) -> Error {
    Error::Invalid {
        source_name: format!("simulation: {what}"),
        message: e.to_string(),
    }
}

/// Bounds the simulated span: it comes from the command line and from files, and a 1 s
/// window at picosecond steps would run for hours and record gigabytes.
pub(crate) fn check_span(t0: f64, t1: f64) -> Result<()> {
    limits::SIM_TIME_PS
        .check_f64((t1 - t0) * 1e12)
        .map_err(|e| limit_error("the simulated span", e))?;
    Ok(())
}

/// Simulates `model` from `y0` at `t0` to `t1` under `drive`, detecting spikes.
/// `on_step` sees every accepted step (for extra bookkeeping such as per-pulse peaks).
// Model, state, span, drive, noise and observer are all distinct inputs of one run.
#[allow(clippy::too_many_arguments)]
pub fn simulate<D: Drive + ?Sized>(
    model: &Yamada,
    y0: State,
    t0: f64,
    t1: f64,
    drive: &D,
    opts: &RunOptions,
    noise: Option<&mut Langevin>,
    on_step: impl FnMut(&StepInfo),
) -> Result<RunResult> {
    simulate_piecewise(&[(t0, *model)], y0, t1, drive, opts, noise, on_step)
}

/// [`simulate`] with the device changing along the way: `segments[i] = (start, model)`
/// holds from its start to the next segment's (the last to `t1`); starts must increase.
/// One integrator, detector and trace run through all segments, so a spike across a
/// segment boundary is one spike. Bias-current noise uses this: one bias per slot.
pub fn simulate_piecewise<D: Drive + ?Sized>(
    segments: &[(f64, Yamada)],
    y0: State,
    t1: f64,
    drive: &D,
    opts: &RunOptions,
    mut noise: Option<&mut Langevin>,
    mut on_step: impl FnMut(&StepInfo),
) -> Result<RunResult> {
    let t0 = segments.first().map_or(t1, |s| s.0);
    check_span(t0, t1)?;
    if let Record::Every(dt) = opts.record {
        // A zero, negative or NaN interval would never advance the sample clock.
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::range(
                "run options",
                "record.every",
                dt,
                "must be > 0 s",
            ));
        }
        let points = (t1 - t0) / dt;
        limits::TRACE_POINTS
            .check_f64(points)
            .and_then(|_| limits::memory("the recorded trace", points as u128, 48))
            .map_err(|e| limit_error("the recorded trace", e))?;
    }
    let mut y = y0;
    // A recorded trace shows every stretch step by step: no analytic skipping.
    let tol = match opts.record {
        Record::None => opts.tol,
        _ => Tolerances {
            quiet: None,
            ..opts.tol
        },
    };
    let mut it = Integrator::new(tol);
    let mut det = OnlineDetector::new(opts.detector);
    let mut spikes = Vec::new();
    let mut trace = match opts.record {
        Record::None => None,
        _ => {
            let mut tr = Trace::default();
            tr.push(t0, &y0, drive.s_ext(t0));
            Some(tr)
        }
    };
    // Sample k sits at t0 + k·dt (computed, not accumulated, so it does not drift).
    let mut k = 1u64;
    let sample_time = |k: u64| match opts.record {
        Record::Every(dt) => t0 + k as f64 * dt,
        _ => f64::INFINITY,
    };
    for (i, (start, model)) in segments.iter().enumerate() {
        let end = segments.get(i + 1).map_or(t1, |s| s.0).min(t1);
        if end <= *start {
            continue;
        }
        it.run(
            model,
            &mut y,
            *start,
            end,
            drive,
            noise.as_deref_mut(),
            |st| {
                if let Some(s) = det.push(st.t, st.y.s, st.s_ext) {
                    spikes.push(s);
                }
                if let Some(tr) = trace.as_mut() {
                    match opts.record {
                        Record::Steps => tr.push(st.t, &st.y, st.s_ext),
                        Record::Every(_) => loop {
                            let ts = sample_time(k);
                            if ts > st.t {
                                break;
                            }
                            let se = if ts == st.t {
                                st.s_ext
                            } else {
                                drive.s_ext(ts)
                            };
                            tr.push(ts, &st.at(ts), se);
                            k += 1;
                        },
                        Record::None => {}
                    }
                }
                on_step(st);
            },
        )?;
    }
    if let Some(s) = det.finish() {
        spikes.push(s);
    }
    Ok(RunResult {
        spikes,
        trace,
        end: y,
        stats: it.stats(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::drive::{PulseShape, PulseTrain};
    use crate::params::{Bias, DeviceParams};

    #[test]
    fn segments_of_one_device_give_the_same_spikes_as_one_run() {
        let m = Yamada::new(&DeviceParams::default(), Bias::ThresholdFraction(0.95)).unwrap();
        let train = PulseTrain::multiplexed(
            PulseShape::Rectangular,
            100e-12,
            10e-9,
            0.0,
            &[2e4, 0.0, 3e4],
        )
        .unwrap();
        let opts = RunOptions::default();
        let one = simulate(&m, m.rest_state(), 0.0, 30e-9, &train, &opts, None, |_| {}).unwrap();
        let segs = [(0.0, m), (5e-9, m), (15e-9, m), (25e-9, m)];
        let many =
            simulate_piecewise(&segs, m.rest_state(), 30e-9, &train, &opts, None, |_| {}).unwrap();
        assert_eq!(one.spikes.len(), 2);
        assert_eq!(one.spikes.len(), many.spikes.len());
        for (a, b) in one.spikes.iter().zip(&many.spikes) {
            assert!((a.time - b.time).abs() < 1e-12, "{a:?} {b:?}");
            assert!((a.peak / b.peak - 1.0).abs() < 0.01, "{a:?} {b:?}");
        }
        // A segment at a higher bias really changes the device: more carriers at its end.
        let hot = Yamada::new(&DeviceParams::default(), Bias::ThresholdFraction(0.97)).unwrap();
        let quiet =
            PulseTrain::multiplexed(PulseShape::Rectangular, 100e-12, 10e-9, 0.0, &[0.0]).unwrap();
        let a = simulate(&m, m.rest_state(), 0.0, 8e-9, &quiet, &opts, None, |_| {}).unwrap();
        let b = simulate_piecewise(
            &[(0.0, m), (2e-9, hot)],
            m.rest_state(),
            8e-9,
            &quiet,
            &opts,
            None,
            |_| {},
        )
        .unwrap();
        assert!(b.end.n1 > a.end.n1, "{:?} {:?}", a.end, b.end);
    }
}
