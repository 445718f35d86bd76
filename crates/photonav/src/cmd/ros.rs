//! `photonav ros drive | sim | router`: ROS 2 nodes over Zenoh (rmw_zenoh's wire format),
//! from the `ros` crate. Built only with the cargo feature `ros`; without it the command
//! says how to get it.

#[cfg(not(feature = "ros"))]
mod off {
    use anyhow::{Result, bail};

    /// Arguments of `photonav ros` in a build without the `ros` feature.
    #[derive(clap::Args)]
    pub struct RosArgs {
        #[arg(trailing_var_arg = true, allow_hyphen_values = true, hide = true)]
        rest: Vec<String>,
    }

    /// Says that this build has no ROS support.
    pub fn run(_: &RosArgs) -> Result<()> {
        bail!(
            "this photonav was built without ROS 2 support; build it with \
             `cargo build --release --features ros` (or `cargo run --release --features ros -- ros ...`)"
        )
    }
}
#[cfg(not(feature = "ros"))]
pub use off::{RosArgs, run};

#[cfg(feature = "ros")]
mod on {
    use anyhow::{Context, Result};
    use navsim::{Env, Pose, Scenario, geometry::Vec2};
    use ros::control::DriveSettings;
    use ros::drive::{DriveOptions, DriveTopics};
    use ros::link::{Connection, DEFAULT_ROUTER, stderr_log};
    use ros::sim::{SimOptions, SimStatus, SimTopics};
    use std::path::PathBuf;
    use std::sync::Arc;
    use std::sync::atomic::{AtomicBool, Ordering};

    /// Arguments of `photonav ros`.
    #[derive(clap::Args)]
    pub struct RosArgs {
        #[command(subcommand)]
        command: RosCommand,
    }

    #[derive(clap::Subcommand)]
    enum RosCommand {
        /// Drive a ROS 2 robot with the spiking Actor: /scan, /odom, /goal_pose → /cmd_vel.
        Drive(DriveArgs),
        /// photonav's world as a ROS 2 robot: /cmd_vel, /goal_pose → /scan, /odom, /tf, /clock.
        Sim(SimArgs),
        /// A Zenoh router in this process (instead of rmw_zenohd).
        Router(RouterArgs),
    }

    #[derive(clap::Args)]
    struct Link {
        /// Zenoh endpoint of the router.
        #[arg(long, default_value = DEFAULT_ROUTER)]
        router: String,
        /// ROS domain id.
        #[arg(long, default_value_t = 0)]
        domain: usize,
    }

    impl Link {
        fn connection(&self) -> Connection {
            Connection {
                router: self.router.clone(),
                domain: self.domain,
            }
        }
    }

    /// The topics both nodes use.
    #[derive(clap::Args)]
    struct Topics {
        /// LaserScan topic.
        #[arg(long, default_value = "/scan")]
        scan_topic: String,
        /// Odometry topic.
        #[arg(long, default_value = "/odom")]
        odom_topic: String,
        /// Goal (PoseStamped) topic.
        #[arg(long, default_value = "/goal_pose")]
        goal_topic: String,
        /// Twist topic.
        #[arg(long, default_value = "/cmd_vel")]
        cmd_vel_topic: String,
    }

    #[derive(clap::Args)]
    struct DriveArgs {
        /// Actor model file.
        #[arg(long, default_value = "models/spiking-td3-default.safetensors")]
        model: PathBuf,
        #[command(flatten)]
        link: Link,
        /// Linear speed (m/s) for the Actor's full forward action (1 m/s in navsim).
        #[arg(long, default_value_t = 1.0)]
        max_linear: f64,
        /// Angular speed (rad/s) for the Actor's full turn (1 rad/s in navsim).
        #[arg(long, default_value_t = 1.0)]
        max_angular: f64,
        /// A scan or odometry older than this (ms) stops the robot.
        #[arg(long, default_value_t = 500.0)]
        stale_ms: f64,
        /// Goal distance (m) counted as reached.
        #[arg(long, default_value_t = 0.3)]
        goal_tolerance: f64,
        /// Control rate (Hz): one command per scan, and at least this many per second.
        #[arg(long, default_value_t = 10.0)]
        rate_hz: f64,
        /// frame_id scans must carry (the LiDAR at the robot centre, facing ahead).
        #[arg(long, default_value = "base_scan")]
        scan_frame: String,
        /// frame_id odometry and goals must carry.
        #[arg(long, default_value = "odom")]
        odom_frame: String,
        #[command(flatten)]
        topics: Topics,
        /// Goal-reached (PoseStamped) topic.
        #[arg(long, default_value = "/goal_reached")]
        goal_reached_topic: String,
        /// ROS node name.
        #[arg(long, default_value = "photonav_drive")]
        node_name: String,
    }

    #[derive(clap::Args)]
    struct SimArgs {
        /// Scenario file (TOML). Its [task] gives start and goal unless --start/--goal do.
        #[arg(long)]
        scenario: PathBuf,
        #[command(flatten)]
        link: Link,
        /// Simulated seconds per wall-clock second.
        #[arg(long, default_value_t = 1.0)]
        rate: f64,
        /// Start pose `x,y,yaw` (with --goal).
        #[arg(long, allow_hyphen_values = true, requires = "goal")]
        start: Option<String>,
        /// Goal `x,y` (with --start).
        #[arg(long, allow_hyphen_values = true, requires = "start")]
        goal: Option<String>,
        /// Seed for random boxes and noise; without [task] or --start, also a random episode.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Do not publish the episode's goal on the goal topic at start.
        #[arg(long)]
        no_announce_goal: bool,
        /// A cmd_vel older than this (simulated ms) counts as zero.
        #[arg(long, default_value_t = 500.0)]
        cmd_timeout_ms: f64,
        /// Stop after this many steps.
        #[arg(long)]
        steps: Option<u64>,
        #[command(flatten)]
        topics: Topics,
        /// Transform topic.
        #[arg(long, default_value = "/tf")]
        tf_topic: String,
        /// Simulated clock topic.
        #[arg(long, default_value = "/clock")]
        clock_topic: String,
        /// ROS node name.
        #[arg(long, default_value = "photonav_sim")]
        node_name: String,
    }

    #[derive(clap::Args)]
    struct RouterArgs {
        /// Zenoh endpoint to listen on.
        #[arg(long, default_value = DEFAULT_ROUTER)]
        listen: String,
    }

    /// A flag that Ctrl-C sets.
    fn stop_on_ctrl_c() -> Arc<AtomicBool> {
        let stop = Arc::new(AtomicBool::new(false));
        let s = stop.clone();
        let _ = ctrlc::set_handler(move || s.store(true, Ordering::SeqCst));
        stop
    }

    /// Runs `photonav ros`.
    pub fn run(args: &RosArgs) -> Result<()> {
        match &args.command {
            RosCommand::Drive(a) => drive(a),
            RosCommand::Sim(a) => sim(a),
            RosCommand::Router(a) => router(a),
        }
    }

    fn drive(a: &DriveArgs) -> Result<()> {
        let actor = snn::SpikingActor::load(&a.model)
            .with_context(|| format!("loading the Actor from {}", a.model.display()))?;
        let opts = DriveOptions {
            connection: a.link.connection(),
            topics: DriveTopics {
                scan: a.topics.scan_topic.clone(),
                odom: a.topics.odom_topic.clone(),
                goal: a.topics.goal_topic.clone(),
                cmd_vel: a.topics.cmd_vel_topic.clone(),
                goal_reached: a.goal_reached_topic.clone(),
            },
            settings: DriveSettings {
                max_linear: a.max_linear,
                max_angular: a.max_angular,
                stale_s: a.stale_ms / 1e3,
                goal_tolerance: a.goal_tolerance,
                scan_frame: a.scan_frame.clone(),
                odom_frame: a.odom_frame.clone(),
            },
            rate_hz: a.rate_hz,
            node_name: a.node_name.clone(),
        };
        ros::drive::run(actor, &opts, &stderr_log(), &stop_on_ctrl_c())?;
        Ok(())
    }

    fn sim(a: &SimArgs) -> Result<()> {
        let scenario = Scenario::from_file(&a.scenario)?;
        let has_task = scenario.spec.task.is_some();
        let mut env = Env::new(scenario, a.seed);
        match (&a.start, &a.goal) {
            (Some(s), Some(g)) => {
                let [x, y, yaw] = crate::cmd::parse_numbers::<3>("start", s)?;
                let [gx, gy] = crate::cmd::parse_numbers::<2>("goal", g)?;
                env.reset_to(Pose::new(x, y, yaw), Vec2::new(gx, gy), true)?;
            }
            _ if has_task => {
                env.reset_task()?;
            }
            _ => {
                env.reset()?;
            }
        }
        let opts = SimOptions {
            connection: a.link.connection(),
            topics: SimTopics {
                scan: a.topics.scan_topic.clone(),
                odom: a.topics.odom_topic.clone(),
                tf: a.tf_topic.clone(),
                clock: a.clock_topic.clone(),
                cmd_vel: a.topics.cmd_vel_topic.clone(),
                goal: a.topics.goal_topic.clone(),
                ..SimTopics::default()
            },
            rate: a.rate,
            announce_goal: !a.no_announce_goal,
            cmd_timeout_s: a.cmd_timeout_ms / 1e3,
            max_steps: a.steps,
            node_name: a.node_name.clone(),
            ..SimOptions::default()
        };
        let status = std::sync::Mutex::new(SimStatus::default());
        ros::sim::run(env, &opts, &stderr_log(), &stop_on_ctrl_c(), &status)?;
        Ok(())
    }

    fn router(a: &RouterArgs) -> Result<()> {
        let r = ros::router::Router::start(&a.listen)?;
        eprintln!(
            "router: listening on {} (Zenoh id {}); Ctrl-C stops it",
            r.listen,
            r.zid()
        );
        let stop = stop_on_ctrl_c();
        while !stop.load(Ordering::SeqCst) {
            std::thread::sleep(std::time::Duration::from_millis(100));
        }
        eprintln!("router: stopped");
        Ok(())
    }
}
#[cfg(feature = "ros")]
pub use on::{RosArgs, run};
