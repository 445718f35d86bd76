//! navsim: a fast, exact, headless 2D LiDAR navigation world for a differential-drive robot.
//!
//! The task of the TD3 Gazebo navigation setup — reach a random goal in a 10 m × 10 m
//! arena with walls and boxes, seeing only a 180° LiDAR — without Gazebo: a scenario file
//! ([`Scenario`]) describes the world, [`Env`] runs episodes, and every reading is an exact
//! ray cast against the obstacle shapes ([`geometry`]) or an occupancy map ([`grid`]).
//!
//! ```
//! use navsim::{Env, Scenario};
//! let toml = r#"
//! [world]
//! width = 10.0
//! height = 10.0
//! [random_boxes]
//! count = 4
//! "#;
//! let scenario = Scenario::from_toml(toml, "<inline>", None).unwrap();
//! let mut env = Env::new(scenario, 7);
//! let obs = env.reset().unwrap();
//! assert_eq!(obs.len(), 24);
//! let out = env.step([0.0, 0.1]);
//! assert!(out.reward.is_finite());
//! ```

pub mod barn;
pub mod baseline;
mod broad;
mod cull;
mod dynamic;
mod env;
pub mod episode;
mod error;
pub mod geometry;
pub mod grid;
mod lidar;
mod map;
pub mod planning;
mod rays;
mod robot;
mod scenario;
mod table;
pub mod workload;
mod world;
pub mod worldgen;

pub use dynamic::Mover;
pub use env::{COLLISION_REWARD, EXTRA_OBS, Env, GOAL_REWARD, StepOutcome, shaping_reward};
pub use episode::{EpisodeResult, EvalSummary};
pub use error::NavError;
pub use lidar::Lidar;
pub use map::load_ros_map;
pub use robot::{Pose, action_to_velocity, integrate};
pub use scenario::{
    DynamicSpec, EpisodeSpec, LidarSpec, ObstacleSpec, RandomBoxesSpec, RobotSpec, Scenario,
    ScenarioSpec, TaskSpec, WorldSpec,
};
pub use world::{BroadPhase, GRID_MIN_SHAPES, World};
pub use worldgen::{MixEpisode, WorldKind, WorldMix, WorldOverrides, WorldSource};
