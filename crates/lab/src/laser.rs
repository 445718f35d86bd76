//! The DFB-SA laser neuron's experiments: bias choice, the demo figures of the paper's
//! Fig. 2 and Fig. 4, and the array speed workload.

use crate::figures::laser::{Band, FrequencyVsBias, Row, Series, Stack};
use anyhow::{Context, Result, bail};
use dfbsa::array::standard_workload;
use dfbsa::drive::{Drive, Pulse};
use dfbsa::neuron::{Regime, sweep_bias};
use dfbsa::{
    ArrayConfig, Bias, DeviceFile, DeviceParams, LaserArray, Neuron, PulseShape, PulseTrain,
    Record, Trace,
};
use plotters::style::RGBColor;
use std::path::{Path, PathBuf};

/// The default gain-region bias, as a fraction of the threshold current.
pub const DEFAULT_BIAS_FRAC: f64 = 0.95;

/// A device and its bias.
#[derive(Clone, Debug, Default)]
pub struct DeviceChoice {
    /// Device parameter file (TOML; Table 1 of the paper when `None`).
    pub device: Option<PathBuf>,
    /// Bias in mA (wins over everything).
    pub bias_ma: Option<f64>,
    /// Bias as a fraction of the threshold current, when given explicitly (it wins over
    /// the device file's bias). With neither, the file's bias or [`DEFAULT_BIAS_FRAC`].
    pub bias_frac: Option<f64>,
}

impl DeviceChoice {
    /// The device parameters and the bias its file names, if any.
    pub fn params(&self) -> Result<(DeviceParams, Option<Bias>)> {
        match &self.device {
            Some(p) => {
                let f = DeviceFile::load(p)?;
                Ok((f.params, f.bias))
            }
            None => Ok((DeviceParams::default(), None)),
        }
    }

    /// The neuron at the chosen bias.
    pub fn neuron(&self) -> Result<Neuron> {
        let (params, file_bias) = self.params()?;
        let bias = match (self.bias_ma, file_bias, self.bias_frac) {
            (Some(ma), _, _) => Bias::MilliAmps(ma),
            (None, Some(b), None) => b,
            (None, _, frac) => Bias::ThresholdFraction(frac.unwrap_or(DEFAULT_BIAS_FRAC)),
        };
        let bias_err = |field: &str, v: f64| -> Result<()> {
            if !(v.is_finite() && v > 0.0) {
                bail!("--{field} = {v} must be > 0");
            }
            Ok(())
        };
        match bias {
            Bias::MilliAmps(v) => bias_err("bias-ma", v)?,
            Bias::ThresholdFraction(v) => bias_err("bias-frac", v)?,
        }
        Ok(Neuron::new(&params, bias)?)
    }
}

/// The neuron driven by rectangular pulses of `width_ps`, one every `period_ns`, with the
/// given peak photon numbers: per pulse, whether it spiked (`photonav laser respond`).
pub fn respond(
    device: &DeviceChoice,
    width_ps: f64,
    period_ns: f64,
    amplitudes: &[f64],
) -> Result<(Neuron, Vec<dfbsa::neuron::PulseResponse>)> {
    let n = device.neuron()?;
    if !(width_ps.is_finite() && width_ps > 0.0) {
        bail!("--width-ps = {width_ps} must be > 0");
    }
    let (width, period) = (width_ps * 1e-12, period_ns * 1e-9);
    if !(period.is_finite() && period > width) {
        bail!("--period-ns = {period_ns} must be > the pulse width ({width_ps} ps)");
    }
    if amplitudes.is_empty() {
        bail!("--amplitudes: give at least one amplitude");
    }
    if let Some(v) = amplitudes.iter().find(|v| !(v.is_finite() && **v >= 0.0)) {
        bail!("--amplitudes: {v} must be >= 0 (photons)");
    }
    let train = PulseTrain::multiplexed(PulseShape::Rectangular, width, period, 0.0, amplitudes)?;
    let r = n.respond(&train, amplitudes.len() as f64 * period)?;
    Ok((n, r))
}

/// The demo figures' settings.
#[derive(Clone, Debug)]
pub struct DemoOptions {
    /// Device and bias.
    pub device: DeviceChoice,
    /// Output folder for the figures.
    pub out: PathBuf,
    /// Inputs of the Fig. 4-style panel, in units of V_th (one pulse per 5 ns sample).
    pub train: Vec<f64>,
}

impl DemoOptions {
    /// The default inputs of the Fig. 4-style panel.
    pub const DEFAULT_TRAIN: [f64; 7] = [0.4, 1.3, 0.9, 0.0, 2.0, 0.7, 1.1];

    /// The default device, bias and panel into `out`.
    pub fn defaults_into(out: &Path) -> DemoOptions {
        DemoOptions {
            device: DeviceChoice::default(),
            out: out.to_path_buf(),
            train: Self::DEFAULT_TRAIN.to_vec(),
        }
    }
}

/// What the demo drew.
#[derive(Clone, Debug)]
pub struct LaserDemo {
    /// The bias, mA.
    pub bias_ma: f64,
    /// The threshold current, mA.
    pub threshold_current_ma: f64,
    /// The excitation threshold of a 100 ps rectangular pulse, photons.
    pub threshold_photons: f64,
    /// Every file written (PNG and SVG per figure).
    pub written: Vec<PathBuf>,
}

/// Runs of the speed workload whose median [`laser_channel_samples_per_s`] reports.
pub const LASER_BENCH_RUNS: usize = 9;

/// Runs the standard speed workload (128 lasers × 100 samples of 5 ns, 100 ps rectangular
/// pulses, noiseless) [`LASER_BENCH_RUNS`] times and returns the median channel-samples per
/// second. Calibration is set-up and is not timed.
///
/// Why a median: one run takes about 0.1 s, and on a shared 2-core box single runs of the
/// same code swung 2.5× within a sitting; the median of nine is a typical run, as LSODA's
/// one long run is an average.
pub fn laser_channel_samples_per_s() -> Result<f64> {
    let array = LaserArray::new(&DeviceParams::default(), ArrayConfig::default())?;
    let inputs = standard_workload(128, 100, 1.0);
    let mut rates = Vec::with_capacity(LASER_BENCH_RUNS);
    for _ in 0..LASER_BENCH_RUNS {
        let t = std::time::Instant::now();
        let out = array.run(&inputs, Record::None)?;
        let secs = t.elapsed().as_secs_f64();
        std::hint::black_box(out);
        rates.push((128 * 100) as f64 / secs);
    }
    rates.sort_by(f64::total_cmp);
    Ok(rates[LASER_BENCH_RUNS / 2])
}

const RED: RGBColor = RGBColor(214, 39, 40);
const BLUE: RGBColor = RGBColor(31, 119, 180);
const GREEN: RGBColor = RGBColor(44, 160, 44);
const PURPLE: RGBColor = RGBColor(148, 103, 189);

/// Input points of a drive over [0, t_end]: 1 ps samples with flat runs collapsed.
fn input_points(drive: &impl Drive, t_end: f64) -> Vec<(f64, f64)> {
    let n = (t_end / 1e-12).round() as usize;
    let mut pts: Vec<(f64, f64)> = Vec::new();
    for i in 0..=n {
        let t = i as f64 * 1e-12;
        let v = drive.s_ext(t);
        let len = pts.len();
        if len >= 2 && pts[len - 1].1 == v && pts[len - 2].1 == v {
            pts[len - 1] = (t * 1e9, v);
        } else {
            pts.push((t * 1e9, v));
        }
    }
    pts
}

fn series(label: &str, color: RGBColor, t: &[f64], v: impl Iterator<Item = f64>) -> Series {
    Series {
        label: label.into(),
        color,
        points: t.iter().map(|t| t * 1e9).zip(v).collect(),
    }
}

/// The injected-light and output rows every laser figure starts with.
fn io_rows(train: &PulseTrain, t_end: f64, tr: &Trace) -> Vec<Row> {
    vec![
        Row {
            y_label: "Injected S_ext (photons)".into(),
            series: vec![Series {
                label: String::new(),
                color: RED,
                points: input_points(train, t_end),
            }],
        },
        Row {
            y_label: "Output S − S_ext (photons)".into(),
            series: vec![series("", BLUE, &tr.t, tr.output().into_iter())],
        },
    ]
}

/// Input / output panels for a pulse train (Fig. 2(e)–(g) style).
fn io_figure(n: &Neuron, title: &str, train: &PulseTrain, t_end: f64) -> Result<Stack> {
    let r = n.run(train, t_end, Record::Steps)?;
    Ok(Stack {
        title: title.into(),
        x_label: "Time (ns)".into(),
        rows: io_rows(train, t_end, &r.trace.unwrap_or_default()),
    })
}

/// Input, output and both carrier densities (Fig. 4 style).
fn fig4_panel(train: &PulseTrain, t_end: f64, tr: &Trace) -> Stack {
    let mut rows = io_rows(train, t_end, tr);
    rows.push(Row {
        y_label: "N1 (m⁻³)".into(),
        series: vec![series("", GREEN, &tr.t, tr.n1.iter().copied())],
    });
    rows.push(Row {
        y_label: "N2 (m⁻³)".into(),
        series: vec![series("", PURPLE, &tr.t, tr.n2.iter().copied())],
    });
    Stack {
        title: "DFB-SA laser driven by a sample train (Fig. 4 style)".into(),
        x_label: "Time (ns)".into(),
        rows,
    }
}

fn train_of(shape: PulseShape, width: f64, pulses: &[(f64, f64)]) -> Result<PulseTrain> {
    Ok(PulseTrain::new(
        shape,
        width,
        pulses
            .iter()
            .map(|&(start, amplitude)| Pulse { start, amplitude })
            .collect(),
    )?)
}

/// Writes the neuron figures (Fig. 2(e)–(g), frequency against bias, a Fig. 4-style
/// panel) into `a.out`.
pub fn demo(a: &DemoOptions) -> Result<LaserDemo> {
    let n = a.device.neuron()?;
    let rect = PulseShape::Rectangular;
    let w = 100e-12;
    let thr = n
        .excitation_threshold(rect, w)
        .context("calibrating the excitation threshold")?;
    let out = &a.out;
    let mut written = Vec::new();
    let mut save =
        |fig: &dyn Fn(&std::path::Path) -> Result<(PathBuf, PathBuf)>, stem: &str| -> Result<()> {
            let (png, svg) = fig(&out.join(stem))?;
            written.push(png);
            written.push(svg);
            Ok(())
        };

    // (e) threshold: sub-threshold, just above, and twice the threshold.
    let tr = train_of(
        rect,
        w,
        &[
            (0.5e-9, 0.8 * thr),
            (3.5e-9, 1.05 * thr),
            (6.5e-9, 2.0 * thr),
        ],
    )?;
    let f = io_figure(
        &n,
        &format!("Threshold: 0.8×, 1.05×, 2× the excitation threshold ({thr:.0} photons)"),
        &tr,
        9e-9,
    )?;
    save(&|p| crate::figures::save(&f, p), "fig2e_threshold")?;

    // (f) temporal integration: one sub-threshold pulse, a pair 0.5 ns apart, a pair 3 ns apart.
    let s = 0.7 * thr;
    let tr = train_of(
        rect,
        w,
        &[
            (0.5e-9, s),
            (4.0e-9, s),
            (4.5e-9, s),
            (8.0e-9, s),
            (11.0e-9, s),
        ],
    )?;
    let f = io_figure(
        &n,
        "Temporal integration: 0.7× threshold pulses, single / 0.5 ns apart / 3 ns apart",
        &tr,
        14e-9,
    )?;
    save(&|p| crate::figures::save(&f, p), "fig2f_integration")?;

    // (g) refractory period: pairs of 2× pulses, second one 0.8 ns and 3 ns after the first.
    let big = 2.0 * thr;
    let refr = n.refractory_period(rect, w, big)?;
    let tr = train_of(
        rect,
        w,
        &[(0.5e-9, big), (1.4e-9, big), (5.0e-9, big), (8.0e-9, big)],
    )?;
    let f = io_figure(
        &n,
        &format!(
            "Refractory period: 2× pulses 0.9 ns and 3 ns apart (absolute refractory {:.2} ns)",
            refr * 1e9
        ),
        &tr,
        11e-9,
    )?;
    save(&|p| crate::figures::save(&f, p), "fig2g_refractory")?;

    // Frequency vs bias with regimes shaded.
    let (params, _) = a.device.params()?;
    let ith = params.threshold_current() * 1e3;
    let biases: Vec<f64> = (0..=140).map(|i| 40.0 + 0.5 * i as f64).collect();
    let sweep = sweep_bias(&params, &biases)?;
    let color = |r: &Regime| match r {
        Regime::Quiescent => RGBColor(190, 190, 190),
        Regime::Excitable { .. } => RGBColor(120, 200, 120),
        Regime::SelfPulsing { .. } => RGBColor(250, 180, 90),
        Regime::ContinuousWave => RGBColor(140, 170, 230),
    };
    let bands: Vec<Band> = sweep
        .iter()
        .map(|p| Band {
            from_ma: p.bias_ma - 0.25,
            to_ma: p.bias_ma + 0.25,
            name: p.regime.name().into(),
            color: color(&p.regime),
        })
        .collect();
    let points: Vec<(f64, f64)> = sweep
        .iter()
        .filter(|p| p.frequency_hz() > 0.0)
        .map(|p| (p.bias_ma, p.frequency_hz() / 1e9))
        .collect();
    let f = FrequencyVsBias {
        title: "Self-pulsation frequency vs bias (Yamada model, Table 1)".into(),
        points,
        bands,
        threshold_ma: ith,
    };
    save(&|p| crate::figures::save(&f, p), "frequency_vs_bias")?;

    // Fig. 4-style panel for the chosen train (u in units of V_th = the threshold).
    if let Some(v) = a.train.iter().find(|v| !(v.is_finite() && **v >= 0.0)) {
        bail!("--train: {v} must be >= 0");
    }
    let amps: Vec<f64> = a.train.iter().map(|u| u * thr).collect();
    let period = 5e-9;
    let train = PulseTrain::multiplexed(rect, w, period, 0.0, &amps)?;
    let t_end = amps.len() as f64 * period;
    let r = n.run(&train, t_end, Record::Steps)?;
    let f = fig4_panel(&train, t_end, &r.trace.unwrap_or_default());
    save(&|p| crate::figures::save(&f, p), "fig4_panel")?;

    Ok(LaserDemo {
        bias_ma: n.bias_ma(),
        threshold_current_ma: ith,
        threshold_photons: thr,
        written,
    })
}
