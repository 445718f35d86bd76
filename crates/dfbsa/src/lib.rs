//! `dfbsa`: DFB lasers with a saturable absorber (DFB-SA) as spiking neurons, simulated with
//! the Yamada rate equations — equations (1)–(3) and Table 1 of Chen et al. (2026).
//!
//! The crate computes, from the device parameters alone, the threshold current, the
//! regime at a bias (quiescent, excitable, self-pulsing, continuous-wave), the
//! self-pulsation frequency, the excitation threshold of an injection pulse, the refractory
//! period and temporal integration; it drives arrays of calibrated lasers with
//! time-multiplexed samples (in parallel), adds seeded non-idealities, and estimates
//! energy and latency. It knows nothing of learning or navigation.
//!
//! Units are SI throughout (seconds, m⁻³, photons); device files use Table 1's units.
//! Table 1's gain coefficient 1.8794 × 10¹¹ m³/s is a typo for 1.8794 × 10⁻¹¹ m³/s (see
//! [`params`]). The integrator is an adaptive exponential scheme checked against fine RK4
//! (see [`integrate`]); arrays run it on eight lasers at once ([`lanes`]).
//!
//! ```
//! use dfbsa::{Bias, DeviceParams, Neuron, PulseShape, Regime};
//!
//! let params = DeviceParams::default(); // Table 1
//! assert!((params.threshold_current() * 1e3 - 59.953).abs() < 1e-3);
//! let neuron = Neuron::new(&params, Bias::ThresholdFraction(0.95))?;
//! let threshold = neuron.excitation_threshold(PulseShape::Rectangular, 100e-12)?;
//! assert!((threshold - 8783.0).abs() < 50.0); // photons
//! assert!(neuron.fires(PulseShape::Rectangular, 100e-12, 2.0 * threshold)?);
//! assert!(matches!(neuron.regime()?, Regime::Excitable { .. }));
//! # Ok::<(), dfbsa::Error>(())
//! ```

pub mod array;
pub mod calibrate;
pub mod detect;
pub mod drive;
pub mod energy;
pub mod error;
mod expm1;
pub mod integrate;
pub mod lanes;
pub mod model;
pub mod neuron;
pub mod noise;
pub mod params;
pub mod quiet;
pub mod sim;

pub use array::{ArrayConfig, ArrayOutput, LaserArray};
pub use calibrate::{Fifty, Plan};
pub use detect::{Detector, Spike};
pub use drive::{Drive, Piece, Pulse, PulseShape, PulseTrain};
pub use energy::{EnergyModel, EnergyReport};
pub use error::{Error, Result};
pub use integrate::{Integrator, Tolerances};
pub use model::{State, Yamada};
pub use neuron::{Neuron, Regime};
pub use noise::NoiseConfig;
pub use params::{Bias, DeviceFile, DeviceParams};
pub use quiet::QuietSkip;
pub use sim::{Record, Trace};
