//! Laser in the loop (beyond the paper): at every control step the Actor's layer-2 spikes
//! come from the laser array, not from software.
//!
//! Each control step sends one sample per channel to a laser at rest (a control step
//! lasts 100 ms, ample for the laser to relax). Three layer-2 back ends:
//! - [`LaserLayer::Software`]: the LIF itself (the reference);
//! - [`LaserLayer::Threshold`]: the fast exact shortcut for a noiseless array: a calibrated
//!   laser at rest fires iff `gain·k·u ≥ threshold`, i.e. `u ≥` [`CoinferArray::threshold_u`]
//!   (checked against the full simulation by the offline run and by `--full-sim`, which
//!   counts every step where the two differ);
//! - [`LaserLayer::Array`]: the full Yamada simulation of all channels at every step
//!   (128 channel-samples per step, each one pulse from rest; after the response the
//!   rest of the slot is crossed analytically, see `dfbsa::quiet`), with fresh noise per
//!   step when non-idealities are on.
//!
//! Wherever the shortcut is quoted it is the "threshold shortcut (noiseless)": it
//! simulates no laser.
//!
//! For T > 1 every time step is its own sample (see [`snn::SpikingActor::act_with_layer2`]).

use crate::drive::CoinferArray;
use crate::error::Result;
use navsim::Env;
use navsim::episode::{EpisodeResult, EvalSummary, summarise};
use snn::{ActorInference, SpikingActor};

/// Where layer 2's spikes come from.
#[derive(Debug, Clone)]
pub enum LaserLayer {
    /// Software LIF (threshold V_th): the reference.
    Software {
        /// V_th.
        v_th: f64,
    },
    /// The noiseless array's exact threshold per channel (in units of u).
    Threshold {
        /// Per-channel firing threshold.
        thresholds: Vec<f64>,
    },
    /// The full simulation.
    Array {
        /// The array (boxed: it is much larger than the other variants).
        array: Box<CoinferArray>,
        /// Base seed of the per-step noise.
        seed: u64,
    },
}

impl LaserLayer {
    /// The shortcut for `array` (exact for its noiseless devices).
    pub fn threshold_of(array: &CoinferArray) -> LaserLayer {
        LaserLayer::Threshold {
            thresholds: (0..array.channels())
                .map(|c| array.threshold_u(c))
                .collect(),
        }
    }
}

/// Counters of a closed-loop evaluation.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct LoopStats {
    /// Samples sent to layer 2 (channels × steps × T).
    pub channel_samples: usize,
    /// Channel-samples where layer 2 differed from the software LIF's spike.
    pub differs_from_software: usize,
    /// With the full simulation: channel-samples where it differed from the shortcut.
    pub differs_from_shortcut: usize,
    /// Largest |u − V_th| / V_th among the channel-samples that differed from software
    /// (0 when none did): below the margin, a difference is a threshold call, not a fault.
    pub max_differing_distance: f64,
}

struct Runner<'a> {
    layer: &'a LaserLayer,
    shortcut: Option<Vec<f64>>,
    v_th: f64,
    runs: u64,
    stats: LoopStats,
    error: Option<crate::Error>,
}

impl Runner<'_> {
    fn spikes(&mut self, u: &[f32]) -> Vec<f32> {
        let u64s: Vec<f64> = u.iter().map(|&x| f64::from(x)).collect();
        let fired: Vec<bool> = match self.layer {
            LaserLayer::Software { v_th } => u64s.iter().map(|&x| x > *v_th).collect(),
            LaserLayer::Threshold { thresholds } => {
                u64s.iter().zip(thresholds).map(|(&x, t)| x >= *t).collect()
            }
            LaserLayer::Array { array, seed } => {
                let fresh;
                let a: &CoinferArray = if array.array.config().noise.is_ideal() {
                    array
                } else {
                    // Fresh noise per step: the same devices, a new stream.
                    fresh =
                        array.with_run_seed(seed.wrapping_mul(0x9E37_79B9).wrapping_add(self.runs));
                    &fresh
                };
                self.runs += 1;
                match a.drive(std::slice::from_ref(&u64s)) {
                    Ok(mut s) => s.pop().unwrap_or_default(),
                    Err(e) => {
                        self.error.get_or_insert(e);
                        vec![false; u.len()]
                    }
                }
            }
        };
        self.stats.channel_samples += fired.len();
        for (k, (&f, &x)) in fired.iter().zip(&u64s).enumerate() {
            if f != (x > self.v_th) {
                self.stats.differs_from_software += 1;
                let d = (x - self.v_th).abs() / self.v_th;
                self.stats.max_differing_distance = self.stats.max_differing_distance.max(d);
            }
            if let Some(t) = &self.shortcut {
                self.stats.differs_from_shortcut += usize::from(f != (x >= t[k]));
            }
        }
        fired.iter().map(|&f| f32::from(u8::from(f))).collect()
    }
}

/// Runs one episode from `env`'s current state with layer 2 from `runner`.
fn episode(
    actor: &mut ActorInference,
    env: &mut Env,
    runner: &mut Runner,
) -> Result<EpisodeResult> {
    let mut obs32 = Vec::new();
    let policy = |obs: &[f64]| -> Result<[f64; 2]> {
        obs32.clear();
        obs32.extend(obs.iter().map(|&v| v as f32));
        let obs = &obs32;
        let taps = actor.act_with_layer2(obs, |u| runner.spikes(u));
        if let Some(e) = runner.error.take() {
            return Err(e);
        }
        Ok([f64::from(taps.action[0]), f64::from(taps.action[1])])
    };
    navsim::episode::run_episode(env, None, policy, |_, _| {})
}

/// `episodes` random episodes of `env` (its seed fixes them) with layer 2 from `layer`.
pub fn evaluate(
    actor: &SpikingActor,
    env: &mut Env,
    episodes: usize,
    layer: &LaserLayer,
) -> Result<(EvalSummary, LoopStats)> {
    let shortcut = match layer {
        LaserLayer::Array { array, .. } if array.array.config().noise.is_ideal() => {
            match LaserLayer::threshold_of(array) {
                LaserLayer::Threshold { thresholds } => Some(thresholds),
                _ => None,
            }
        }
        _ => None,
    };
    let mut runner = Runner {
        layer,
        shortcut,
        v_th: f64::from(actor.config.v_th),
        runs: 0,
        stats: LoopStats::default(),
        error: None,
    };
    navsim::episode::fit_observation(env, actor.config.history, actor.config.obs_dim())?;
    let mut results = Vec::with_capacity(episodes);
    // The batch-1 path: the same numbers as `SpikingActor::act_with_layer2`.
    let mut fast = actor.inference();
    for _ in 0..episodes {
        env.reset()?;
        results.push(episode(&mut fast, env, &mut runner)?);
    }
    Ok((summarise(&results), runner.stats))
}
