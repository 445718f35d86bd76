//! Scan → `cmd_vel` latency of `photonav ros drive` through an in-process router on
//! loopback: a probe node publishes a LaserScan, waits for the drive node's Twist, and
//! repeats; prints the median and the 99th percentile over the scans.
//!
//!     cargo run --release -p ros --features zenoh --example latency [-- SCANS]

use hiroz::Builder;
use hiroz::entity::EndpointKind;
use hiroz_msgs::geometry_msgs::{PoseStamped, Twist};
use hiroz_msgs::nav_msgs::Odometry;
use hiroz_msgs::sensor_msgs::LaserScan;
use ros::control::DriveSettings;
use ros::drive::DriveOptions;
use ros::link::{Connection, open_node};
use std::f32::consts::{FRAC_PI_2, PI};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

fn main() -> zenoh::Result<()> {
    let scans: usize = std::env::args()
        .nth(1)
        .map(|s| s.parse())
        .transpose()?
        .unwrap_or(1000);
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let actor = snn::SpikingActor::load(&root.join("models/spiking-td3-default.safetensors"))?;
    let port = std::net::TcpListener::bind("127.0.0.1:0")?
        .local_addr()?
        .port();
    let conn = Connection {
        router: format!("tcp/127.0.0.1:{port}"),
        domain: 0,
    };
    let _router = ros::router::Router::start(&conn.router)?;

    let opts = DriveOptions {
        connection: conn.clone(),
        // The probe sends odometry once: keep it fresh for the whole run.
        settings: DriveSettings {
            stale_s: 3600.0,
            ..DriveSettings::default()
        },
        ..DriveOptions::default()
    };
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    let quiet: ros::link::Log = Arc::new(|_: &str| {});
    let drive = std::thread::spawn(move || ros::drive::run(actor, &opts, &quiet, &s));

    let (_ctx, node) = open_node(&conn, "latency_probe")?;
    let scan_pub = node.create_pub::<LaserScan>("/scan").build()?;
    let odom_pub = node.create_pub::<Odometry>("/odom").build()?;
    let goal_pub = node
        .create_pub::<PoseStamped>("/goal_pose")
        .with_qos(ros::link::latched())
        .build()?;
    let cmd = node.create_sub::<Twist>("/cmd_vel").build()?;
    let g = node.graph().clone();
    let t0 = Instant::now();
    while g.count(EndpointKind::Subscription, "/scan") == 0
        || g.count(EndpointKind::Publisher, "/cmd_vel") == 0
    {
        if t0.elapsed() > Duration::from_secs(20) {
            return Err("the drive node did not appear".into());
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let mut goal = PoseStamped::default();
    goal.header.frame_id = "odom".into();
    goal.pose.position.x = 3.0;
    goal.pose.position.y = 1.0;
    goal_pub.publish(&goal)?;
    let mut odom = Odometry::default();
    odom.header.frame_id = "odom".into();
    odom.pose.pose.orientation.w = 1.0;
    odom_pub.publish(&odom)?;
    std::thread::sleep(Duration::from_millis(300));

    let inc = PI / 180.0;
    let mut scan = LaserScan::default();
    scan.header.frame_id = "base_scan".into();
    scan.angle_min = -FRAC_PI_2 + 0.5 * inc;
    scan.angle_max = FRAC_PI_2 - 0.5 * inc;
    scan.angle_increment = inc;
    scan.range_min = 0.1;
    scan.range_max = 10.0;
    let mut lat = Vec::with_capacity(scans);
    for i in 0..scans + 50 {
        while cmd.recv_timeout(Duration::ZERO).is_ok() {} // nothing stale in the queue
        scan.ranges = (0..180).map(|k| 2.0 + ((i + k) % 7) as f32 * 0.3).collect();
        let t = Instant::now();
        scan_pub.publish(&scan)?;
        cmd.recv_timeout(Duration::from_secs(2))?;
        if i >= 50 {
            lat.push(t.elapsed().as_secs_f64() * 1e6); // after 50 warm-up scans
        }
    }
    stop.store(true, Ordering::SeqCst);
    drive.join().map_err(|_| "drive panicked")??;
    lat.sort_by(f64::total_cmp);
    let q = |p: f64| lat[((lat.len() - 1) as f64 * p).round() as usize];
    println!(
        "scan -> cmd_vel over {} scans: median {:.0} us, p99 {:.0} us, max {:.0} us",
        lat.len(),
        q(0.5),
        q(0.99),
        lat[lat.len() - 1]
    );
    Ok(())
}
