//! The drive node's decisions, free of any middleware: latest scan, odometry and goal in,
//! one velocity command out, with the safety rules of `photonav ros drive`.
//!
//! Every command is either the Actor's action, scaled to the robot's limits, or a zero
//! Twist with the reason ([`Hold`]): no goal, no or stale scan, no or stale odometry, an
//! invalid message (NaN, bad geometry, unknown frame), a non-finite action — or the goal
//! reached, which also clears the goal. An invalid message clears what it would have
//! replaced, so the robot stops at once rather than driving on an older reading.
//!
//! The observation is navsim's (see `navsim::Env::obs`): 20 sector minima (m), the goal
//! distance (m), the heading error to the goal (rad, in `[−π, π]`) and the previous command
//! in the Actor's units (`v` in `[0, 1]` m/s, `ω` in `[−1, 1]` rad/s). Times are seconds on
//! any monotonic clock the caller chooses.

use crate::scan::{ScanError, ScanView, resample};
use navsim::geometry::wrap_angle;
use snn::{OBS_DIM, SpikingActor};
use thiserror::Error;

/// LiDAR sectors the Actor reads (the rest of its 24 inputs are goal and velocity).
pub const SECTORS: usize = OBS_DIM - navsim::EXTRA_OBS;

/// Settings of the drive node's controller.
#[derive(Clone, Debug, PartialEq)]
pub struct DriveSettings {
    /// Linear speed (m/s) sent for the Actor's full forward action (its 1 m/s).
    pub max_linear: f64,
    /// Angular speed (rad/s) sent for the Actor's full turn (its 1 rad/s).
    pub max_angular: f64,
    /// A scan or odometry older than this (s) stops the robot.
    pub stale_s: f64,
    /// Distance to the goal below which it counts as reached (m).
    pub goal_tolerance: f64,
    /// The `frame_id` scans must carry: the LiDAR, taken at the robot centre, facing ahead.
    pub scan_frame: String,
    /// The `frame_id` odometry and goals must carry (the odometry's fixed frame).
    pub odom_frame: String,
}

impl Default for DriveSettings {
    fn default() -> Self {
        DriveSettings {
            max_linear: 1.0,
            max_angular: 1.0,
            stale_s: 0.5,
            goal_tolerance: 0.3,
            scan_frame: "base_scan".into(),
            odom_frame: "odom".into(),
        }
    }
}

/// The fields of a `nav_msgs/msg/Odometry` the controller reads.
#[derive(Clone, Copy, Debug)]
pub struct OdomView<'a> {
    /// `header.frame_id`.
    pub frame_id: &'a str,
    /// Position x, y (m).
    pub position: [f64; 2],
    /// Orientation quaternion x, y, z, w.
    pub orientation: [f64; 4],
}

/// The fields of a `geometry_msgs/msg/PoseStamped` goal the controller reads.
#[derive(Clone, Copy, Debug)]
pub struct GoalView<'a> {
    /// `header.frame_id`.
    pub frame_id: &'a str,
    /// Goal position x, y (m).
    pub position: [f64; 2],
}

/// Why a message was refused.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum InputError {
    /// The scan's geometry or ranges are invalid.
    #[error(transparent)]
    Scan(#[from] ScanError),
    /// A message came in a frame the controller cannot use.
    #[error("{topic}: frame_id {got:?} is not the expected {want:?}")]
    Frame {
        /// Which input.
        topic: &'static str,
        /// The frame it carried.
        got: String,
        /// The frame expected.
        want: String,
    },
    /// A number in the message is NaN or infinite, or the quaternion has no length.
    #[error("{topic}: {what} is not finite")]
    NotFinite {
        /// Which input.
        topic: &'static str,
        /// Which field.
        what: &'static str,
    },
}

/// Why the command is a zero Twist.
#[derive(Clone, Debug, PartialEq)]
pub enum Hold {
    /// No goal has been given (or the last was reached or refused).
    NoGoal,
    /// No valid scan yet (or the last was refused).
    NoScan,
    /// The last scan is older than the stale limit (its age in s).
    StaleScan(f64),
    /// No valid odometry yet (or the last was refused).
    NoOdom,
    /// The last odometry is older than the stale limit (its age in s).
    StaleOdom(f64),
    /// The observation or the Actor's action was not finite.
    NotFinite,
    /// The goal was reached (its position); the goal is cleared.
    Reached([f64; 2]),
}

impl std::fmt::Display for Hold {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Hold::NoGoal => write!(f, "no goal"),
            Hold::NoScan => write!(f, "no valid scan"),
            Hold::StaleScan(a) => write!(f, "scan is stale ({:.0} ms old)", a * 1e3),
            Hold::NoOdom => write!(f, "no valid odometry"),
            Hold::StaleOdom(a) => write!(f, "odometry is stale ({:.0} ms old)", a * 1e3),
            Hold::NotFinite => write!(f, "observation or action not finite"),
            Hold::Reached(g) => write!(f, "goal ({:.3}, {:.3}) reached", g[0], g[1]),
        }
    }
}

/// One command: the Twist to send (`linear.x` m/s, `angular.z` rad/s) and, when it is zero
/// for a reason, the reason.
#[derive(Clone, Debug, PartialEq)]
pub struct Command {
    /// `linear.x` (m/s).
    pub linear: f64,
    /// `angular.z` (rad/s).
    pub angular: f64,
    /// Why the command is zero, if it is held.
    pub hold: Option<Hold>,
}

/// The drive node's state: the Actor and the latest valid inputs.
#[derive(Debug)]
pub struct Controller {
    actor: SpikingActor,
    settings: DriveSettings,
    scan: Option<(Vec<f64>, f64)>,
    odom: Option<([f64; 3], f64)>,
    goal: Option<[f64; 2]>,
    prev: [f64; 2],
    /// The sectors of the Actor's earlier control steps, latest first (its observation
    /// history; empty without one), and whether they hold a run of steps yet.
    past: Vec<f32>,
    past_valid: bool,
    obs: Vec<f32>,
}

impl Controller {
    /// A controller driving with `actor` (which reads 20 sectors + 4, then 20 sectors per
    /// earlier control step of its observation history).
    pub fn new(actor: SpikingActor, settings: DriveSettings) -> Self {
        let (history, width) = (actor.config.history, actor.config.obs_dim());
        Controller {
            actor,
            settings,
            scan: None,
            odom: None,
            goal: None,
            prev: [0.0; 2],
            past: vec![0.0; history * SECTORS],
            past_valid: false,
            obs: vec![0.0; width],
        }
    }

    /// The settings.
    pub fn settings(&self) -> &DriveSettings {
        &self.settings
    }

    /// The current goal, if any.
    pub fn goal(&self) -> Option<[f64; 2]> {
        self.goal
    }

    /// Takes a scan received at time `now`. A refused scan clears the last one. On success
    /// returns how many sectors the scan did not cover (they read its `range_max`).
    pub fn on_scan(&mut self, scan: &ScanView<'_>, now: f64) -> Result<usize, InputError> {
        let r = self.check_scan(scan);
        match r {
            Ok(s) => {
                let uncovered = s.uncovered;
                self.scan = Some((s.values, now));
                Ok(uncovered)
            }
            Err(e) => {
                self.scan = None;
                Err(e)
            }
        }
    }

    fn check_scan(&self, scan: &ScanView<'_>) -> Result<crate::scan::Sectors, InputError> {
        if scan.frame_id != self.settings.scan_frame {
            return Err(InputError::Frame {
                topic: "scan",
                got: scan.frame_id.into(),
                want: self.settings.scan_frame.clone(),
            });
        }
        Ok(resample(scan, SECTORS)?)
    }

    /// Takes odometry received at time `now`. A refused message clears the last one.
    pub fn on_odom(&mut self, odom: &OdomView<'_>, now: f64) -> Result<(), InputError> {
        let r = self.check_odom(odom);
        self.odom = r.as_ref().ok().map(|&p| (p, now));
        r.map(|_| ())
    }

    fn check_odom(&self, odom: &OdomView<'_>) -> Result<[f64; 3], InputError> {
        self.check_frame("odom", odom.frame_id)?;
        let bad = |what| InputError::NotFinite {
            topic: "odom",
            what,
        };
        if !odom.position.iter().all(|v| v.is_finite()) {
            return Err(bad("pose.pose.position"));
        }
        let [x, y, z, w] = odom.orientation;
        let norm2 = x * x + y * y + z * z + w * w;
        if !(norm2.is_finite() && norm2 > 1e-12) {
            return Err(bad("pose.pose.orientation"));
        }
        // Yaw of the (normalised) rotation about z.
        let yaw = (2.0 * (w * z + x * y)).atan2(norm2 - 2.0 * (y * y + z * z));
        Ok([odom.position[0], odom.position[1], yaw])
    }

    /// Takes a goal. A refused goal clears the last one (the robot stops rather than go on
    /// to a goal the operator has replaced).
    pub fn on_goal(&mut self, goal: &GoalView<'_>) -> Result<(), InputError> {
        let r = self.check_frame("goal_pose", goal.frame_id).and_then(|()| {
            if goal.position.iter().all(|v| v.is_finite()) {
                Ok(goal.position)
            } else {
                Err(InputError::NotFinite {
                    topic: "goal_pose",
                    what: "pose.position",
                })
            }
        });
        self.goal = r.as_ref().ok().copied();
        r.map(|_| ())
    }

    /// Forgets the last scan (its topic delivered something undecodable).
    pub fn clear_scan(&mut self) {
        self.scan = None;
    }

    /// Forgets the last odometry.
    pub fn clear_odom(&mut self) {
        self.odom = None;
    }

    /// Forgets the goal.
    pub fn clear_goal(&mut self) {
        self.goal = None;
    }

    fn check_frame(&self, topic: &'static str, frame: &str) -> Result<(), InputError> {
        if frame == self.settings.odom_frame {
            Ok(())
        } else {
            Err(InputError::Frame {
                topic,
                got: frame.into(),
                want: self.settings.odom_frame.clone(),
            })
        }
    }

    /// The command for time `now`.
    pub fn step(&mut self, now: f64) -> Command {
        match self.decide(now) {
            Ok((v, w)) => {
                self.prev = [v, w];
                Command {
                    linear: v * self.settings.max_linear,
                    angular: w * self.settings.max_angular,
                    hold: None,
                }
            }
            Err(hold) => {
                // A hold stops the robot: the next command starts afresh, as an episode does.
                self.prev = [0.0; 2];
                self.past_valid = false;
                Command {
                    linear: 0.0,
                    angular: 0.0,
                    hold: Some(hold),
                }
            }
        }
    }

    /// The Actor's `(v, ω)` in its own units, or why the robot must hold.
    fn decide(&mut self, now: f64) -> Result<(f64, f64), Hold> {
        let goal = self.goal.ok_or(Hold::NoGoal)?;
        let (sectors, t_scan) = self.scan.as_ref().ok_or(Hold::NoScan)?;
        let age = now - t_scan;
        if age > self.settings.stale_s {
            return Err(Hold::StaleScan(age));
        }
        let ([x, y, yaw], t_odom) = self.odom.ok_or(Hold::NoOdom)?;
        let age = now - t_odom;
        if age > self.settings.stale_s {
            return Err(Hold::StaleOdom(age));
        }
        let (dx, dy) = (goal[0] - x, goal[1] - y);
        let dist = dx.hypot(dy);
        if dist < self.settings.goal_tolerance {
            self.goal = None;
            return Err(Hold::Reached(goal));
        }
        let obs = &mut self.obs;
        for (o, s) in obs.iter_mut().zip(sectors) {
            *o = *s as f32;
        }
        obs[SECTORS] = dist as f32;
        obs[SECTORS + 1] = wrap_angle(dy.atan2(dx) - yaw) as f32;
        obs[SECTORS + 2] = self.prev[0] as f32;
        obs[SECTORS + 3] = self.prev[1] as f32;
        // The history, as navsim's Env keeps it: at the first step every slot is this scan.
        let (now_sectors, past) = obs.split_at_mut(OBS_DIM);
        for k in 0..self.past.len() / SECTORS {
            let src = if self.past_valid {
                &self.past[k * SECTORS..(k + 1) * SECTORS]
            } else {
                &now_sectors[..SECTORS]
            };
            past[k * SECTORS..(k + 1) * SECTORS].copy_from_slice(src);
        }
        if !obs.iter().all(|v| v.is_finite()) {
            return Err(Hold::NotFinite);
        }
        let a = self.actor.act(obs);
        if !a.iter().all(|v| v.is_finite()) {
            return Err(Hold::NotFinite);
        }
        if !self.past.is_empty() {
            // Shift one step back: this scan becomes the latest earlier one.
            let n = self.past.len();
            self.past[..SECTORS].copy_from_slice(&obs[..SECTORS]);
            self.past[SECTORS..].copy_from_slice(&obs[OBS_DIM..OBS_DIM + n - SECTORS]);
            self.past_valid = true;
        }
        Ok(navsim::action_to_velocity([
            f64::from(a[0]),
            f64::from(a[1]),
        ]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use snn::ActorConfig;
    use std::f64::consts::{FRAC_PI_2, PI};

    fn actor() -> SpikingActor {
        SpikingActor::with_seed(ActorConfig::default(), 3)
    }

    fn ranges() -> Vec<f32> {
        vec![3.0; 180]
    }

    fn scan<'a>(frame: &'a str, r: &'a [f32]) -> ScanView<'a> {
        let inc = (PI / 180.0) as f32;
        ScanView {
            frame_id: frame,
            angle_min: -(FRAC_PI_2 as f32) + 0.5 * inc,
            angle_max: (FRAC_PI_2 as f32) - 0.5 * inc,
            angle_increment: inc,
            range_min: 0.1,
            range_max: 10.0,
            ranges: r,
        }
    }

    fn odom(x: f64, y: f64, yaw: f64) -> OdomView<'static> {
        OdomView {
            frame_id: "odom",
            position: [x, y],
            orientation: [0.0, 0.0, (yaw / 2.0).sin(), (yaw / 2.0).cos()],
        }
    }

    fn goal(x: f64, y: f64) -> GoalView<'static> {
        GoalView {
            frame_id: "odom",
            position: [x, y],
        }
    }

    fn ready() -> Controller {
        let mut c = Controller::new(actor(), DriveSettings::default());
        let r = ranges();
        c.on_scan(&scan("base_scan", &r), 0.0).unwrap();
        c.on_odom(&odom(0.0, 0.0, 0.0), 0.0).unwrap();
        c.on_goal(&goal(3.0, 1.0)).unwrap();
        c
    }

    /// The command is the Actor's action on navsim's observation for the same state,
    /// scaled by the limits; the previous command feeds the next observation.
    #[test]
    fn command_is_the_actors_action_on_navsims_observation() {
        let mut c = ready();
        c.settings.max_linear = 0.22;
        c.settings.max_angular = 2.0;
        let mut reference = actor();
        let mut obs = [3.0f32; OBS_DIM];
        obs[20] = 10f64.sqrt() as f32;
        obs[21] = 1f64.atan2(3.0) as f32;
        obs[22] = 0.0;
        obs[23] = 0.0;
        let a = reference.act(&obs);
        let (v, w) = navsim::action_to_velocity([f64::from(a[0]), f64::from(a[1])]);
        let cmd = c.step(0.05);
        assert_eq!(cmd.hold, None);
        assert_eq!((cmd.linear, cmd.angular), (v * 0.22, w * 2.0));
        obs[22] = v as f32;
        obs[23] = w as f32;
        let a = reference.act(&obs);
        let (v, w) = navsim::action_to_velocity([f64::from(a[0]), f64::from(a[1])]);
        let cmd = c.step(0.1);
        assert_eq!((cmd.linear, cmd.angular), (v * 0.22, w * 2.0));
    }

    /// With an observation history, the first command sees its own scan in every earlier
    /// slot (as navsim's Env after a reset), the next one the scan of the step before.
    #[test]
    fn history_carries_the_scan_of_the_step_before() {
        let cfg = ActorConfig {
            history: 1,
            ..ActorConfig::default()
        };
        let mut reference = SpikingActor::with_seed(cfg.clone(), 3);
        let mut c = Controller::new(SpikingActor::with_seed(cfg, 3), DriveSettings::default());
        let (near, far) = (vec![1.5f32; 180], vec![3.0f32; 180]);
        c.on_scan(&scan("base_scan", &near), 0.0).unwrap();
        c.on_odom(&odom(0.0, 0.0, 0.0), 0.0).unwrap();
        c.on_goal(&goal(3.0, 1.0)).unwrap();
        let mut obs = vec![1.5f32; 44];
        obs[20] = 10f64.sqrt() as f32;
        obs[21] = 1f64.atan2(3.0) as f32;
        obs[22] = 0.0;
        obs[23] = 0.0;
        let a = reference.act(&obs);
        let (v, w) = navsim::action_to_velocity([f64::from(a[0]), f64::from(a[1])]);
        let cmd = c.step(0.05);
        assert_eq!((cmd.linear, cmd.angular), (v, w));
        c.on_scan(&scan("base_scan", &far), 0.06).unwrap();
        obs[..20].fill(3.0);
        (obs[22], obs[23]) = (v as f32, w as f32);
        let a = reference.act(&obs);
        let (v2, w2) = navsim::action_to_velocity([f64::from(a[0]), f64::from(a[1])]);
        let cmd = c.step(0.1);
        assert_eq!((cmd.linear, cmd.angular), (v2, w2));
    }

    #[test]
    fn yaw_comes_from_the_quaternion() {
        let mut c = ready();
        // Facing the goal exactly: heading error 0. Compare with a controller whose odom
        // quaternion is scaled (not normalised): same yaw, same command.
        let yaw = 1f64.atan2(3.0);
        c.on_odom(&odom(0.0, 0.0, yaw), 0.0).unwrap();
        let a = c.step(0.0);
        let mut d = ready();
        let q = odom(0.0, 0.0, yaw).orientation.map(|v| 2.5 * v);
        d.on_odom(
            &OdomView {
                frame_id: "odom",
                position: [0.0, 0.0],
                orientation: q,
            },
            0.0,
        )
        .unwrap();
        assert_eq!(d.step(0.0), a);
        assert!((d.odom.unwrap().0[2] - yaw).abs() < 1e-12);
    }

    #[test]
    fn holds_without_goal_scan_or_odom() {
        let mut c = Controller::new(actor(), DriveSettings::default());
        assert_eq!(c.step(0.0).hold, Some(Hold::NoGoal));
        c.on_goal(&goal(3.0, 1.0)).unwrap();
        assert_eq!(c.step(0.0).hold, Some(Hold::NoScan));
        let r = ranges();
        c.on_scan(&scan("base_scan", &r), 0.0).unwrap();
        assert_eq!(c.step(0.0).hold, Some(Hold::NoOdom));
        c.on_odom(&odom(0.0, 0.0, 0.0), 0.0).unwrap();
        assert_eq!(c.step(0.0).hold, None);
    }

    #[test]
    fn stale_inputs_stop_the_robot() {
        let mut c = ready();
        let r = ranges();
        c.on_scan(&scan("base_scan", &r), 1.0).unwrap();
        let cmd = c.step(1.0);
        assert_eq!(cmd.hold, Some(Hold::StaleOdom(1.0)));
        assert_eq!((cmd.linear, cmd.angular), (0.0, 0.0));
        c.on_odom(&odom(0.0, 0.0, 0.0), 1.0).unwrap();
        assert_eq!(
            c.step(1.5).hold,
            None,
            "exactly at the limit is still fresh"
        );
        assert!(matches!(c.step(1.6).hold, Some(Hold::StaleScan(a)) if (a - 0.6).abs() < 1e-12));
    }

    #[test]
    fn invalid_messages_clear_their_input() {
        let mut c = ready();
        let mut r = ranges();
        r[5] = f32::NAN;
        let e = c.on_scan(&scan("base_scan", &r), 0.0).unwrap_err();
        assert_eq!(
            e,
            InputError::Scan(ScanError::NanRange {
                index: 5,
                rays: 180
            })
        );
        assert_eq!(c.step(0.0).hold, Some(Hold::NoScan));

        let mut c = ready();
        let r = ranges();
        let e = c.on_scan(&scan("laser_link", &r), 0.0).unwrap_err();
        assert!(e.to_string().contains("\"laser_link\""), "{e}");
        assert_eq!(c.step(0.0).hold, Some(Hold::NoScan));

        let mut c = ready();
        let e = c.on_scan(&scan("base_scan", &[]), 0.0).unwrap_err();
        assert_eq!(e, InputError::Scan(ScanError::Empty));
        assert_eq!(c.step(0.0).hold, Some(Hold::NoScan));

        let mut c = ready();
        assert!(c.on_odom(&odom(f64::NAN, 0.0, 0.0), 0.0).is_err());
        assert_eq!(c.step(0.0).hold, Some(Hold::NoOdom));
        let mut c = ready();
        let mut o = odom(0.0, 0.0, 0.0);
        o.orientation = [0.0; 4];
        assert!(c.on_odom(&o, 0.0).is_err());
        assert_eq!(c.step(0.0).hold, Some(Hold::NoOdom));
        let mut c = ready();
        o = odom(0.0, 0.0, 0.0);
        o.frame_id = "map";
        assert!(c.on_odom(&o, 0.0).is_err());

        let mut c = ready();
        assert!(c.on_goal(&goal(f64::INFINITY, 0.0)).is_err());
        assert_eq!(c.step(0.0).hold, Some(Hold::NoGoal));
        let mut c = ready();
        let mut g = goal(1.0, 1.0);
        g.frame_id = "map";
        let e = c.on_goal(&g).unwrap_err().to_string();
        assert!(e.contains("goal_pose") && e.contains("\"map\""), "{e}");
        assert_eq!(c.step(0.0).hold, Some(Hold::NoGoal));
    }

    #[test]
    fn reaching_the_goal_stops_and_clears_it() {
        let mut c = ready();
        c.on_odom(&odom(2.8, 1.0, 0.0), 0.0).unwrap(); // 0.2 m < 0.3 m
        let cmd = c.step(0.0);
        assert_eq!(cmd.hold, Some(Hold::Reached([3.0, 1.0])));
        assert_eq!((cmd.linear, cmd.angular), (0.0, 0.0));
        assert_eq!(c.goal(), None);
        assert_eq!(c.step(0.0).hold, Some(Hold::NoGoal));
    }

    #[test]
    fn a_held_command_resets_the_previous_velocity() {
        let mut c = ready();
        let first = c.step(0.0);
        c.step(0.0);
        c.goal = None;
        c.step(0.0);
        c.on_goal(&goal(3.0, 1.0)).unwrap();
        assert_eq!(
            c.step(0.0),
            first,
            "after a hold the observation sees v = ω = 0 again"
        );
    }
}
