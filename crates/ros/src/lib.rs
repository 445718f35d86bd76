//! ROS 2 nodes for photonav, over Zenoh in rmw_zenoh's wire format (through the `hiroz`
//! crate), so a pure-Rust program is a ROS 2 node without a ROS installation.
//!
//! - [`control`] and [`scan`]: the drive node's decisions — a `LaserScan` of any ray count
//!   resampled into the Actor's 20 sectors, the observation, the safety rules. No
//!   middleware; always built.
//! - With the `zenoh` feature: `drive` (the spiking Actor as a ROS 2 node: `/scan`, `/odom`,
//!   `/goal_pose` in, `/cmd_vel` out), `sim` (navsim's world as a ROS 2 robot: `/cmd_vel`,
//!   `/goal_pose` in, `/scan`, `/odom`, `/tf`, `/clock` out) and `router` (a Zenoh router
//!   in the process, configured as `rmw_zenohd`).
//!
//! ```
//! use ros::control::{Controller, DriveSettings, GoalView, Hold};
//! let actor = snn::SpikingActor::with_seed(snn::ActorConfig::default(), 0);
//! let mut c = Controller::new(actor, DriveSettings::default());
//! c.on_goal(&GoalView { frame_id: "odom", position: [3.0, 1.0] }).unwrap();
//! // No scan yet: a zero Twist, and the reason.
//! assert_eq!(c.step(0.0).hold, Some(Hold::NoScan));
//! ```

pub mod control;
pub mod scan;

#[cfg(feature = "zenoh")]
pub mod drive;
#[cfg(feature = "zenoh")]
pub mod link;
#[cfg(feature = "zenoh")]
pub mod router;
#[cfg(feature = "zenoh")]
pub mod sim;
