//! `photonav energy`: power, latency and energy per inference of the laser layer.

use anyhow::Result;
use dfbsa::energy::{EYERISS_LATENCY_PS, POPSAN_ENERGY_NJ};
use dfbsa::{Bias, DeviceParams, EnergyModel, Neuron};
use serde_json::json;

/// Arguments of `photonav energy` (defaults: the paper's operating point).
#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct EnergyArgs {
    /// Gain-region voltage, V.
    #[arg(long, value_name = "V", default_value_t = 1.097)]
    gain_voltage: f64,
    /// Gain-region current, mA.
    #[arg(long, value_name = "MA", default_value_t = 27.9)]
    gain_current_ma: f64,
    /// Saturable-absorber reverse-bias voltage, V.
    #[arg(long, value_name = "V", default_value_t = 0.76)]
    sa_voltage: f64,
    /// Saturable-absorber current, mA.
    #[arg(long, value_name = "MA", default_value_t = 1.93)]
    sa_current_ma: f64,
    /// Number of lasers in the array, one per layer-2 neuron (the paper's 128; the bundled
    /// 256 × 256 model needs 256).
    #[arg(long, value_name = "N", default_value_t = 128)]
    devices: usize,
    /// Self-pulsation frequency that sets the latency, GHz.
    #[arg(
        long,
        value_name = "GHZ",
        default_value_t = 5.23,
        conflicts_with = "model_bias_ma"
    )]
    frequency_ghz: f64,
    /// Take the frequency from the Yamada model (Table 1) at this bias, mA, instead.
    #[arg(long, value_name = "MA")]
    model_bias_ma: Option<f64>,
    /// Print one JSON object only.
    #[arg(long)]
    json: bool,
}

/// Runs `photonav energy`.
pub fn run(a: &EnergyArgs) -> Result<()> {
    let mut m = EnergyModel {
        gain_voltage_v: a.gain_voltage,
        gain_current_ma: a.gain_current_ma,
        sa_voltage_v: a.sa_voltage,
        sa_current_ma: a.sa_current_ma,
        devices: a.devices,
        frequency_ghz: a.frequency_ghz,
    };
    if let Some(ma) = a.model_bias_ma {
        if !(ma.is_finite() && ma > 0.0) {
            anyhow::bail!("--model-bias-ma = {ma} must be > 0");
        }
        m = m.with_frequency_of(&Neuron::new(&DeviceParams::default(), Bias::MilliAmps(ma))?)?;
    }
    let r = m.report()?;
    if a.json {
        println!(
            "{}",
            json!({
                "chip_power_mw": r.chip_power_mw,
                "array_power_w": r.array_power_w,
                "latency_ps": r.latency_ps,
                "energy_nj_per_inference": r.energy_nj_per_inference,
            })
        );
    } else {
        println!(
            "chip power    {:.2} mW  ({} V × {} mA + {} V × {} mA)",
            r.chip_power_mw, m.gain_voltage_v, m.gain_current_ma, m.sa_voltage_v, m.sa_current_ma
        );
        println!(
            "array power   {:.3} W  ({} devices)",
            r.array_power_w, m.devices
        );
        println!(
            "latency       {:.2} ps  (1 / {:.3} GHz)",
            r.latency_ps, m.frequency_ghz
        );
        println!(
            "energy        {:.3} nJ per inference",
            r.energy_nj_per_inference
        );
        println!(
            "vs Eyeriss {EYERISS_LATENCY_PS} ps/inf: {:.1}× lower latency; vs PopSAN {:.2} µJ/inf: {:.0}× less energy",
            EYERISS_LATENCY_PS / r.latency_ps,
            POPSAN_ENERGY_NJ / 1e3,
            POPSAN_ENERGY_NJ / r.energy_nj_per_inference
        );
    }
    Ok(())
}
