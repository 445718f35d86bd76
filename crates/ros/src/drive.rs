//! `photonav ros drive`: the spiking Actor as a ROS 2 node.
//!
//! Subscribes to `/scan` (`sensor_msgs/msg/LaserScan`), `/odom` (`nav_msgs/msg/Odometry`) and
//! `/goal_pose` (`geometry_msgs/msg/PoseStamped`, transient-local so a goal published before
//! the node started still arrives), and publishes `/cmd_vel` (`geometry_msgs/msg/Twist`)
//! and, on arrival, `/goal_reached` (`geometry_msgs/msg/PoseStamped`: the goal reached,
//! stamped with the wall clock). Every name can be remapped.
//!
//! Timing: each scan triggers one control step at once (so the scan → `cmd_vel` latency is
//! the network's plus the Actor's); when no scan has come for a control period
//! (`1 / rate_hz`), the node steps anyway, so a robot base hears from it at least at the
//! control rate — a zero Twist once the scan is stale. Decisions and safety rules are
//! [`crate::control`]'s; this module only moves bytes and logs. Every refused message is
//! logged (the same complaint at most once a second), and so is every change of the reason
//! the robot is held. On shutdown the node sends one last zero Twist.

use crate::control::{Command, Controller, DriveSettings, GoalView, Hold, OdomView};
use crate::link::{Arrival, Connection, Log, RosError, decode, latched, open_node, subscribe_raw};
use crate::scan::ScanView;
use hiroz::Builder;
use hiroz::qos::QosProfile;
use hiroz_msgs::geometry_msgs::{PoseStamped, Twist, Vector3};
use hiroz_msgs::nav_msgs::Odometry;
use hiroz_msgs::sensor_msgs::LaserScan;
use snn::SpikingActor;
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::{Duration, Instant};

/// Topic names of the drive node.
#[derive(Clone, Debug, PartialEq)]
pub struct DriveTopics {
    /// LaserScan input.
    pub scan: String,
    /// Odometry input.
    pub odom: String,
    /// Goal input.
    pub goal: String,
    /// Twist output.
    pub cmd_vel: String,
    /// Goal-reached output.
    pub goal_reached: String,
}

impl Default for DriveTopics {
    fn default() -> Self {
        DriveTopics {
            scan: "/scan".into(),
            odom: "/odom".into(),
            goal: "/goal_pose".into(),
            cmd_vel: "/cmd_vel".into(),
            goal_reached: "/goal_reached".into(),
        }
    }
}

/// Everything `photonav ros drive` needs besides the Actor.
#[derive(Clone, Debug, PartialEq)]
pub struct DriveOptions {
    /// Router and domain.
    pub connection: Connection,
    /// Topic names.
    pub topics: DriveTopics,
    /// Limits, stale time, goal tolerance, frames.
    pub settings: DriveSettings,
    /// Control rate (Hz): the least rate of `cmd_vel` while the node runs.
    pub rate_hz: f64,
    /// ROS node name.
    pub node_name: String,
}

impl Default for DriveOptions {
    fn default() -> Self {
        DriveOptions {
            connection: Connection::default(),
            topics: DriveTopics::default(),
            settings: DriveSettings::default(),
            rate_hz: 10.0,
            node_name: "photonav_drive".into(),
        }
    }
}

/// What a drive node did, returned when it stops.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DriveStats {
    /// Twists published (held ones included).
    pub commands: u64,
    /// Of those, zero Twists for a reason (held).
    pub held: u64,
    /// Goals reached.
    pub reached: u64,
    /// Messages refused (malformed CDR, invalid content, unknown frame).
    pub refused: u64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Input {
    Scan,
    Odom,
    Goal,
}

impl Input {
    fn name(self) -> &'static str {
        match self {
            Input::Scan => "scan",
            Input::Odom => "odom",
            Input::Goal => "goal_pose",
        }
    }
}

/// Says the same complaint at most once a second per input.
struct Throttle {
    last: HashMap<Input, (String, Instant)>,
}

impl Throttle {
    fn should_log(&mut self, k: Input, msg: &str) -> bool {
        let now = Instant::now();
        match self.last.get(&k) {
            Some((m, t)) if m == msg && now.duration_since(*t) < Duration::from_secs(1) => false,
            _ => {
                self.last.insert(k, (msg.to_string(), now));
                true
            }
        }
    }
}

/// Checks the options: positive finite limits and rate.
pub fn check_options(o: &DriveOptions) -> Result<(), RosError> {
    let s = &o.settings;
    for (name, v) in [
        ("--max-linear", s.max_linear),
        ("--max-angular", s.max_angular),
        ("--stale-ms", s.stale_s),
        ("--goal-tolerance", s.goal_tolerance),
        ("--rate-hz", o.rate_hz),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(RosError::Setting(format!(
                "{name} must be a positive finite number, got {v}"
            )));
        }
    }
    Ok(())
}

/// Runs the drive node until `stop` is set; returns what it did.
pub fn run(
    actor: SpikingActor,
    opts: &DriveOptions,
    log: &Log,
    stop: &AtomicBool,
) -> Result<DriveStats, RosError> {
    check_options(opts)?;
    let (_ctx, node) = open_node(&opts.connection, &opts.node_name)?;
    let t = &opts.topics;
    let (tx, rx) = mpsc::channel();
    let qos = QosProfile::default();
    let _scan = subscribe_raw::<LaserScan, _>(&node, &t.scan, qos, Input::Scan, tx.clone())?;
    let _odom = subscribe_raw::<Odometry, _>(&node, &t.odom, qos, Input::Odom, tx.clone())?;
    let _goal = subscribe_raw::<PoseStamped, _>(&node, &t.goal, latched(), Input::Goal, tx)?;
    let cmd_pub = node
        .create_pub::<Twist>(&t.cmd_vel)
        .build()
        .map_err(|e| RosError::zenoh(format!("advertising {}", t.cmd_vel), e))?;
    let reached_pub = node
        .create_pub::<PoseStamped>(&t.goal_reached)
        .build()
        .map_err(|e| RosError::zenoh(format!("advertising {}", t.goal_reached), e))?;
    log(&format!(
        "drive: node {} on domain {} via {}: {} + {} + {} -> {} (max {} m/s, {} rad/s)",
        opts.node_name,
        opts.connection.domain,
        opts.connection.router,
        t.scan,
        t.odom,
        t.goal,
        t.cmd_vel,
        opts.settings.max_linear,
        opts.settings.max_angular
    ));

    let mut ctl = Controller::new(actor, opts.settings.clone());
    let mut stats = DriveStats::default();
    let mut throttle = Throttle {
        last: HashMap::new(),
    };
    let mut last_hold: Option<String> = Some(String::new());
    let t0 = Instant::now();
    let secs = |i: Instant| i.saturating_duration_since(t0).as_secs_f64();
    let period = Duration::from_secs_f64(1.0 / opts.rate_hz);
    let mut last_step = t0;
    let publish = |cmd: &Command| -> Result<(), RosError> {
        let twist = Twist {
            linear: Vector3 {
                x: cmd.linear,
                y: 0.0,
                z: 0.0,
            },
            angular: Vector3 {
                x: 0.0,
                y: 0.0,
                z: cmd.angular,
            },
        };
        cmd_pub
            .publish(&twist)
            .map_err(|e| RosError::zenoh(format!("publishing on {}", t.cmd_vel), e))
    };

    while !stop.load(Ordering::Relaxed) {
        let wait = (last_step + period)
            .saturating_duration_since(Instant::now())
            .min(Duration::from_millis(50));
        let step_now = match rx.recv_timeout(wait) {
            Ok(a) => {
                let is_scan = a.tag == Input::Scan;
                match take(&mut ctl, &a, secs(a.at), log) {
                    Ok(None) => {}
                    Ok(Some(note)) => {
                        if throttle.should_log(a.tag, &note) {
                            log(&format!("drive: {note}"));
                        }
                    }
                    Err(why) => {
                        stats.refused += 1;
                        if throttle.should_log(a.tag, &why) {
                            log(&format!("drive: refused {} message: {why}", a.tag.name()));
                        }
                    }
                }
                // A busy odometry topic must not starve the control-rate step.
                is_scan || Instant::now() >= last_step + period
            }
            Err(RecvTimeoutError::Timeout) => Instant::now() >= last_step + period,
            Err(RecvTimeoutError::Disconnected) => break,
        };
        if !step_now {
            continue;
        }
        let now = Instant::now();
        let cmd = ctl.step(secs(now));
        last_step = now;
        publish(&cmd)?;
        stats.commands += 1;
        let hold = cmd.hold.as_ref().map(hold_kind);
        if cmd.hold.is_some() {
            stats.held += 1;
        }
        if let Some(Hold::Reached(g)) = cmd.hold {
            stats.reached += 1;
            let msg = goal_msg(g, &opts.settings.odom_frame);
            reached_pub
                .publish(&msg)
                .map_err(|e| RosError::zenoh(format!("publishing on {}", t.goal_reached), e))?;
        }
        if hold != last_hold {
            match &cmd.hold {
                Some(h) => log(&format!("drive: zero Twist: {h}")),
                None => log("drive: driving"),
            }
            last_hold = hold;
        }
    }
    publish(&Command {
        linear: 0.0,
        angular: 0.0,
        hold: None,
    })?;
    log(&format!(
        "drive: stopped after {} commands ({} held, {} goals reached, {} messages refused)",
        stats.commands, stats.held, stats.reached, stats.refused
    ));
    Ok(stats)
}

/// The kind of hold, without the ages that change every step (for "log on change").
fn hold_kind(h: &Hold) -> String {
    match h {
        Hold::StaleScan(_) => "stale scan".into(),
        Hold::StaleOdom(_) => "stale odom".into(),
        other => other.to_string(),
    }
}

/// A `PoseStamped` at `g` in `frame`, stamped with the wall clock.
fn goal_msg(g: [f64; 2], frame: &str) -> PoseStamped {
    let mut m = PoseStamped::default();
    m.header.frame_id = frame.into();
    m.header.stamp = crate::link::ros_time(crate::link::wall_secs());
    m.pose.position.x = g[0];
    m.pose.position.y = g[1];
    m.pose.orientation.w = 1.0;
    m
}

/// Decodes one arrival and hands it to the controller (`Ok(Some(note))`: accepted with a
/// note worth logging). A message that does not decode clears its input like an invalid one.
fn take(
    ctl: &mut Controller,
    a: &Arrival<Input>,
    at: f64,
    log: &Log,
) -> Result<Option<String>, String> {
    let r = take_decoded(ctl, a, at, log);
    if r.is_err() {
        match a.tag {
            Input::Scan => ctl.clear_scan(),
            Input::Odom => ctl.clear_odom(),
            Input::Goal => ctl.clear_goal(),
        }
    }
    r
}

fn take_decoded(
    ctl: &mut Controller,
    a: &Arrival<Input>,
    at: f64,
    log: &Log,
) -> Result<Option<String>, String> {
    match a.tag {
        Input::Scan => {
            let m: LaserScan = decode(&a.bytes)?;
            let view = ScanView {
                frame_id: &m.header.frame_id,
                angle_min: m.angle_min,
                angle_max: m.angle_max,
                angle_increment: m.angle_increment,
                range_min: m.range_min,
                range_max: m.range_max,
                ranges: &m.ranges,
            };
            let uncovered = ctl.on_scan(&view, at).map_err(|e| e.to_string())?;
            // A narrow or partly invalid scan is accepted, but never silently.
            Ok((uncovered > 0).then(|| {
                format!("scan accepted, but {uncovered} of 20 sectors had no valid ray and read range_max")
            }))
        }
        Input::Odom => {
            let m: Odometry = decode(&a.bytes)?;
            let p = &m.pose.pose;
            ctl.on_odom(
                &OdomView {
                    frame_id: &m.header.frame_id,
                    position: [p.position.x, p.position.y],
                    orientation: [
                        p.orientation.x,
                        p.orientation.y,
                        p.orientation.z,
                        p.orientation.w,
                    ],
                },
                at,
            )
            .map_err(|e| e.to_string())?;
            Ok(None)
        }
        Input::Goal => {
            let m: PoseStamped = decode(&a.bytes)?;
            let position = [m.pose.position.x, m.pose.position.y];
            ctl.on_goal(&GoalView {
                frame_id: &m.header.frame_id,
                position,
            })
            .map_err(|e| e.to_string())?;
            log(&format!(
                "drive: new goal ({:.3}, {:.3}) in {}",
                position[0], position[1], m.header.frame_id
            ));
            Ok(None)
        }
    }
}
