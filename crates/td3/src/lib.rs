//! `td3`: the learning core of photonav — twin Critics, target networks, the TD3 update,
//! a replay buffer, exploration helpers and run summaries. The update itself knows
//! nothing of the environment; [`train::Trainer`] runs it against a `navsim::Env`.
//!
//! ```
//! use td3::{Explorer, ReplayBuffer, Td3, TrainConfig};
//!
//! let cfg = TrainConfig { batch_size: 8, critic_hidden: [16, 16], actor_h1: 8, actor_h2: 8, ..TrainConfig::default() };
//! let mut agent = Td3::new(&cfg).unwrap();
//! let mut explorer = Explorer::new(&cfg);
//! let mut replay = ReplayBuffer::new(1000);
//! let obs = [3.0f32; 24];
//! for step in 0..20 {
//!     let action = explorer.action(agent.act(&obs), &obs, step); // noise or forced turn
//!     let (reward, next_obs, terminated) = (0.0, obs, false);     // from the environment
//!     replay.push(&obs, &action, reward, &next_obs, terminated);  // truncation: terminated = false
//! }
//! let stats = agent.update(&replay);
//! assert!(stats.critic_loss.is_finite());
//! ```
//!
//! # Speed
//!
//! `cargo bench -p td3 --bench update` times one full update (both Critics, and the delayed
//! Actor step amortised: each iteration is 2 updates) at batch 64 and 256, single-threaded
//! and with 2 threads; `cargo run --release -p td3 --example update_speed` prints the figures
//! `photonav bench` reports ([`bench::td3_updates_per_s`], `snn::bench::actor_inference_us`).
//! With `threads = 2` the twin Critics train on one thread each (results are bit-identical
//! to the serial order) and large products use both cores.

pub mod agent;
pub mod bench;
pub mod checkpoint;
pub mod config;
pub mod critic;
pub mod curriculum;
pub mod evaluate;
pub mod explore;
pub mod metrics;
pub mod nstep;
pub mod replay;
pub mod resume;
pub mod rng;
pub mod train;

pub use agent::{Td3, Td3Params, UpdateStats, smoothed_actions, td_targets};
pub use config::{ConfigError, EncodingName, MixEntry, MixKind, SurrogateName, TrainConfig};
pub use critic::Critic;
pub use curriculum::Curriculum;
pub use evaluate::{EpisodeResult, EvalSummary, evaluate, run_episode, summarise};
pub use explore::{Explorer, ForcedTurn, NoiseSchedule, gaussian_noise};
pub use metrics::tail_mean_std;
pub use nstep::NStep;
pub use replay::{Batch, ReplayBuffer};
pub use rng::component_rng;
pub use train::{EpochMetrics, METRICS_COLUMNS, TrainError, Trainer, Validation};
