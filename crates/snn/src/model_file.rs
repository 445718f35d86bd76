//! Actor model files: safetensors in PyTorch's `nn.Linear` layout, run info in the metadata.
//!
//! Tensors (f32): `fc1.weight [h1, in]`, `fc2.weight [h2, h1]`, `fc3.weight [2, h2]`.
//! Metadata (all plain strings):
//!
//! | key | example | meaning |
//! |---|---|---|
//! | `format` | `photonav-spiking-actor/1` | this layout |
//! | `T` | `1` | time steps per control step |
//! | `beta` | `0.5` | membrane decay β |
//! | `v_th` | `1` | threshold; spike when `v > v_th` |
//! | `reset` | `subtract` | reset by subtraction (`v ← v − v_th·s`) |
//! | `input_encoding` | `direct` | `direct` (in = 24) or `split-signed` (in = 26) |
//! | `input_scale` | `0.1,…,0.31830987,1,1` | 24 factors applied to the raw observation |
//! | `lidar_clip` | `2` | optional: LiDAR sectors clamped to ≤ this many metres before scaling (absent: no clamp) |
//! | `obs_history` | `1` | optional: earlier scans whose 20 sectors follow the 24 values (in = 24 + 20·k; absent: 0) |
//! | `decode` | `tanh(mean_t(fc3(s2)))` | how the action is formed |
//! | `surrogate` | `arctan` | training surrogate (`arctan` / `fast-sigmoid`) |
//! | `surrogate_slope` | `2` | its slope α |
//! | `constraint` | `nonnegative` | `nonnegative` (fc1, fc2 ≥ 0) or `none` |

use crate::actor::{ACTION_DIM, ActorConfig, SpikingActor};
use crate::encoding::{InputEncoding, OBS_DIM};
use nn::tensorio::{self, Tensors};
use nn::{Dense, Surrogate, TensorFile, TensorIoError};
use std::collections::BTreeMap;
use std::path::Path;

/// The `format` metadata value of this layout.
pub const FORMAT: &str = "photonav-spiking-actor/1";

/// The tensors of a model file, all of them.
pub const TENSORS: [&str; 3] = ["fc1.weight", "fc2.weight", "fc3.weight"];

/// Metadata keys every model file must carry.
pub const REQUIRED_KEYS: [&str; 10] = [
    "format",
    "T",
    "beta",
    "v_th",
    "reset",
    "input_encoding",
    "input_scale",
    "surrogate",
    "surrogate_slope",
    "constraint",
];

impl SpikingActor {
    /// The metadata written into model files.
    pub fn metadata(&self) -> BTreeMap<String, String> {
        let c = &self.config;
        let scale: Vec<String> = c.input_scale.iter().map(|v| v.to_string()).collect();
        [
            ("format", FORMAT.to_string()),
            ("T", c.steps.to_string()),
            ("beta", c.beta.to_string()),
            ("v_th", c.v_th.to_string()),
            ("reset", "subtract".to_string()),
            ("input_encoding", c.encoding.name().to_string()),
            ("input_scale", scale.join(",")),
            ("decode", "tanh(mean_t(fc3(s2)))".to_string()),
            ("surrogate", c.surrogate.name().to_string()),
            ("surrogate_slope", c.surrogate.slope().to_string()),
            (
                "constraint",
                if c.constrained { "nonnegative" } else { "none" }.to_string(),
            ),
        ]
        .into_iter()
        .chain(c.lidar_clip.map(|m| ("lidar_clip", m.to_string())))
        // Written only when used, so the paper's files keep their exact metadata.
        .chain((c.history > 0).then(|| ("obs_history", c.history.to_string())))
        .map(|(k, v)| (k.to_string(), v))
        .collect()
    }

    /// The weights as named tensors, in PyTorch's layout.
    pub fn tensors(&self) -> Tensors {
        [
            ("fc1.weight", &self.fc1),
            ("fc2.weight", &self.fc2),
            ("fc3.weight", &self.fc3),
        ]
        .into_iter()
        .map(|(name, l)| {
            (
                name.to_string(),
                (l.weight.shape.clone(), l.weight.value.clone()),
            )
        })
        .collect()
    }

    /// Saves the Actor to `path` (atomically: a crash never leaves half a file).
    pub fn save(&self, path: &Path) -> Result<(), TensorIoError> {
        tensorio::save(path, &self.tensors(), &self.metadata())
    }

    /// Loads an Actor saved by [`SpikingActor::save`] (or written by PyTorch in the same
    /// layout). Every shape, metadata key and value is checked; errors name the file and the
    /// tensor or key.
    pub fn load(path: &Path) -> Result<Self, TensorIoError> {
        Self::from_file(&TensorFile::load(path)?)
    }

    /// Builds an Actor from an already parsed file.
    pub fn from_file(f: &TensorFile) -> Result<Self, TensorIoError> {
        for key in REQUIRED_KEYS {
            f.meta(key)?;
        }
        if f.meta("format")? != FORMAT {
            return Err(f.bad_meta("format", &format!("expected {FORMAT}")));
        }
        if f.meta("reset")? != "subtract" {
            return Err(f.bad_meta("reset", "only `subtract` is supported"));
        }
        let steps: usize = f.meta_parse("T")?;
        if steps == 0 {
            return Err(f.bad_meta("T", "must be at least 1"));
        }
        // Untrusted: every forward pass allocates T × width buffers.
        limits::SNN_STEPS
            .check(steps as u64)
            .map_err(|e| f.bad_meta("T", &e.to_string()))?;
        let finite = |key: &str| -> Result<f32, TensorIoError> {
            let v: f32 = f.meta_parse(key)?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(f.bad_meta(key, "must be a finite number"))
            }
        };
        let (beta, v_th, slope) = (finite("beta")?, finite("v_th")?, finite("surrogate_slope")?);
        // The same ranges a training config must satisfy (td3's `TrainConfig::validate`).
        if !(0.0..=1.0).contains(&beta) {
            return Err(f.bad_meta("beta", "must be in [0, 1]"));
        }
        if v_th <= 0.0 {
            return Err(f.bad_meta("v_th", "must be a positive number"));
        }
        if slope <= 0.0 {
            return Err(f.bad_meta("surrogate_slope", "must be a positive number"));
        }
        let encoding = InputEncoding::from_name(f.meta("input_encoding")?)
            .ok_or_else(|| f.bad_meta("input_encoding", "allowed: direct, split-signed"))?;
        let surrogate = Surrogate::from_name(f.meta("surrogate")?, slope)
            .ok_or_else(|| f.bad_meta("surrogate", "allowed: arctan, fast-sigmoid"))?;
        let constrained = match f.meta("constraint")? {
            "nonnegative" => true,
            "none" => false,
            _ => return Err(f.bad_meta("constraint", "allowed: nonnegative, none")),
        };
        let input_scale = f
            .meta("input_scale")?
            .split(',')
            .map(|v| v.trim().parse::<f32>())
            .collect::<Result<Vec<f32>, _>>()
            .map_err(|e| {
                f.bad_meta(
                    "input_scale",
                    &format!("{e}; expected 24 comma-separated numbers"),
                )
            })?;
        if input_scale.iter().any(|v| !v.is_finite()) {
            return Err(f.bad_meta("input_scale", "every factor must be a finite number"));
        }
        if input_scale.len() != OBS_DIM {
            return Err(f.bad_meta(
                "input_scale",
                &format!("has {} values, expected 24", input_scale.len()),
            ));
        }
        // Optional (files from before it existed have no clamp).
        let lidar_clip = match f.metadata.get("lidar_clip") {
            None => None,
            Some(_) => {
                let m = finite("lidar_clip")?;
                if m <= 0.0 {
                    return Err(f.bad_meta("lidar_clip", "must be a positive distance in metres"));
                }
                Some(m)
            }
        };
        // Optional (0 for files from before it existed). Bounded: it sets fc1's width.
        let history = match f.metadata.get("obs_history") {
            None => 0,
            Some(_) => {
                let k: usize = f.meta_parse("obs_history")?;
                limits::OBS_HISTORY
                    .check(k as u64)
                    .map_err(|e| f.bad_meta("obs_history", &e.to_string()))?;
                k
            }
        };
        // Exactly the three weight tensors: anything else (a `fc1.bias` from a PyTorch model
        // with biases) would be ignored and the Actor would not compute what its author meant.
        if let Some(extra) = f.names().find(|n| !TENSORS.contains(n)) {
            return Err(TensorIoError::Corrupt {
                path: f.path.clone(),
                reason: format!(
                    "unexpected tensor `{extra}` (a model file holds exactly {}; the Actor has no biases)",
                    TENSORS.join(", ")
                ),
            });
        }
        // Layer widths come from fc1/fc2; every other shape is then checked against them.
        let in_dim = crate::encoding::input_dim(encoding, history);
        let fc1_shape = f.shape("fc1.weight")?;
        let fc2_shape = f.shape("fc2.weight")?;
        let (h1, h2) = (
            fc1_shape.first().copied().unwrap_or(0),
            fc2_shape.first().copied().unwrap_or(0),
        );
        let w1 = f.tensor("fc1.weight", &[h1, in_dim])?.to_vec();
        let w2 = f.tensor("fc2.weight", &[h2, h1])?.to_vec();
        let w3 = f.tensor("fc3.weight", &[ACTION_DIM, h2])?.to_vec();
        if h1 == 0 || h2 == 0 {
            return Err(TensorIoError::Shape {
                path: f.path.clone(),
                name: "fc1.weight".into(),
                expected: vec![1, in_dim],
                found: vec![h1, in_dim],
            });
        }
        for (key, h) in [("fc1.weight", h1), ("fc2.weight", h2)] {
            limits::HIDDEN
                .check(h as u64)
                .map_err(|e| TensorIoError::Corrupt {
                    path: f.path.clone(),
                    reason: format!("tensor `{key}`: {e}"),
                })?;
        }
        // A forward pass holds T × h1 spikes and potentials and T × h2 currents and spikes.
        limits::memory(
            "the Actor's T × width buffers",
            steps as u128 * (h1 as u128 + h2 as u128),
            16,
        )
        .map_err(|e| f.bad_meta("T", &e.to_string()))?;
        for (name, w) in [
            ("fc1.weight", &w1),
            ("fc2.weight", &w2),
            ("fc3.weight", &w3),
        ] {
            if let Some(i) = w.iter().position(|x| !x.is_finite()) {
                return Err(TensorIoError::Corrupt {
                    path: f.path.clone(),
                    reason: format!(
                        "tensor `{name}` has a non-finite entry ({}) at flat index {i}",
                        w[i]
                    ),
                });
            }
        }
        if constrained {
            for (name, w) in [("fc1.weight", &w1), ("fc2.weight", &w2)] {
                if w.iter().any(|&x| x < 0.0 || !x.is_finite()) {
                    return Err(TensorIoError::BadMeta {
                        path: f.path.clone(),
                        key: "constraint".into(),
                        value: "nonnegative".into(),
                        reason: format!("tensor `{name}` has negative or non-finite entries"),
                    });
                }
            }
        }
        let config = ActorConfig {
            h1,
            h2,
            steps,
            beta,
            v_th,
            surrogate,
            constrained,
            encoding,
            input_scale,
            lidar_clip,
            history,
        };
        let fc1 = Dense::from_weights(w1, h1, in_dim, None);
        let fc2 = Dense::from_weights(w2, h2, h1, None);
        let fc3 = Dense::from_weights(w3, ACTION_DIM, h2, None);
        Ok(SpikingActor::from_layers(config, fc1, fc2, fc3))
    }
}
