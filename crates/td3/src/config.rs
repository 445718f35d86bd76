//! Every hyperparameter of a training run, in one struct that maps onto a TOML file.

use serde::{Deserialize, Serialize};
use snn::{ActorConfig, ActorPenalties, InputEncoding, Surrogate};

/// A hyperparameter that is out of range, named with the allowed range.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The TOML did not parse (unknown keys included: the message names the key).
    #[error("config: {0}")]
    Toml(#[from] toml::de::Error),
    /// A size beyond the workspace limits or the memory budget.
    #[error("config field `{field}`: {reason}")]
    Limit {
        /// The field.
        field: &'static str,
        /// The limit's message (value, limit, how to raise it).
        reason: String,
    },
    /// An entry of `[[mix]]` (or `[[validation]]`) is invalid.
    #[error("config field `{list}[{index}].{field}`: {msg}")]
    Mix {
        /// The list: `mix` or `validation`.
        list: &'static str,
        /// The entry's index in the file.
        index: usize,
        /// Its field.
        field: &'static str,
        /// What is wrong and what is allowed.
        msg: String,
    },
    /// A field contradicts another one.
    #[error("config field `{field}`: {msg}")]
    Invalid {
        /// Field name.
        field: &'static str,
        /// What is wrong and what is allowed.
        msg: String,
    },
    /// A field is out of range.
    #[error("config field `{field}` = {value}: {allowed}")]
    Range {
        /// Field name.
        field: &'static str,
        /// Its value.
        value: String,
        /// What is allowed.
        allowed: &'static str,
    },
}

/// The Actor's surrogate gradient, as the config names it (a misspelt name is a TOML
/// error naming the key and both allowed values).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SurrogateName {
    /// `arctan`.
    Arctan,
    /// `fast-sigmoid`.
    FastSigmoid,
}

/// The Actor's input encoding, as the config names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EncodingName {
    /// `direct` (input 24).
    Direct,
    /// `split-signed` (input 26).
    SplitSigned,
}

/// A world generator, as `[[mix]] kind` names it (a misspelt name is a TOML error listing
/// the allowed ones).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MixKind {
    /// Rooms joined by doorways (`navsim::WorldKind::Rooms`).
    Rooms,
    /// BARN-style cluttered corridors drawn from the training RNG.
    Clutter,
    /// Serpentine corridors.
    Corridor,
}

impl MixKind {
    /// The navsim generator.
    pub fn world_kind(self) -> navsim::WorldKind {
        match self {
            MixKind::Rooms => navsim::WorldKind::Rooms,
            MixKind::Clutter => navsim::WorldKind::Clutter,
            MixKind::Corridor => navsim::WorldKind::Corridor,
        }
    }
}

/// One `[[mix]]` entry: where training episodes come from, and how often. Exactly one of
/// `scenario` and `kind`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MixEntry {
    /// A scenario file (its random boxes are re-placed every episode).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scenario: Option<String>,
    /// A generator: a new world every episode.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kind: Option<MixKind>,
    /// Relative frequency (> 0; the weights need not sum to 1).
    #[serde(default = "one")]
    pub weight: f64,
}

/// Checks `[[mix]]` entries: exactly one of `scenario` and `kind`, a non-empty path, a
/// finite weight > 0. Errors name `mix[i].field`.
pub fn validate_mix(mix: &[MixEntry]) -> Result<(), ConfigError> {
    validate_entries("mix", mix)
}

/// [`validate_mix`] for the entries of the list `list` (`mix`, `validation`), whose name
/// the errors carry.
pub fn validate_entries(list: &'static str, mix: &[MixEntry]) -> Result<(), ConfigError> {
    for (index, e) in mix.iter().enumerate() {
        let err = |field, msg: String| ConfigError::Mix {
            list,
            index,
            field,
            msg,
        };
        match (&e.scenario, &e.kind) {
            (Some(_), Some(_)) => {
                return Err(err(
                    "kind",
                    "give either `scenario` (a file) or `kind` (a generator), not both".into(),
                ));
            }
            (None, None) => {
                return Err(err(
                    "scenario",
                    "missing: give `scenario = \"FILE\"` or `kind` = \"rooms\", \
                     \"clutter\" or \"corridor\""
                        .into(),
                ));
            }
            (Some(s), None) if s.trim().is_empty() => {
                return Err(err("scenario", "is empty".into()));
            }
            _ => {}
        }
        if !(e.weight.is_finite() && e.weight > 0.0) {
            return Err(err(
                "weight",
                format!("must be a finite number > 0 (got {})", e.weight),
            ));
        }
    }
    Ok(())
}

fn one() -> f64 {
    1.0
}

/// All hyperparameters of a TD3 run (defaults: the paper's, else the public TD3 navigation
/// setup). Written into every run folder as the resolved `config.toml`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrainConfig {
    /// Run seed; every component's RNG is derived from it.
    pub seed: u64,
    /// Environment steps in the whole run.
    pub total_steps: u64,
    /// Steps of uniformly random actions (and no updates) before learning starts.
    pub learning_starts: u64,
    /// Gradient updates per environment step once learning has started.
    pub updates_per_step: u32,
    /// Replay buffer capacity (transitions).
    pub buffer_size: usize,
    /// Mini-batch size.
    pub batch_size: usize,
    /// Discount γ.
    pub gamma: f32,
    /// Steps folded into one TD target (n-step returns; 1 = the paper's one-step TD3).
    pub n_step: usize,
    /// Polyak factor τ for the target networks.
    pub tau: f32,
    /// Adam learning rate of the Actor.
    pub actor_lr: f32,
    /// Adam learning rate of the twin Critics.
    pub critic_lr: f32,
    /// Std of the target-policy smoothing noise.
    pub policy_noise: f32,
    /// Clip of the target-policy smoothing noise.
    pub noise_clip: f32,
    /// Critic updates per Actor (and target) update.
    pub policy_delay: u32,
    /// Weight λ of `λ · mean(z²)` added to the Actor loss, `z` the action before tanh (the
    /// mean over T of `fc3`). Keeps the output out of tanh's flat tails, where the Critic's
    /// gradient no longer reaches the Actor and a policy can freeze on a constant saturated
    /// action (0 = off, the paper's loss).
    pub preact_penalty: f32,
    /// Hardware-aware: weight of the layer-2 margin term, a tent over the band
    /// `|i₂ − V_th| < layer2_margin_width · V_th` averaged over every layer-2 current. The
    /// laser array's spikes are uncertain only inside that band (0 = off).
    pub layer2_margin_penalty: f32,
    /// Half-width of that band, relative to V_th.
    pub layer2_margin_width: f32,
    /// Hardware-aware: weight of `max(0, r − layer2_rate_target)²`, `r` the mean layer-2
    /// firing rate (0 = off). A saturated layer 2 fires every laser at every step.
    pub layer2_rate_penalty: f32,
    /// Firing rate of layer 2 above which the rate term acts.
    pub layer2_rate_target: f32,
    /// Hardware-aware: relative σ of a stochastic layer 2 in the Actor-loss forward pass
    /// (`SpikingActor::forward_noisy`: every layer-2 current times 1 + σξ), a surrogate of
    /// the noisy laser array. 0 = off; the `paper` noise level corresponds to about 0.0025
    /// (σ ≈ 1.6 × the calibrated logistic width, 0.15% of the threshold).
    pub layer2_current_noise: f32,
    /// Exploration noise std at step 0.
    pub expl_noise_start: f32,
    /// Exploration noise std after the decay.
    pub expl_noise_end: f32,
    /// Steps over which the exploration std falls linearly from start to end.
    pub expl_noise_decay_steps: u64,
    /// Forced turn: obstacle distance in the front sectors that may trigger it (m).
    pub forced_turn_distance: f32,
    /// Forced turn: probability per step of starting one when triggered.
    pub forced_turn_probability: f32,
    /// Forced turn: shortest duration (steps).
    pub forced_turn_min_steps: u32,
    /// Forced turn: longest duration (steps, inclusive).
    pub forced_turn_max_steps: u32,
    /// Forced turn: how many middle LiDAR sectors count as "front" (of 20; 4 = ±18°).
    pub forced_turn_front_sectors: usize,
    /// Forced turn: environment steps over which its probability falls linearly to 0
    /// (0 = it never fades, the paper's constant rate).
    pub forced_turn_fade_steps: u64,
    /// Environment steps between evaluation epochs.
    pub eval_every: u64,
    /// Deterministic episodes per evaluation epoch.
    pub eval_episodes: u32,
    /// Fraction of final epochs summarised as mean ± std.
    pub summary_fraction: f64,
    /// Actor: neurons in spiking layer 1.
    pub actor_h1: usize,
    /// Actor: neurons in spiking layer 2 (the laser array).
    pub actor_h2: usize,
    /// Actor: time steps T per control step.
    pub snn_steps: usize,
    /// Actor: membrane decay β.
    pub lif_beta: f32,
    /// Actor: threshold V_th.
    pub v_th: f32,
    /// Actor: surrogate, `"arctan"` or `"fast-sigmoid"`.
    pub surrogate: SurrogateName,
    /// Actor: surrogate slope α.
    pub surrogate_slope: f32,
    /// Actor: keep fc1 and fc2 weights ≥ 0 (false = the ablation).
    pub constrained: bool,
    /// Actor: `"direct"` (input 24) or `"split-signed"` (input 26).
    pub input_encoding: EncodingName,
    /// Fixed per-feature scale of the raw observation (24 values) for Actor and Critics;
    /// empty = LiDAR and distance ÷ 10, heading ÷ π, v and ω × 1.
    pub input_scale: Vec<f32>,
    /// If > 0, LiDAR sector readings are clamped to at most this many metres before the
    /// scaling (Actor and Critics), and an empty `input_scale` divides them by it instead of
    /// 10 m, so they lie in (0, 1]; 0 = no clamp (the paper's input).
    pub lidar_clip: f32,
    /// Earlier LiDAR scans whose 20 sectors follow each observation's 24 values (Actor and
    /// Critics read 24 + 20·k values; 0 = the paper's observation). A reactive policy with
    /// one earlier scan sees how the scene moved between control steps.
    pub obs_history: usize,
    /// If > 0, the training loop calls `Td3::calibrate_actor_firing` on the warm-up
    /// (random-policy) observations before the first update, so each hidden layer starts
    /// firing at this rate; 0 keeps PyTorch's initialisation, which with W ≥ 0 and the default
    /// input scale fires no neuron at all (measured: 0% in both layers).
    pub init_firing_rate: f32,
    /// Critic hidden widths `[after s, after [h, a]]` (exactly two: the Critic has two
    /// hidden layers, and a longer list is an error rather than silently cut).
    #[serde(deserialize_with = "exactly_two")]
    pub critic_hidden: [usize; 2],
    /// Threads for the update (2 on the 2-core dev machine: twin Critics in parallel and
    /// large products split; results do not depend on it).
    pub threads: usize,
    /// Scenario file the agent trains (and evaluates) in.
    pub scenario: String,
    /// Curriculum: goal radius of the first episodes (m); 0 turns the curriculum off
    /// (goals anywhere from the start).
    pub curriculum_start: f64,
    /// Curriculum: radius added on promotion (m).
    pub curriculum_step: f64,
    /// Curriculum: training episodes looked back on for promotion.
    pub curriculum_window: usize,
    /// Curriculum: successes in that window that promote (the window then restarts).
    pub curriculum_successes: usize,
    /// Reward shaping: this times the metres gained towards the goal is added to each
    /// step's reward (0 = the paper's reward only).
    pub progress_reward: f32,
    /// LiDAR noise std (m) of every training world, replacing the scenarios' own
    /// `lidar.noise_std` (the evaluation epochs keep `scenario`'s); unset = as written.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub train_lidar_noise: Option<f64>,
    /// LiDAR dropout (probability that a ray reads `range_max`) of every training world,
    /// replacing `lidar.dropout`; the evaluation epochs keep `scenario`'s. Unset = as written.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub train_lidar_dropout: Option<f64>,
    /// Action delay (control periods) of every training world, replacing
    /// `robot.action_delay`; the evaluation epochs keep `scenario`'s. Unset = as written.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub train_action_delay: Option<usize>,
    /// Training worlds: `[[mix]]` entries, one drawn per training episode by weight (the
    /// run's seed drives the draws). Empty: every episode in `scenario`. Evaluation epochs
    /// always run in `scenario`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub mix: Vec<MixEntry>,
    /// With `[[mix]]`: training episodes stay in `scenario` until this many environment
    /// steps, and come from the mix after (the worlds added once the arena is learnt).
    /// Unset: the mix from the first episode.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mix_from_step: Option<u64>,
    /// Model selection: `[[validation]]` worlds (the `[[mix]]` syntax, the run's own
    /// draws never touched). At every evaluation epoch from `validation_from_step` on, the
    /// Actor runs the same `validation_episodes` episodes drawn from them (seeded by
    /// `validation_seed` alone), and the one with the highest success is written to
    /// `selected.safetensors`. Empty: off.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub validation: Vec<MixEntry>,
    /// Episodes of each validation.
    pub validation_episodes: u32,
    /// First environment step at which an epoch is validated; unset = half of
    /// `total_steps`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub validation_from_step: Option<u64>,
    /// Seed of the validation episodes: the same episodes for every epoch and every seed
    /// of the run, so the epochs (and the runs) are compared on one set.
    pub validation_seed: u64,
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            seed: 0,
            total_steps: 300_000,
            learning_starts: 5_000,
            updates_per_step: 1,
            buffer_size: 1_000_000,
            batch_size: 64,
            gamma: 0.99,
            n_step: 1,
            tau: 0.005,
            actor_lr: 1e-3,
            critic_lr: 1e-3,
            policy_noise: 0.2,
            noise_clip: 0.5,
            policy_delay: 2,
            preact_penalty: 0.0,
            layer2_margin_penalty: 0.0,
            layer2_margin_width: 0.02,
            layer2_rate_penalty: 0.0,
            layer2_rate_target: 0.8,
            layer2_current_noise: 0.0,
            expl_noise_start: 1.0,
            expl_noise_end: 0.1,
            expl_noise_decay_steps: 500_000,
            forced_turn_distance: 0.6,
            forced_turn_probability: 0.15,
            forced_turn_min_steps: 8,
            forced_turn_max_steps: 14,
            forced_turn_front_sectors: 4,
            forced_turn_fade_steps: 0,
            eval_every: 5_000,
            eval_episodes: 10,
            summary_fraction: 0.2,
            actor_h1: 128,
            actor_h2: 128,
            snn_steps: 1,
            lif_beta: 0.5,
            v_th: 1.0,
            surrogate: SurrogateName::Arctan,
            surrogate_slope: 2.0,
            constrained: true,
            input_encoding: EncodingName::Direct,
            input_scale: Vec::new(),
            lidar_clip: 0.0,
            obs_history: 0,
            init_firing_rate: 0.3,
            critic_hidden: [800, 600],
            threads: 2,
            scenario: "scenarios/arena.toml".into(),
            curriculum_start: 1.5,
            curriculum_step: 0.5,
            curriculum_window: 20,
            curriculum_successes: 12,
            progress_reward: 0.0,
            train_lidar_noise: None,
            train_lidar_dropout: None,
            train_action_delay: None,
            mix: Vec::new(),
            mix_from_step: None,
            validation: Vec::new(),
            validation_episodes: 200,
            validation_from_step: None,
            validation_seed: 0x7a11_da7e,
        }
    }
}

/// `[a, b]` and nothing else (serde's fixed-size array reader ignores what follows).
fn exactly_two<'de, D: serde::Deserializer<'de>>(d: D) -> Result<[usize; 2], D::Error> {
    let v: Vec<usize> = Vec::deserialize(d)?;
    <[usize; 2]>::try_from(v.as_slice()).map_err(|_| {
        serde::de::Error::custom(format!(
            "critic_hidden has {} widths {v:?}; the Critic has exactly two hidden layers",
            v.len()
        ))
    })
}

/// One transition in the replay buffer: obs and next_obs (`obs_dim` f32 each), action (2),
/// reward, terminal flag, horizon (4 bytes each).
fn transition_bytes(obs_dim: usize) -> u128 {
    4 * (2 * obs_dim as u128 + snn::ACTION_DIM as u128 + 3)
}

fn range(field: &'static str, value: impl ToString, allowed: &'static str) -> ConfigError {
    ConfigError::Range {
        field,
        value: value.to_string(),
        allowed,
    }
}

impl TrainConfig {
    /// Parses TOML (missing fields take their defaults; unknown ones are an error naming
    /// the key) and validates it.
    pub fn from_toml_str(s: &str) -> Result<Self, ConfigError> {
        let cfg: TrainConfig = toml::from_str(s)?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// The config as TOML (for the run folder).
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).expect("TrainConfig always serialises")
    }

    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let unit = |f, v: f32| {
            if (0.0..=1.0).contains(&v) {
                Ok(())
            } else {
                Err(range(f, v, "must be in [0, 1]"))
            }
        };
        let pos = |f, v: f32| {
            if v > 0.0 && v.is_finite() {
                Ok(())
            } else {
                Err(range(f, v, "must be a positive number"))
            }
        };
        unit("gamma", self.gamma)?;
        unit("tau", self.tau)?;
        unit("forced_turn_probability", self.forced_turn_probability)?;
        unit("init_firing_rate", self.init_firing_rate)?;
        pos("actor_lr", self.actor_lr)?;
        pos("critic_lr", self.critic_lr)?;
        pos("v_th", self.v_th)?;
        pos("surrogate_slope", self.surrogate_slope)?;
        pos("forced_turn_distance", self.forced_turn_distance)?;
        for (f, v) in [
            ("policy_noise", self.policy_noise),
            ("noise_clip", self.noise_clip),
            ("expl_noise_start", self.expl_noise_start),
            ("expl_noise_end", self.expl_noise_end),
        ] {
            if !(v >= 0.0 && v.is_finite()) {
                return Err(range(f, v, "must be ≥ 0"));
            }
        }
        if !(0.0..=1.0).contains(&self.lif_beta) {
            return Err(range("lif_beta", self.lif_beta, "must be in [0, 1]"));
        }
        if !(self.summary_fraction > 0.0 && self.summary_fraction <= 1.0) {
            return Err(range(
                "summary_fraction",
                self.summary_fraction,
                "must be in (0, 1]",
            ));
        }
        for (f, v) in [
            ("batch_size", self.batch_size),
            ("buffer_size", self.buffer_size),
            ("actor_h1", self.actor_h1),
            ("actor_h2", self.actor_h2),
            ("snn_steps", self.snn_steps),
            ("threads", self.threads),
        ] {
            if v == 0 {
                return Err(range(f, v, "must be at least 1"));
            }
        }
        if !(self.curriculum_start.is_finite() && self.curriculum_start >= 0.0) {
            return Err(range(
                "curriculum_start",
                self.curriculum_start,
                "must be ≥ 0 m (0 = off)",
            ));
        }
        if !(self.curriculum_step.is_finite() && self.curriculum_step >= 0.0) {
            return Err(range(
                "curriculum_step",
                self.curriculum_step,
                "must be ≥ 0 m",
            ));
        }
        if self.curriculum_window == 0 || self.curriculum_successes > self.curriculum_window {
            return Err(range(
                "curriculum_successes",
                self.curriculum_successes,
                "must be in [0, curriculum_window] with curriculum_window ≥ 1",
            ));
        }
        if !(1..=crate::nstep::MAX_N_STEP).contains(&self.n_step) {
            return Err(range("n_step", self.n_step, "must be in 1..=32"));
        }
        for (key, v) in [
            ("preact_penalty", self.preact_penalty),
            ("layer2_margin_penalty", self.layer2_margin_penalty),
            ("layer2_rate_penalty", self.layer2_rate_penalty),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(range(key, v, "must be finite and ≥ 0"));
            }
        }
        if !(self.layer2_margin_width > 0.0 && self.layer2_margin_width <= 1.0) {
            return Err(range(
                "layer2_margin_width",
                self.layer2_margin_width,
                "must be in (0, 1]",
            ));
        }
        if !(self.layer2_current_noise.is_finite()
            && (0.0..=0.2).contains(&self.layer2_current_noise))
        {
            return Err(range(
                "layer2_current_noise",
                self.layer2_current_noise,
                "must be in [0, 0.2]",
            ));
        }
        if !(0.0..=1.0).contains(&self.layer2_rate_target) {
            return Err(range(
                "layer2_rate_target",
                self.layer2_rate_target,
                "must be in [0, 1]",
            ));
        }
        if !self.progress_reward.is_finite() {
            return Err(range(
                "progress_reward",
                self.progress_reward,
                "must be finite",
            ));
        }
        for (f, v) in [
            ("total_steps", self.total_steps),
            ("eval_every", self.eval_every),
            ("eval_episodes", u64::from(self.eval_episodes)),
            ("updates_per_step", u64::from(self.updates_per_step)),
        ] {
            if v == 0 {
                return Err(range(f, v, "must be at least 1"));
            }
        }
        if self.batch_size > self.buffer_size {
            return Err(range(
                "batch_size",
                format!(
                    "{} with buffer_size = {}",
                    self.batch_size, self.buffer_size
                ),
                "must not exceed buffer_size (no update could ever run)",
            ));
        }
        self.check_limits()?;
        if self.policy_delay == 0 {
            return Err(range("policy_delay", 0, "must be at least 1"));
        }
        if self.critic_hidden.contains(&0) {
            return Err(range(
                "critic_hidden",
                format!("{:?}", self.critic_hidden),
                "both widths must be at least 1",
            ));
        }
        if self.forced_turn_min_steps == 0
            || self.forced_turn_min_steps > self.forced_turn_max_steps
        {
            return Err(range(
                "forced_turn_min_steps",
                self.forced_turn_min_steps,
                "must be in [1, forced_turn_max_steps]",
            ));
        }
        if self.forced_turn_front_sectors == 0 || self.forced_turn_front_sectors > 20 {
            return Err(range(
                "forced_turn_front_sectors",
                self.forced_turn_front_sectors,
                "must be in [1, 20]",
            ));
        }
        if !(self.lidar_clip.is_finite() && self.lidar_clip >= 0.0) {
            return Err(range(
                "lidar_clip",
                self.lidar_clip,
                "must be ≥ 0 m (0 = no clamp)",
            ));
        }
        if !self.input_scale.is_empty() && self.input_scale.len() != snn::OBS_DIM {
            return Err(range(
                "input_scale",
                format!("{} values", self.input_scale.len()),
                "must be empty or have 24 values",
            ));
        }
        if let Some(n) = self
            .train_lidar_noise
            .filter(|n| !(n.is_finite() && *n >= 0.0))
        {
            return Err(range("train_lidar_noise", n, "must be ≥ 0 m"));
        }
        if let Some(p) = self.train_lidar_dropout.filter(|p| !(0.0..1.0).contains(p)) {
            return Err(range(
                "train_lidar_dropout",
                p,
                "must be a probability in [0, 1)",
            ));
        }
        self.validate_mix()?;
        self.actor_config().map(|_| ())
    }

    fn validate_mix(&self) -> Result<(), ConfigError> {
        validate_mix(&self.mix)?;
        validate_entries("validation", &self.validation)?;
        if !self.validation.is_empty() && self.validation_episodes == 0 {
            return Err(ConfigError::Invalid {
                field: "validation_episodes",
                msg: "must be >= 1 with `[[validation]]` entries".into(),
            });
        }
        if let Some(n) = self.validation_from_step.filter(|&n| n > self.total_steps) {
            return Err(ConfigError::Invalid {
                field: "validation_from_step",
                msg: format!(
                    "{n} is above total_steps ({}): no epoch would be validated",
                    self.total_steps
                ),
            });
        }
        match self.mix_from_step {
            Some(_) if self.mix.is_empty() => Err(ConfigError::Invalid {
                field: "mix_from_step",
                msg: "needs `[[mix]]` entries to switch to".into(),
            }),
            Some(n) if n >= self.total_steps => Err(ConfigError::Invalid {
                field: "mix_from_step",
                msg: format!(
                    "{n} is not below total_steps ({}): the mix would never start",
                    self.total_steps
                ),
            }),
            _ => Ok(()),
        }
    }

    /// Sizes against the workspace limits (`limits` crate) and the replay buffer against
    /// the memory budget, before anything is allocated.
    fn check_limits(&self) -> Result<(), ConfigError> {
        let lim = |field: &'static str, l: limits::Limit, v: u64| {
            l.check(v).map(|_| ()).map_err(|e| ConfigError::Limit {
                field,
                reason: e.to_string(),
            })
        };
        lim("total_steps", limits::TOTAL_STEPS, self.total_steps)?;
        lim(
            "eval_episodes",
            limits::EPISODES,
            u64::from(self.eval_episodes),
        )?;
        lim(
            "validation_episodes",
            limits::EPISODES,
            u64::from(self.validation_episodes),
        )?;
        lim("buffer_size", limits::BUFFER_SIZE, self.buffer_size as u64)?;
        lim("snn_steps", limits::SNN_STEPS, self.snn_steps as u64)?;
        lim("obs_history", limits::OBS_HISTORY, self.obs_history as u64)?;
        if let Some(k) = self.train_action_delay {
            lim("train_action_delay", limits::ACTION_DELAY, k as u64)?;
        }
        lim("actor_h1", limits::HIDDEN, self.actor_h1 as u64)?;
        lim("actor_h2", limits::HIDDEN, self.actor_h2 as u64)?;
        lim(
            "critic_hidden",
            limits::HIDDEN,
            self.critic_hidden[0] as u64,
        )?;
        lim(
            "critic_hidden",
            limits::HIDDEN,
            self.critic_hidden[1] as u64,
        )?;
        lim("batch_size", limits::BUFFER_SIZE, self.batch_size as u64)?;
        limits::memory(
            "the replay buffer",
            self.buffer_size as u128,
            transition_bytes(snn::encoding::obs_dim(self.obs_history)),
        )
        .map_err(|e| ConfigError::Limit {
            field: "buffer_size",
            reason: e.to_string(),
        })
    }

    /// The LiDAR clamp of the input stage (`None` when `lidar_clip` is 0).
    pub fn resolved_lidar_clip(&self) -> Option<f32> {
        (self.lidar_clip > 0.0).then_some(self.lidar_clip)
    }

    /// The input scale actually used (the default for the LiDAR clamp when `input_scale`
    /// is empty).
    pub fn resolved_input_scale(&self) -> Vec<f32> {
        if self.input_scale.is_empty() {
            match self.resolved_lidar_clip() {
                Some(clip) => snn::encoding::clipped_input_scale(clip),
                None => snn::encoding::default_input_scale(),
            }
        } else {
            self.input_scale.clone()
        }
    }

    /// What every training world is made to say ([`navsim::WorldOverrides`]): the
    /// `train_lidar_*` and `train_action_delay` keys.
    pub fn world_overrides(&self) -> navsim::WorldOverrides {
        navsim::WorldOverrides {
            lidar_noise_std: self.train_lidar_noise,
            lidar_dropout: self.train_lidar_dropout,
            action_delay: self.train_action_delay,
        }
    }

    /// The extra terms of the Actor loss these hyperparameters ask for.
    pub fn actor_penalties(&self) -> ActorPenalties {
        ActorPenalties {
            preact: self.preact_penalty,
            margin: self.layer2_margin_penalty,
            margin_width: self.layer2_margin_width,
            rate: self.layer2_rate_penalty,
            rate_target: self.layer2_rate_target,
        }
    }

    /// The Actor these hyperparameters describe.
    pub fn actor_config(&self) -> Result<ActorConfig, ConfigError> {
        let surrogate = match self.surrogate {
            SurrogateName::Arctan => Surrogate::ArcTan {
                slope: self.surrogate_slope,
            },
            SurrogateName::FastSigmoid => Surrogate::FastSigmoid {
                slope: self.surrogate_slope,
            },
        };
        let encoding = match self.input_encoding {
            EncodingName::Direct => InputEncoding::Direct,
            EncodingName::SplitSigned => InputEncoding::SplitSigned,
        };
        Ok(ActorConfig {
            h1: self.actor_h1,
            h2: self.actor_h2,
            steps: self.snn_steps,
            beta: self.lif_beta,
            v_th: self.v_th,
            surrogate,
            constrained: self.constrained,
            encoding,
            input_scale: self.resolved_input_scale(),
            lidar_clip: self.resolved_lidar_clip(),
            history: self.obs_history,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shipped training configs parse, and differ from the paper's recipe
    /// (`paper-td3.toml`) only where their headers say (3-step returns; 400 × 300 Critics;
    /// the penalties; the mix of worlds); `default.toml` is the preact recipe.
    #[test]
    fn shipped_screen_configs_change_only_their_lever() {
        let read = |name: &str| {
            let path = format!("{}/../../configs/{name}", env!("CARGO_MANIFEST_DIR"));
            let text = std::fs::read_to_string(&path).unwrap();
            TrainConfig::from_toml_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"))
        };
        let paper = read("paper-td3.toml");
        assert_eq!(paper.n_step, 1);
        let n3 = read("nstep3.toml");
        assert_eq!(
            n3,
            TrainConfig {
                n_step: 3,
                ..paper.clone()
            }
        );
        let small = read("nstep3-critic400.toml");
        assert_eq!(
            small,
            TrainConfig {
                critic_hidden: [400, 300],
                ..n3.clone()
            }
        );
        let preact = read("nstep3-preact.toml");
        assert_eq!(
            preact.clone(),
            TrainConfig {
                preact_penalty: 0.01,
                ..n3
            }
        );
        assert_eq!(
            read("nstep3-preact-critic400.toml"),
            TrainConfig {
                critic_hidden: [400, 300],
                ..preact.clone()
            }
        );
        // The default until 2026-12-25 is kept as default128.toml; the default itself is
        // the h256 screen that replaced it, on both cores.
        assert_eq!(read("default128.toml"), preact);
        let h256 = read("h256.toml");
        assert_eq!(
            h256,
            TrainConfig {
                actor_h1: 256,
                actor_h2: 256,
                threads: 1,
                ..preact.clone()
            }
        );
        assert_eq!(read("default.toml"), TrainConfig { threads: 2, ..h256 });
        let mix = read("mix.toml");
        assert_eq!(
            mix,
            TrainConfig {
                mix: mix.mix.clone(),
                ..paper.clone()
            }
        );
        assert_eq!(mix.mix.len(), 4);
        assert_eq!(
            read("nstep3-preact-mix.toml"),
            TrainConfig {
                mix: mix.mix.clone(),
                ..preact.clone()
            }
        );
        assert_eq!(
            read("nstep3-preact-latemix.toml"),
            TrainConfig {
                mix: mix.mix,
                mix_from_step: Some(100_000),
                ..preact.clone()
            }
        );
        assert_eq!(
            read("hw-aware.toml"),
            TrainConfig {
                layer2_margin_penalty: 100.0,
                layer2_margin_width: 0.02,
                ..preact.clone()
            }
        );
        assert_eq!(
            read("hw-noise.toml"),
            TrainConfig {
                layer2_current_noise: 0.0025,
                ..preact
            }
        );
    }

    #[test]
    fn defaults_round_trip_and_partial_files_fill_in() {
        let d = TrainConfig::default();
        assert_eq!(TrainConfig::from_toml_str(&d.to_toml_string()).unwrap(), d);
        let c = TrainConfig::from_toml_str("batch_size = 256\nconstrained = false\n").unwrap();
        assert_eq!((c.batch_size, c.constrained, c.gamma), (256, false, 0.99));
    }

    #[test]
    fn unknown_and_out_of_range_fields_are_named() {
        let e = TrainConfig::from_toml_str("batch_sise = 3")
            .unwrap_err()
            .to_string();
        assert!(e.contains("batch_sise"), "{e}");
        let e = TrainConfig::from_toml_str("gamma = 1.5")
            .unwrap_err()
            .to_string();
        assert!(e.contains("gamma") && e.contains("[0, 1]"), "{e}");
        let e = TrainConfig::from_toml_str("surrogate = \"relu\"")
            .unwrap_err()
            .to_string();
        assert!(e.contains("surrogate") && e.contains("arctan"), "{e}");
        let e = TrainConfig::from_toml_str("lidar_clip = -2.0")
            .unwrap_err()
            .to_string();
        assert!(e.contains("lidar_clip") && e.contains("≥ 0"), "{e}");
    }

    #[test]
    fn mix_from_step_needs_a_mix_and_a_step_inside_the_run() {
        let ok = TrainConfig::from_toml_str(
            "total_steps = 1000\nmix_from_step = 400\n[[mix]]\nkind = \"clutter\"\n",
        )
        .unwrap();
        assert_eq!(ok.mix_from_step, Some(400));
        let bad = |t: &str| TrainConfig::from_toml_str(t).unwrap_err().to_string();
        let e = bad("mix_from_step = 400\n");
        assert!(e.contains("mix_from_step") && e.contains("[[mix]]"), "{e}");
        let e = bad("total_steps = 1000\nmix_from_step = 1000\n[[mix]]\nkind = \"rooms\"\n");
        assert!(
            e.contains("mix_from_step") && e.contains("total_steps (1000)"),
            "{e}"
        );
    }

    #[test]
    fn validation_entries_episodes_and_start_are_checked_and_named() {
        let ok = TrainConfig::from_toml_str(
            "total_steps = 1000\nvalidation_from_step = 1000\n[[validation]]\nkind = \"rooms\"\n",
        )
        .unwrap();
        assert_eq!((ok.validation.len(), ok.validation_episodes), (1, 200));
        let bad = |t: &str| TrainConfig::from_toml_str(t).unwrap_err().to_string();
        let e = bad("[[validation]]\nkind = \"rooms\"\nweight = -1.0\n");
        assert!(e.contains("`validation[0].weight`"), "{e}");
        let e = bad("[[validation]]\nscenario = \"a.toml\"\nkind = \"rooms\"\n");
        assert!(e.contains("`validation[0].kind`"), "{e}");
        let e = bad("validation_episodes = 0\n[[validation]]\nkind = \"rooms\"\n");
        assert!(
            e.contains("validation_episodes") && e.contains(">= 1"),
            "{e}"
        );
        let e = bad("validation_episodes = 100000000\n");
        assert!(e.contains("validation_episodes"), "{e}");
        let e = bad(
            "total_steps = 1000\nvalidation_from_step = 1001\n[[validation]]\nkind = \"clutter\"\n",
        );
        assert!(
            e.contains("validation_from_step") && e.contains("total_steps (1000)"),
            "{e}"
        );
    }

    #[test]
    fn mix_entries_parse_and_bad_ones_are_named() {
        let c = TrainConfig::from_toml_str(
            "[[mix]]\nscenario = \"a.toml\"\nweight = 2.0\n[[mix]]\nkind = \"clutter\"\n",
        )
        .unwrap();
        assert_eq!(c.mix.len(), 2);
        assert_eq!(c.mix[0].scenario.as_deref(), Some("a.toml"));
        assert_eq!(
            (c.mix[1].kind, c.mix[1].weight),
            (Some(MixKind::Clutter), 1.0)
        );
        // The resolved config round-trips, mix included.
        assert_eq!(TrainConfig::from_toml_str(&c.to_toml_string()).unwrap(), c);
        let bad = |toml: &str| TrainConfig::from_toml_str(toml).unwrap_err().to_string();
        let e = bad("[[mix]]\nkind = \"rooms\"\n[[mix]]\nkind = \"rooms\"\nweight = 0.0\n");
        assert!(e.contains("mix[1].weight") && e.contains("> 0"), "{e}");
        let e = bad("[[mix]]\nkind = \"rooms\"\nweight = -1.0\n");
        assert!(e.contains("mix[0].weight"), "{e}");
        let e = bad("[[mix]]\nkind = \"maze\"\n");
        assert!(e.contains("maze") && e.contains("clutter"), "{e}");
        let e = bad("[[mix]]\nkind = \"rooms\"\nwieght = 1.0\n");
        assert!(e.contains("wieght"), "{e}");
        let e = bad("[[mix]]\nweight = 1.0\n");
        assert!(
            e.contains("mix[0].scenario") && e.contains("missing"),
            "{e}"
        );
        let e = bad("[[mix]]\nkind = \"rooms\"\nscenario = \"a.toml\"\n");
        assert!(e.contains("not both"), "{e}");
        let e = bad("n_step = 0\n");
        assert!(e.contains("n_step") && e.contains("1..=32"), "{e}");
        let e = bad("n_step = 33\n");
        assert!(e.contains("n_step"), "{e}");
        for key in [
            "preact_penalty",
            "layer2_margin_penalty",
            "layer2_rate_penalty",
        ] {
            for v in ["-0.1", "nan", "inf"] {
                let e = bad(&format!("{key} = {v}\n"));
                assert!(e.contains(key) && e.contains("≥ 0"), "{e}");
            }
        }
        for v in ["0.0", "1.5", "nan"] {
            let e = bad(&format!("layer2_margin_width = {v}\n"));
            assert!(
                e.contains("layer2_margin_width") && e.contains("(0, 1]"),
                "{e}"
            );
        }
        let e = bad("layer2_rate_target = 1.2\n");
        assert!(
            e.contains("layer2_rate_target") && e.contains("[0, 1]"),
            "{e}"
        );
        let e = bad("train_lidar_noise = -0.1\n");
        assert!(e.contains("train_lidar_noise"), "{e}");
        for text in [
            "train_lidar_dropout = 1.0\n",
            "train_lidar_dropout = -0.5\n",
        ] {
            let e = bad(text);
            assert!(
                e.contains("train_lidar_dropout") && e.contains("[0, 1)"),
                "{e}"
            );
        }
        let e = bad("train_action_delay = 100000\n");
        assert!(
            e.contains("train_action_delay") && e.contains("PHOTONAV_MAX_ACTION_DELAY"),
            "{e}"
        );
        for v in ["-0.001", "0.5", "nan"] {
            let e = bad(&format!("layer2_current_noise = {v}\n"));
            assert!(
                e.contains("layer2_current_noise") && e.contains("[0, 0.2]"),
                "{v}: {e}"
            );
        }
        assert!(TrainConfig::from_toml_str("layer2_current_noise = 0.0025\n").is_ok());
    }

    #[test]
    fn lidar_clip_sets_the_clamp_and_the_default_scale() {
        let off = TrainConfig::default();
        assert_eq!(off.actor_config().unwrap().lidar_clip, None);
        assert_eq!(off.resolved_input_scale()[0], 0.1);
        let on = TrainConfig::from_toml_str("lidar_clip = 2.5").unwrap();
        let a = on.actor_config().unwrap();
        assert_eq!(a.lidar_clip, Some(2.5));
        // Sectors ÷ 2.5 m; goal distance, heading, v, ω as before.
        assert_eq!(a.input_scale[..20], [0.4; 20]);
        assert_eq!(a.input_scale[20..], off.resolved_input_scale()[20..]);
        // An explicit scale wins over the clamp's default.
        let both = TrainConfig::from_toml_str(&format!(
            "lidar_clip = 2.5\ninput_scale = {:?}",
            vec![1.0f32; 24]
        ))
        .unwrap();
        assert_eq!(both.resolved_input_scale(), vec![1.0; 24]);
    }
}
