//! Energy and latency of the laser layer, as the paper estimates them (Section 3):
//! chip power V_g·I_g + V_sa·I_sa, array power N × chip power, latency 1/f_self-pulsation,
//! energy per inference = array power × latency.
//!
//! Paper defaults: 1.097 V × 27.9 mA + 0.76 V × 1.93 mA = 32.07 mW per chip, 4.10 W for
//! 128, 5.23 GHz → 191.20 ps, 0.78 nJ per inference.

use crate::error::{Error, Result};
use crate::neuron::Neuron;

/// Inference latency of the Eyeriss architecture quoted by the paper, ps.
pub const EYERISS_LATENCY_PS: f64 = 2083.0;
/// Energy per inference of the PopSAN architecture quoted by the paper, nJ.
pub const POPSAN_ENERGY_NJ: f64 = 11_980.0;

/// Electrical operating point of one chip and the size of the array.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnergyModel {
    /// Gain-region voltage, V.
    pub gain_voltage_v: f64,
    /// Gain-region current, mA.
    pub gain_current_ma: f64,
    /// Saturable-absorber (reverse-bias) voltage magnitude, V.
    pub sa_voltage_v: f64,
    /// Saturable-absorber current, mA.
    pub sa_current_ma: f64,
    /// Number of devices.
    pub devices: usize,
    /// Self-pulsation frequency that sets the latency, GHz.
    pub frequency_ghz: f64,
}

impl Default for EnergyModel {
    /// The paper's operating point.
    fn default() -> Self {
        EnergyModel {
            gain_voltage_v: 1.097,
            gain_current_ma: 27.9,
            sa_voltage_v: 0.76,
            sa_current_ma: 1.93,
            devices: 128,
            frequency_ghz: 5.23,
        }
    }
}

/// The model's outputs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnergyReport {
    /// Power of one chip, mW.
    pub chip_power_mw: f64,
    /// Power of the array, W.
    pub array_power_w: f64,
    /// Latency per inference, ps.
    pub latency_ps: f64,
    /// Energy per inference, nJ.
    pub energy_nj_per_inference: f64,
}

impl EnergyModel {
    /// The paper's operating point for an array of `devices` lasers (one per layer-2
    /// neuron of the Actor it runs).
    pub fn with_devices(devices: usize) -> EnergyModel {
        EnergyModel {
            devices,
            ..EnergyModel::default()
        }
    }

    /// The same model with the latency taken from `neuron`'s simulated self-pulsation
    /// frequency; errors when it does not self-pulse at its bias.
    pub fn with_frequency_of(mut self, neuron: &Neuron) -> Result<EnergyModel> {
        let f = neuron.self_pulsation_frequency()?.ok_or_else(|| {
            Error::NotFound(format!(
                "the laser does not self-pulse at {:.3} mA, so it gives no latency",
                neuron.bias_ma()
            ))
        })?;
        self.frequency_ghz = f / 1e9;
        Ok(self)
    }

    /// Checks ranges: voltages and currents ≥ 0, devices ≥ 1, frequency > 0.
    pub fn validate(&self) -> Result<()> {
        for (field, v) in [
            ("gain_voltage_v", self.gain_voltage_v),
            ("gain_current_ma", self.gain_current_ma),
            ("sa_voltage_v", self.sa_voltage_v),
            ("sa_current_ma", self.sa_current_ma),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::range("energy", field, v, "must be >= 0"));
            }
        }
        if self.devices == 0 {
            return Err(Error::range("energy", "devices", 0.0, "must be >= 1"));
        }
        if !(self.frequency_ghz.is_finite() && self.frequency_ghz > 0.0) {
            return Err(Error::range(
                "energy",
                "frequency_ghz",
                self.frequency_ghz,
                "must be > 0",
            ));
        }
        Ok(())
    }

    /// Evaluates the model.
    pub fn report(&self) -> Result<EnergyReport> {
        self.validate()?;
        let chip_power_mw =
            self.gain_voltage_v * self.gain_current_ma + self.sa_voltage_v * self.sa_current_ma;
        let array_power_w = chip_power_mw * 1e-3 * self.devices as f64;
        let latency_ps = 1e3 / self.frequency_ghz;
        // W × ps = 1e-12 J = 1e-3 nJ.
        let energy_nj_per_inference = array_power_w * latency_ps * 1e-3;
        Ok(EnergyReport {
            chip_power_mw,
            array_power_w,
            latency_ps,
            energy_nj_per_inference,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_numbers() {
        // 1.097·27.9 + 0.76·1.93 = 32.0731 mW; ×128 = 4.1053568 W; 1/5.23 GHz = 191.2046 ps;
        // 4.1053568 W × 191.2046 ps = 0.784963 nJ.
        let r = EnergyModel::default().report().unwrap();
        assert!((r.chip_power_mw - 32.0731).abs() < 1e-9, "{r:?}");
        assert!((r.array_power_w - 4.1053568).abs() < 1e-9, "{r:?}");
        assert!((r.latency_ps - 191.204589).abs() < 1e-5, "{r:?}");
        assert!((r.energy_nj_per_inference - 0.784963).abs() < 1e-6, "{r:?}");
        assert_eq!(format!("{:.2}", r.chip_power_mw), "32.07");
        // The paper prints 4.10 W: 4.1054 truncated, not rounded.
        assert!((r.array_power_w - 4.10).abs() < 0.01);
        assert_eq!(format!("{:.2}", r.latency_ps), "191.20");
        assert_eq!(format!("{:.2}", r.energy_nj_per_inference), "0.78");
    }

    #[test]
    fn bad_values() {
        let m = EnergyModel {
            frequency_ghz: 0.0,
            ..Default::default()
        };
        assert_eq!(
            m.report().unwrap_err().to_string(),
            "energy: frequency_ghz = 0 must be > 0"
        );
        let m = EnergyModel {
            devices: 0,
            ..Default::default()
        };
        assert!(m.report().is_err());
        let m = EnergyModel {
            gain_current_ma: -1.0,
            ..Default::default()
        };
        assert!(
            m.report()
                .unwrap_err()
                .to_string()
                .contains("gain_current_ma = -1")
        );
    }
}
