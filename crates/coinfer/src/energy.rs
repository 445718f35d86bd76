//! Energy and latency beside the paper's references and this machine's digital Actor.

use dfbsa::EnergyReport;
use dfbsa::energy::{EYERISS_LATENCY_PS, POPSAN_ENERGY_NJ};
use serde::Serialize;
use snn::SpikingActor;
use std::time::Instant;

/// The photonic estimate, the paper's comparisons and the measured CPU time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EnergySummary {
    /// One DFB-SA chip, mW.
    pub chip_power_mw: f64,
    /// The array, W.
    pub array_power_w: f64,
    /// Latency of the laser layer, ps (1 / self-pulsation frequency).
    pub latency_ps: f64,
    /// Array power × latency, nJ.
    pub energy_nj_per_inference: f64,
    /// Eyeriss, as the paper quotes it, ps per inference.
    pub eyeriss_latency_ps: f64,
    /// PopSAN, as the paper quotes it, nJ per inference.
    pub popsan_energy_nj: f64,
    /// Mean wall time of one whole digital Actor inference on this machine, µs.
    pub cpu_us_per_inference: f64,
}

impl EnergySummary {
    /// Combines a photonic estimate with a measured CPU time.
    pub fn new(photonic: EnergyReport, cpu_us_per_inference: f64) -> EnergySummary {
        EnergySummary {
            chip_power_mw: photonic.chip_power_mw,
            array_power_w: photonic.array_power_w,
            latency_ps: photonic.latency_ps,
            energy_nj_per_inference: photonic.energy_nj_per_inference,
            eyeriss_latency_ps: EYERISS_LATENCY_PS,
            popsan_energy_nj: POPSAN_ENERGY_NJ,
            cpu_us_per_inference,
        }
    }
}

/// Mean wall time of the Actor's batch-1 inference (`ActorInference::act`) over `observations`, repeated until at least `reps`
/// inferences ran, µs (single-threaded; a loaded machine reads slower).
pub fn cpu_inference_us(actor: &SpikingActor, observations: &[Vec<f32>], reps: usize) -> f64 {
    if observations.is_empty() || reps == 0 {
        return 0.0;
    }
    let mut actor = actor.inference();
    // One warm-up pass so allocation and caches do not count.
    for o in observations {
        std::hint::black_box(actor.act(o));
    }
    let start = Instant::now();
    let mut n = 0;
    while n < reps {
        for o in observations {
            std::hint::black_box(actor.act(o));
            n += 1;
        }
    }
    start.elapsed().as_secs_f64() * 1e6 / n as f64
}
