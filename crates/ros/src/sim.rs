//! `photonav ros sim`: navsim's world as a ROS 2 robot, a headless stand-in for Gazebo.
//!
//! Each control period (`dt` of the scenario, 0.1 s) of simulated time the node publishes
//! `/clock` (`rosgraph_msgs/msg/Clock`), `/odom` (`nav_msgs/msg/Odometry`, `odom` →
//! `base_link`), `/tf` (`tf2_msgs/msg/TFMessage`, the same transform) and `/scan`
//! (`sensor_msgs/msg/LaserScan` in `base_scan`, the scenario's LiDAR: by default 180 rays
//! over the front 180°), all stamped with simulated time; `/tf_static` carries `base_link` →
//! `base_scan` (identity: navsim's LiDAR sits at the robot centre). Then it waits for the
//! period (divided by `rate`, so `rate = 10` runs ten times faster than real time), and
//! steps the world with the latest `/cmd_vel` — clipped to the robot's limits (0..1 m/s,
//! ±1 rad/s), and zero when none came for `cmd_timeout_s` of simulated time, as a robot
//! base's watchdog does. `/goal_pose` sets the goal it reports reaching; with
//! `announce_goal` the node also publishes its scenario's goal there once (transient-local,
//! so a drive node started later still gets it). A collision freezes the robot where it hit.

use crate::link::{
    Arrival, Connection, Log, RosError, decode, latched, open_node, ros_time, subscribe_raw,
};
use hiroz::Builder;
use hiroz::qos::QosProfile;
use hiroz_msgs::builtin_interfaces::Time;
use hiroz_msgs::geometry_msgs::{PoseStamped, Quaternion, TransformStamped, Twist};
use hiroz_msgs::nav_msgs::Odometry;
use hiroz_msgs::rosgraph_msgs::Clock;
use hiroz_msgs::sensor_msgs::LaserScan;
use hiroz_msgs::tf2_msgs::TFMessage;
use navsim::{Env, Pose};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::{Duration, Instant};

/// Topic names of the sim node.
#[derive(Clone, Debug, PartialEq)]
pub struct SimTopics {
    /// LaserScan output.
    pub scan: String,
    /// Odometry output.
    pub odom: String,
    /// Transform output.
    pub tf: String,
    /// Static transform output.
    pub tf_static: String,
    /// Simulated clock output.
    pub clock: String,
    /// Twist input.
    pub cmd_vel: String,
    /// Goal input (and, with `announce_goal`, output).
    pub goal: String,
}

impl Default for SimTopics {
    fn default() -> Self {
        SimTopics {
            scan: "/scan".into(),
            odom: "/odom".into(),
            tf: "/tf".into(),
            tf_static: "/tf_static".into(),
            clock: "/clock".into(),
            cmd_vel: "/cmd_vel".into(),
            goal: "/goal_pose".into(),
        }
    }
}

/// Frame names of the sim node.
#[derive(Clone, Debug, PartialEq)]
pub struct SimFrames {
    /// The odometry frame (where the robot starts its episode; also `map`).
    pub odom: String,
    /// The robot body.
    pub base: String,
    /// The LiDAR.
    pub scan: String,
}

impl Default for SimFrames {
    fn default() -> Self {
        SimFrames {
            odom: "odom".into(),
            base: "base_link".into(),
            scan: "base_scan".into(),
        }
    }
}

/// Everything `photonav ros sim` needs besides the world.
#[derive(Clone, Debug, PartialEq)]
pub struct SimOptions {
    /// Router and domain.
    pub connection: Connection,
    /// Topic names.
    pub topics: SimTopics,
    /// Frame names.
    pub frames: SimFrames,
    /// Simulated seconds per wall-clock second.
    pub rate: f64,
    /// Publish the episode's goal on the goal topic once at start.
    pub announce_goal: bool,
    /// A `cmd_vel` older than this (simulated s) counts as zero.
    pub cmd_timeout_s: f64,
    /// Stop after this many steps (`None`: run until stopped).
    pub max_steps: Option<u64>,
    /// ROS node name.
    pub node_name: String,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions {
            connection: Connection::default(),
            topics: SimTopics::default(),
            frames: SimFrames::default(),
            rate: 1.0,
            announce_goal: true,
            cmd_timeout_s: 0.5,
            max_steps: None,
            node_name: "photonav_sim".into(),
        }
    }
}

/// The sim's state, shared with whoever watches it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SimStatus {
    /// Steps taken.
    pub steps: u64,
    /// Simulated time (s).
    pub time: f64,
    /// Robot pose.
    pub pose: Pose,
    /// Current goal.
    pub goal: [f64; 2],
    /// The current goal has been reached.
    pub reached: bool,
    /// The robot hit something (and is frozen).
    pub collided: bool,
    /// `cmd_vel` messages taken.
    pub commands: u64,
    /// Steps taken when the first `cmd_vel` came (it drives the next step).
    pub first_command_at: Option<u64>,
    /// Messages refused (malformed, non-finite, unknown frame).
    pub refused: u64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Input {
    Cmd,
    Goal,
}

/// Yaw about z as a quaternion.
fn yaw_quaternion(yaw: f64) -> Quaternion {
    let (s, c) = (yaw / 2.0).sin_cos();
    Quaternion {
        x: 0.0,
        y: 0.0,
        z: s,
        w: c,
    }
}

/// Checks the options.
pub fn check_options(o: &SimOptions) -> Result<(), RosError> {
    for (name, v) in [("--rate", o.rate), ("--cmd-timeout-ms", o.cmd_timeout_s)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(RosError::Setting(format!(
                "{name} must be a positive finite number, got {v}"
            )));
        }
    }
    Ok(())
}

/// Runs the sim on `env` (already reset to its episode) until `stop` is set or
/// `max_steps` steps; keeps `status` current and returns the final status.
pub fn run(
    mut env: Env,
    opts: &SimOptions,
    log: &Log,
    stop: &AtomicBool,
    status: &Mutex<SimStatus>,
) -> Result<SimStatus, RosError> {
    check_options(opts)?;
    let (_ctx, node) = open_node(&opts.connection, &opts.node_name)?;
    let t = &opts.topics;
    let f = &opts.frames;
    macro_rules! publisher {
        ($ty:ty, $topic:expr, $qos:expr) => {
            node.create_pub::<$ty>($topic)
                .with_qos($qos)
                .build()
                .map_err(|e| RosError::zenoh(format!("advertising {}", $topic), e))
        };
    }
    let qos = QosProfile::default();
    let clock_pub = publisher!(Clock, &t.clock, qos)?;
    let odom_pub = publisher!(Odometry, &t.odom, qos)?;
    let tf_pub = publisher!(TFMessage, &t.tf, qos)?;
    let scan_pub = publisher!(LaserScan, &t.scan, qos)?;
    let static_pub = publisher!(TFMessage, &t.tf_static, latched())?;
    let goal_pub = publisher!(PoseStamped, &t.goal, latched())?;
    let (tx, rx) = mpsc::channel();
    let _cmd = subscribe_raw::<Twist, _>(&node, &t.cmd_vel, qos, Input::Cmd, tx.clone())?;
    let _goal = subscribe_raw::<PoseStamped, _>(&node, &t.goal, latched(), Input::Goal, tx)?;
    let fail = |topic: &str, e: zenoh::Error| RosError::zenoh(format!("publishing on {topic}"), e);

    let spec = env.scenario().spec.clone();
    let dt = spec.robot.dt;
    let lidar = env.lidar().clone();
    let s = lidar.sectors;
    let mut st = SimStatus {
        pose: env.pose(),
        goal: [env.goal().x, env.goal().y],
        ..SimStatus::default()
    };
    let mut stat = TransformStamped::default();
    stat.header.frame_id = f.base.clone();
    stat.child_frame_id = f.scan.clone();
    stat.transform.rotation.w = 1.0;
    static_pub
        .publish(&TFMessage {
            transforms: vec![stat],
        })
        .map_err(|e| fail(&t.tf_static, e))?;
    if opts.announce_goal {
        let mut g = PoseStamped::default();
        g.header.frame_id = f.odom.clone();
        g.pose.position.x = st.goal[0];
        g.pose.position.y = st.goal[1];
        g.pose.orientation.w = 1.0;
        goal_pub.publish(&g).map_err(|e| fail(&t.goal, e))?;
    }
    log(&format!(
        "sim: {} at ({:.3}, {:.3}, yaw {:.3}), goal ({:.3}, {:.3}); {}x real time; node {} on \
         domain {} via {}",
        env.scenario().source,
        st.pose.x,
        st.pose.y,
        st.pose.yaw,
        st.goal[0],
        st.goal[1],
        opts.rate,
        opts.node_name,
        opts.connection.domain,
        opts.connection.router
    ));

    let tick = Duration::from_secs_f64(dt / opts.rate);
    let t0 = Instant::now();
    let mut cmd = ([0.0f64; 2], f64::NEG_INFINITY); // (v, ω), simulated time taken
    let mut clipped_logged = false;
    loop {
        // Publish the state of step k, stamped with simulated time.
        let time = st.steps as f64 * dt;
        let stamp: Time = ros_time(time);
        let pose = env.pose();
        clock_pub
            .publish(&Clock { clock: stamp })
            .map_err(|e| fail(&t.clock, e))?;
        let obs = env.obs();
        let mut odom = Odometry::default();
        odom.header.stamp = stamp;
        odom.header.frame_id = f.odom.clone();
        odom.child_frame_id = f.base.clone();
        odom.pose.pose.position.x = pose.x;
        odom.pose.pose.position.y = pose.y;
        odom.pose.pose.orientation = yaw_quaternion(pose.yaw);
        odom.twist.twist.linear.x = obs[s + 2];
        odom.twist.twist.angular.z = obs[s + 3];
        odom_pub.publish(&odom).map_err(|e| fail(&t.odom, e))?;
        let mut tf = TransformStamped::default();
        tf.header.stamp = stamp;
        tf.header.frame_id = f.odom.clone();
        tf.child_frame_id = f.base.clone();
        tf.transform.translation.x = pose.x;
        tf.transform.translation.y = pose.y;
        tf.transform.rotation = yaw_quaternion(pose.yaw);
        tf_pub
            .publish(&TFMessage {
                transforms: vec![tf],
            })
            .map_err(|e| fail(&t.tf, e))?;
        let inc = lidar.fov / lidar.rays as f64;
        let mut scan = LaserScan::default();
        scan.header.stamp = stamp;
        scan.header.frame_id = f.scan.clone();
        scan.angle_min = lidar.ray_angle(0) as f32;
        scan.angle_max = lidar.ray_angle(lidar.rays - 1) as f32;
        scan.angle_increment = inc as f32;
        scan.scan_time = dt as f32;
        scan.range_min = lidar.range_min as f32;
        scan.range_max = lidar.range_max as f32;
        scan.ranges = env.readings().iter().map(|&r| r as f32).collect();
        scan_pub.publish(&scan).map_err(|e| fail(&t.scan, e))?;
        st.time = time;
        st.pose = pose;
        *status.lock().unwrap_or_else(|p| p.into_inner()) = st.clone();

        if stop.load(Ordering::Relaxed) || opts.max_steps.is_some_and(|m| st.steps >= m) {
            break;
        }
        // Take commands and goals until the next step is due.
        let due = t0 + tick.mul_f64((st.steps + 1) as f64);
        loop {
            let wait = due.saturating_duration_since(Instant::now());
            let a: Arrival<Input> = match rx.recv_timeout(wait) {
                Ok(a) => a,
                Err(RecvTimeoutError::Timeout) => break,
                Err(RecvTimeoutError::Disconnected) => return Ok(st),
            };
            match take(&a, f) {
                Ok(Taken::Cmd(v, w)) => {
                    let (cv, cw) = (v.clamp(0.0, 1.0), w.clamp(-1.0, 1.0));
                    if (cv, cw) != (v, w) && !clipped_logged {
                        log(&format!(
                            "sim: cmd_vel ({v:.3} m/s, {w:.3} rad/s) clipped to the robot's \
                             limits (0..1 m/s, ±1 rad/s); said once"
                        ));
                        clipped_logged = true;
                    }
                    cmd = ([cv, cw], time);
                    st.commands += 1;
                    st.first_command_at.get_or_insert(st.steps);
                }
                Ok(Taken::Goal(x, y)) => {
                    st.goal = [x, y];
                    st.reached = false;
                    log(&format!("sim: new goal ({x:.3}, {y:.3})"));
                }
                Err(why) => {
                    st.refused += 1;
                    // A bad command stops the robot, as a watchdog would.
                    if a.tag == Input::Cmd {
                        cmd = ([0.0; 2], time);
                    }
                    log(&format!("sim: refused message: {why}"));
                }
            }
        }
        // Step with the latest command (zero when stale or after a collision).
        let [v, w] = if time - cmd.1 <= opts.cmd_timeout_s {
            cmd.0
        } else {
            [0.0; 2]
        };
        if st.collided {
            // Frozen: time goes on, the robot does not move.
        } else {
            let out = env.step([2.0 * v - 1.0, w]);
            if out.collided {
                st.collided = true;
                let p = env.pose();
                log(&format!(
                    "sim: collision at ({:.3}, {:.3}) after {} steps; the robot is frozen",
                    p.x,
                    p.y,
                    st.steps + 1
                ));
            }
        }
        st.steps += 1;
        let p = env.pose();
        if !st.reached && (p.x - st.goal[0]).hypot(p.y - st.goal[1]) < spec.robot.goal_tolerance {
            st.reached = true;
            log(&format!(
                "sim: goal ({:.3}, {:.3}) reached after {} steps ({:.1} s simulated)",
                st.goal[0],
                st.goal[1],
                st.steps,
                st.steps as f64 * dt
            ));
        }
    }
    log(&format!(
        "sim: stopped after {} steps at ({:.3}, {:.3}); {} cmd_vel taken, {} refused",
        st.steps, st.pose.x, st.pose.y, st.commands, st.refused
    ));
    Ok(st)
}

enum Taken {
    Cmd(f64, f64),
    Goal(f64, f64),
}

fn take(a: &Arrival<Input>, f: &SimFrames) -> Result<Taken, String> {
    match a.tag {
        Input::Cmd => {
            let m: Twist = decode(&a.bytes)?;
            let all = [
                m.linear.x,
                m.linear.y,
                m.linear.z,
                m.angular.x,
                m.angular.y,
                m.angular.z,
            ];
            if all.iter().all(|v| v.is_finite()) {
                Ok(Taken::Cmd(m.linear.x, m.angular.z))
            } else {
                Err("cmd_vel: Twist is not finite".into())
            }
        }
        Input::Goal => {
            let m: PoseStamped = decode(&a.bytes)?;
            let frame = &m.header.frame_id;
            // The sim's map and odom frames coincide.
            if frame != &f.odom && frame != "map" {
                return Err(format!(
                    "goal_pose: frame_id {frame:?} is neither {:?} nor \"map\"",
                    f.odom
                ));
            }
            let (x, y) = (m.pose.position.x, m.pose.position.y);
            if x.is_finite() && y.is_finite() {
                Ok(Taken::Goal(x, y))
            } else {
                Err("goal_pose: position is not finite".into())
            }
        }
    }
}
