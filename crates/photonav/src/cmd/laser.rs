//! `photonav laser`: the DFB-SA laser neuron (Yamada model) from the command line.

use anyhow::{Result, bail};
use dfbsa::{Bias, DeviceFile, DeviceParams, Neuron, PulseShape};
use lab::laser::DeviceChoice;
use serde_json::json;
use std::path::PathBuf;

/// Arguments of `photonav laser`.
#[derive(clap::Args)]
pub struct LaserArgs {
    #[command(subcommand)]
    command: LaserCommand,
}

#[derive(clap::Subcommand)]
enum LaserCommand {
    /// Drive the laser with rectangular pulses and report, per pulse, whether it spiked.
    Respond(RespondArgs),
    /// Find the excitation threshold (peak injected photons) of one pulse by bisection.
    Threshold(ThresholdArgs),
    /// Self-pulsation frequency at a bias current (0 when not self-pulsing).
    Pulsation(PulsationArgs),
    /// Write the neuron figures (threshold, integration, refractory, frequency vs bias,
    /// Fig. 4-style panel) as PNG + SVG.
    Demo(DemoArgs),
}

/// Device and bias options shared by the subcommands.
#[derive(clap::Args)]
struct DeviceOpts {
    /// Device parameter file (TOML; Table 1 of the paper when omitted).
    #[arg(long, value_name = "FILE")]
    device: Option<PathBuf>,
    /// Gain-region bias as a fraction of the threshold current [default: 0.95, or the
    /// device file's bias].
    #[arg(long, value_name = "F", conflicts_with = "bias_ma")]
    bias_frac: Option<f64>,
    /// Gain-region bias in mA (instead of --bias-frac).
    #[arg(long, value_name = "MA")]
    bias_ma: Option<f64>,
}

impl DeviceOpts {
    fn choice(&self) -> DeviceChoice {
        DeviceChoice {
            device: self.device.clone(),
            bias_ma: self.bias_ma,
            bias_frac: self.bias_frac,
        }
    }

    fn neuron(&self) -> Result<Neuron> {
        self.choice().neuron()
    }
}

fn parse_shape(s: &str) -> Result<PulseShape, String> {
    match s {
        "rect" | "rectangular" => Ok(PulseShape::Rectangular),
        "gauss" | "gaussian" => Ok(PulseShape::Gaussian),
        _ => Err(format!("unknown pulse shape '{s}' (use rect or gaussian)")),
    }
}

fn width_s(width_ps: f64) -> Result<f64> {
    if !(width_ps.is_finite() && width_ps > 0.0) {
        bail!("--width-ps = {width_ps} must be > 0");
    }
    Ok(width_ps * 1e-12)
}

#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
struct RespondArgs {
    #[command(flatten)]
    device: DeviceOpts,
    /// Pulse width, ps.
    #[arg(long, value_name = "PS", default_value_t = 100.0)]
    width_ps: f64,
    /// Pulse period (time between pulse onsets), ns; must exceed the width.
    #[arg(long, value_name = "NS", default_value_t = 5.0)]
    period_ns: f64,
    /// Peak injected photons S_ext of each pulse, comma-separated.
    #[arg(
        long,
        value_name = "A,B,...",
        value_delimiter = ',',
        default_value = "4000,8000,17600"
    )]
    amplitudes: Vec<f64>,
    /// Print one JSON object only.
    #[arg(long)]
    json: bool,
}

#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
struct ThresholdArgs {
    #[command(flatten)]
    device: DeviceOpts,
    /// Pulse width, ps (FWHM for Gaussian pulses).
    #[arg(long, value_name = "PS", default_value_t = 100.0)]
    width_ps: f64,
    /// Pulse shape: rect or gaussian.
    #[arg(long, value_parser = parse_shape, default_value = "rect")]
    shape: PulseShape,
    /// Print one JSON object only.
    #[arg(long)]
    json: bool,
}

#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
struct PulsationArgs {
    /// Device parameter file (TOML; Table 1 of the paper when omitted).
    #[arg(long, value_name = "FILE")]
    device: Option<PathBuf>,
    /// Gain-region bias current, mA.
    #[arg(long, value_name = "MA", default_value_t = 90.0)]
    bias_ma: f64,
    /// Print one JSON object only.
    #[arg(long)]
    json: bool,
}

#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
struct DemoArgs {
    #[command(flatten)]
    device: DeviceOpts,
    /// Output folder for the figures.
    #[arg(long, value_name = "DIR", default_value = "laser-demo")]
    out: PathBuf,
    /// Inputs of the Fig. 4-style panel, in units of V_th (one pulse per 5 ns sample).
    #[arg(
        long,
        value_name = "U,U,...",
        value_delimiter = ',',
        default_value = "0.4,1.3,0.9,0.0,2.0,0.7,1.1"
    )]
    train: Vec<f64>,
}

/// Runs `photonav laser`.
pub fn run(args: &LaserArgs) -> Result<()> {
    match &args.command {
        LaserCommand::Respond(a) => respond(a),
        LaserCommand::Threshold(a) => threshold(a),
        LaserCommand::Pulsation(a) => pulsation(a),
        LaserCommand::Demo(a) => demo(a),
    }
}

fn respond(a: &RespondArgs) -> Result<()> {
    let (n, r) = lab::laser::respond(&a.device.choice(), a.width_ps, a.period_ns, &a.amplitudes)?;
    if a.json {
        let pulses: Vec<_> = r
            .iter()
            .map(|p| json!({"amplitude": p.amplitude, "spiked": p.spikes > 0, "peak_photons": p.peak_photons}))
            .collect();
        println!(
            "{}",
            json!({"threshold_current_ma": n.threshold_current_ma(), "pulses": pulses})
        );
    } else {
        println!(
            "I_th = {:.3} mA, bias {:.3} mA ({:.3} I_th), {} ps pulses every {} ns",
            n.threshold_current_ma(),
            n.bias_ma(),
            n.bias_ma() / n.threshold_current_ma(),
            a.width_ps,
            a.period_ns
        );
        for p in &r {
            println!(
                "  S_ext {:>12.1} photons -> {:<8} peak output {:.4e} photons",
                p.amplitude,
                if p.spikes > 0 { "spike" } else { "no spike" },
                p.peak_photons
            );
        }
    }
    Ok(())
}

fn threshold(a: &ThresholdArgs) -> Result<()> {
    let n = a.device.neuron()?;
    let t = n.excitation_threshold(a.shape, width_s(a.width_ps)?)?;
    if a.json {
        println!("{}", json!({"excitation_threshold_photons": t}));
    } else {
        println!(
            "excitation threshold at {:.3} mA ({:.3} I_th), {} ps {:?} pulse: {t:.1} photons",
            n.bias_ma(),
            n.bias_ma() / n.threshold_current_ma(),
            a.width_ps,
            a.shape
        );
    }
    Ok(())
}

fn pulsation(a: &PulsationArgs) -> Result<()> {
    if !(a.bias_ma.is_finite() && a.bias_ma > 0.0) {
        bail!("--bias-ma = {} must be > 0", a.bias_ma);
    }
    let params = match &a.device {
        Some(p) => DeviceFile::load(p)?.params,
        None => DeviceParams::default(),
    };
    let n = Neuron::new(&params, Bias::MilliAmps(a.bias_ma))?;
    let f = n.self_pulsation_frequency()?.unwrap_or(0.0) / 1e9;
    if a.json {
        println!("{}", json!({"frequency_ghz": f}));
    } else if f > 0.0 {
        println!(
            "{:.3} mA ({:.3} I_th): self-pulsing at {f:.3} GHz",
            a.bias_ma,
            a.bias_ma / n.threshold_current_ma()
        );
    } else {
        let regime = n.regime()?;
        println!(
            "{:.3} mA ({:.3} I_th): not self-pulsing ({})",
            a.bias_ma,
            a.bias_ma / n.threshold_current_ma(),
            regime.name()
        );
    }
    Ok(())
}

fn demo(a: &DemoArgs) -> Result<()> {
    let d = lab::laser::demo(&lab::laser::DemoOptions {
        device: a.device.choice(),
        out: a.out.clone(),
        train: a.train.clone(),
    })?;
    println!(
        "bias {:.3} mA ({:.3} I_th), excitation threshold {:.1} photons",
        d.bias_ma,
        d.bias_ma / d.threshold_current_ma,
        d.threshold_photons
    );
    for p in &d.written {
        println!("wrote {}", p.display());
    }
    Ok(())
}
