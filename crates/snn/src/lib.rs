//! `snn`: the spiking Actor of photonav.
//!
//! ```text
//! x  = encode(scale ⊙ clamp_lidar(obs))             fixed input stage (see `encoding`)
//! I1 = fc1(x)                                        Linear(in → h1), no bias, W ≥ 0
//! for t in 0..T:                                     direct encoding: same x every step
//!     s1_t = LIF1(I1)                                v ← β·v + I; s = H(v − V_th); v ← v − V_th·s
//!     I2_t = fc2(s1_t)                               Linear(h1 → h2), no bias, W ≥ 0
//!     s2_t = LIF2(I2_t)                              ← layer-2 currents and spikes: the laser array
//!     o_t  = fc3(s2_t)                               Linear(h2 → 2), no bias, signed
//! action = tanh(mean_t o_t)
//! ```
//!
//! `H(x) = 1` for `x > 0`, else 0; training replaces `H'` by a surrogate (`nn::Surrogate`:
//! arctan `(α/2)/(1+(παx/2)²)` or fast-sigmoid `1/(1+α|x|)²`) and backpropagates through time,
//! with the reset term treated as a constant. The hardware constraint (`W ≥ 0` in fc1 and fc2)
//! is kept by projection after every optimizer step ([`SpikingActor::project`]); it can be
//! switched off. With W ≥ 0 and no biases every hidden spike is monotone in each input, so the
//! signed features (heading error, ω) can be fed as two non-negative channels each:
//! [`InputEncoding::SplitSigned`], input width 26 instead of 24.
//!
//! ```
//! use snn::{ActorConfig, SpikingActor};
//! use rand::SeedableRng;
//!
//! let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
//! let mut actor = SpikingActor::new(ActorConfig::default(), &mut rng);
//! let obs = snn::bench::sample_observation(); // 20 LiDAR sectors (m), goal distance, heading, v, ω
//! let taps = actor.act_with_taps(&obs);
//! assert_eq!(taps.layer2_current.len(), 128); // T = 1: one current per laser
//! assert!(taps.action.iter().all(|a| a.abs() <= 1.0));
//! # let dir = tempfile::tempdir().unwrap();
//! # let path = dir.path().join("actor.safetensors");
//! actor.save(&path).unwrap();
//! let mut back = SpikingActor::load(&path).unwrap();
//! assert_eq!(back.act(&obs), actor.act(&obs));
//! ```
//!
//! # Loading a model file in PyTorch
//!
//! The file is a plain safetensors file (layout and metadata keys: [`model_file`]). These lines
//! reproduce our actions (and layer-2 taps) from raw observations:
//!
//! ```python
//! import torch
//! from safetensors import safe_open
//! with safe_open("actor.safetensors", "pt") as f:
//!     meta, W = f.metadata(), [f.get_tensor(f"fc{i}.weight") for i in (1, 2, 3)]
//! T, beta, vth = int(meta["T"]), float(meta["beta"]), float(meta["v_th"])
//! scale = torch.tensor([float(v) for v in meta["input_scale"].split(",")])
//! clip = float(meta.get("lidar_clip", "inf"))  # optional: LiDAR sectors (0..20) clamped
//!
//! def actor(obs):                      # obs: [B, 24] raw observations
//!     x = torch.cat([obs[:, :20].clamp(max=clip), obs[:, 20:]], dim=1) * scale
//!     if meta["input_encoding"] == "split-signed":  # heading (21) and ω (23) as ± channels
//!         h, w = x[:, 21:22], x[:, 23:24]
//!         x = torch.cat([x[:, :21], h.clamp(min=0), x[:, 22:23], w.clamp(min=0),
//!                        (-h).clamp(min=0), (-w).clamp(min=0)], dim=1)
//!     i1, v1, v2, out, taps = x @ W[0].T, 0.0, 0.0, 0.0, []
//!     for _ in range(T):
//!         v1 = beta * v1 + i1; s1 = (v1 > vth).float(); v1 = v1 - vth * s1
//!         i2 = s1 @ W[1].T                 # layer-2 input currents
//!         v2 = beta * v2 + i2; s2 = (v2 > vth).float(); v2 = v2 - vth * s2
//!         out, taps = out + s2 @ W[2].T, taps + [(i2, s2)]
//!     return torch.tanh(out / T), taps
//! ```
//!
//! To act on one state at a time with fixed weights (evaluation, closed loop), take a
//! snapshot with [`SpikingActor::inference`]: an [`ActorInference`] gives the same numbers
//! with matrix-vector kernels and no allocation per call.
//!
//! For `photonav act`, [`SpikingActor::act_with_taps`] returns the action and the layer-2
//! currents and spikes as `[T, h2]` time-major arrays: exactly `h2` values each when T = 1.

pub mod actor;
pub mod bench;
pub mod encoding;
pub mod infer;
pub mod margin;
pub mod model_file;

pub use actor::{ACTION_DIM, ActorConfig, ActorPenalties, ActorTaps, SpikingActor};
pub use encoding::{InputEncoding, OBS_DIM};
pub use infer::ActorInference;
pub use nn::{Surrogate, TensorIoError};
