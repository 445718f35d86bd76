//! The drive node on bad input, over Zenoh: malformed CDR, scans with 0 or 10,000 rays,
//! NaN ranges, unknown frames, bad odometry and goals — each logged, none panics, each
//! stops the robot (zero Twist), and good input drives it again. Also stale input and
//! remapped topic names.

mod common;

use common::{Logbook, model, router, wait_until};
use hiroz::Builder;
use hiroz::node::ZNode;
use hiroz::pubsub::ZPub;
use hiroz::qos::QosProfile;
use hiroz_msgs::geometry_msgs::{PoseStamped, Twist};
use hiroz_msgs::nav_msgs::Odometry;
use hiroz_msgs::sensor_msgs::LaserScan;
use ros::control::DriveSettings;
use ros::drive::{DriveOptions, DriveTopics};
use std::f32::consts::{FRAC_PI_2, PI};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

fn scan(frame: &str, n: usize, range: f32) -> LaserScan {
    let inc = PI / n as f32;
    let mut m = LaserScan::default();
    m.header.frame_id = frame.into();
    m.angle_min = -FRAC_PI_2 + 0.5 * inc;
    m.angle_max = FRAC_PI_2 - 0.5 * inc;
    m.angle_increment = inc;
    m.range_min = 0.1;
    m.range_max = 10.0;
    m.ranges = vec![range; n];
    m
}

fn odom(x: f64, y: f64) -> Odometry {
    let mut m = Odometry::default();
    m.header.frame_id = "odom".into();
    m.child_frame_id = "base_link".into();
    m.pose.pose.position.x = x;
    m.pose.pose.position.y = y;
    m.pose.pose.orientation.w = 1.0;
    m
}

fn goal(frame: &str, x: f64, y: f64) -> PoseStamped {
    let mut m = PoseStamped::default();
    m.header.frame_id = frame.into();
    m.pose.position.x = x;
    m.pose.position.y = y;
    m.pose.orientation.w = 1.0;
    m
}

/// A node of the test's own: publishes what the drive node reads, hears its commands.
struct Probe {
    scan: ZPub<LaserScan, <LaserScan as hiroz::msg::ZMessage>::Serdes>,
    odom: ZPub<Odometry, <Odometry as hiroz::msg::ZMessage>::Serdes>,
    goal: ZPub<PoseStamped, <PoseStamped as hiroz::msg::ZMessage>::Serdes>,
    cmd: hiroz::pubsub::ZSub<Twist, zenoh::sample::Sample, <Twist as hiroz::msg::ZMessage>::Serdes>,
    _node: ZNode,
    _ctx: hiroz::context::ZContext,
}

impl Probe {
    fn new(conn: &ros::link::Connection, prefix: &str) -> Probe {
        let (ctx, node) =
            ros::link::open_node(conn, &format!("probe{}", prefix.replace('/', "_"))).unwrap();
        let t = |n: &str| format!("{prefix}/{n}");
        Probe {
            scan: node.create_pub::<LaserScan>(&t("scan")).build().unwrap(),
            odom: node.create_pub::<Odometry>(&t("odom")).build().unwrap(),
            goal: node
                .create_pub::<PoseStamped>(&t("goal_pose"))
                .with_qos(ros::link::latched())
                .build()
                .unwrap(),
            cmd: node
                .create_sub::<Twist>(&t("cmd_vel"))
                .with_qos(QosProfile::default())
                .build()
                .unwrap(),
            _node: node,
            _ctx: ctx,
        }
    }

    /// The last command heard within `ms` (the drive node answers each scan at once and
    /// repeats at least every 100 ms).
    fn last_cmd(&self, ms: u64) -> Option<(f64, f64)> {
        let end = std::time::Instant::now() + Duration::from_millis(ms);
        let mut last = None;
        loop {
            let left = end.saturating_duration_since(std::time::Instant::now());
            if left.is_zero() {
                return last;
            }
            if let Ok(t) = self.cmd.recv_timeout(left) {
                last = Some((t.linear.x, t.angular.z));
            }
        }
    }

    fn moving(&self) -> bool {
        matches!(self.last_cmd(300), Some((v, w)) if v != 0.0 || w != 0.0)
    }

    fn stopped(&self) -> bool {
        self.last_cmd(300) == Some((0.0, 0.0))
    }
}

fn start_drive(
    conn: &ros::link::Connection,
    prefix: &str,
    stale_s: f64,
    book: &Logbook,
) -> (
    Arc<AtomicBool>,
    std::thread::JoinHandle<Result<ros::drive::DriveStats, ros::link::RosError>>,
) {
    let t = |n: &str| format!("{prefix}/{n}");
    let opts = DriveOptions {
        connection: conn.clone(),
        topics: DriveTopics {
            scan: t("scan"),
            odom: t("odom"),
            goal: t("goal_pose"),
            cmd_vel: t("cmd_vel"),
            goal_reached: t("goal_reached"),
        },
        settings: DriveSettings {
            stale_s,
            ..DriveSettings::default()
        },
        node_name: format!("drive{}", prefix.replace('/', "_")),
        ..DriveOptions::default()
    };
    let stop = Arc::new(AtomicBool::new(false));
    let (log, s) = (book.log(), stop.clone());
    let h = std::thread::spawn(move || ros::drive::run(model(), &opts, &log, &s));
    (stop, h)
}

/// Wait until the drive node's subscriptions are matched by the probe's publishers.
fn connected(p: &Probe) {
    let g = p._node.graph().clone();
    assert!(
        wait_until(Duration::from_secs(20), || {
            [p.scan.entity(), p.odom.entity()]
                .iter()
                .all(|e| g.count(hiroz::entity::EndpointKind::Subscription, &e.topic) >= 1)
        }),
        "the drive node's subscriptions appear in the graph"
    );
}

#[test]
fn bad_input_is_logged_and_stops_the_robot() {
    let (_router, conn) = router();
    let book = Logbook::default();
    // Stale limit far off: this test is about message content.
    let (stop, drive) = start_drive(&conn, "/bad", 60.0, &book);
    let p = Probe::new(&conn, "/bad");
    connected(&p);

    let good = |p: &Probe| p.scan.publish(&scan("base_scan", 180, 3.0)).unwrap();
    p.goal.publish(&goal("odom", 3.0, 1.0)).unwrap();
    p.odom.publish(&odom(0.0, 0.0)).unwrap();
    good(&p);
    assert!(p.moving(), "good input drives");

    let mut refused = 0;
    let mut check = |p: &Probe, what: &str, log_parts: &[&str]| {
        refused += 1;
        assert!(p.stopped(), "{what}: zero Twist");
        assert!(
            wait_until(Duration::from_secs(2), || book.has(log_parts)),
            "{what}: logged {log_parts:?}; log: {:#?}",
            book.lines()
        );
        good(p);
        assert!(p.moving(), "{what}: good input drives again");
    };

    // Malformed CDR: junk, a truncated scan, an absurd sequence length, a bad header.
    p.scan.publish_serialized(vec![0xde, 0xad]).unwrap();
    check(
        &p,
        "2-byte CDR",
        &["refused scan message", "malformed CDR (2 bytes)"],
    );
    let whole = <LaserScan as hiroz::msg::ZMessage>::serialize(&scan("base_scan", 180, 3.0));
    p.scan
        .publish_serialized(whole[..whole.len() / 2].to_vec())
        .unwrap();
    check(
        &p,
        "truncated CDR",
        &["refused scan message", "malformed CDR"],
    );
    let mut huge = whole.clone();
    // The frame_id length (offset 4 + stamp 8) set to 2^31: no allocation abort.
    huge[12..16].copy_from_slice(&0x8000_0000u32.to_le_bytes());
    p.scan.publish_serialized(huge).unwrap();
    check(
        &p,
        "absurd length",
        &["refused scan message", "malformed CDR"],
    );
    let mut header = whole.clone();
    header[0] = 0x42;
    p.scan.publish_serialized(header).unwrap();
    check(
        &p,
        "bad encapsulation",
        &["refused scan message", "malformed CDR"],
    );

    p.scan.publish(&scan("base_scan", 0, 3.0)).unwrap();
    check(&p, "0 rays", &["refused scan message", "no rays"]);

    // 10,000 rays over the front 180° are a valid scan: they drive.
    p.scan.publish(&scan("base_scan", 10_000, 3.0)).unwrap();
    assert!(p.moving(), "a valid 10,000-ray scan drives");
    // 10,000 ranges with the angles of 180 rays: refused.
    let mut lying = scan("base_scan", 180, 3.0);
    lying.ranges = vec![3.0; 10_000];
    p.scan.publish(&lying).unwrap();
    check(
        &p,
        "10,000 rays, 180-ray geometry",
        &[
            "refused scan message",
            "10000 rays",
            "more than a full turn",
        ],
    );

    let mut nan = scan("base_scan", 180, 3.0);
    nan.ranges[42] = f32::NAN;
    p.scan.publish(&nan).unwrap();
    check(
        &p,
        "NaN range",
        &["refused scan message", "range 42 of 180 is NaN"],
    );

    p.scan.publish(&scan("laser_frame", 180, 3.0)).unwrap();
    check(
        &p,
        "unknown scan frame",
        &["refused scan message", "\"laser_frame\"", "\"base_scan\""],
    );

    // Odometry: malformed, NaN, unknown frame.
    p.odom.publish_serialized(vec![0, 1, 0, 0, 7]).unwrap();
    refused += 1;
    assert!(p.stopped(), "malformed odom: zero Twist");
    assert!(book.has(&["refused odom message", "malformed CDR (5 bytes)"]));
    p.odom.publish(&odom(0.0, 0.0)).unwrap();
    good(&p);
    assert!(p.moving());
    p.odom.publish(&odom(f64::NAN, 0.0)).unwrap();
    refused += 1;
    assert!(p.stopped(), "NaN odom: zero Twist");
    assert!(book.has(&["refused odom message", "position is not finite"]));
    let mut o = odom(0.0, 0.0);
    o.header.frame_id = "world".into();
    p.odom.publish(&o).unwrap();
    refused += 1;
    assert!(p.stopped(), "odom in an unknown frame: zero Twist");
    assert!(book.has(&["refused odom message", "\"world\""]));
    p.odom.publish(&odom(0.0, 0.0)).unwrap();
    good(&p);
    assert!(p.moving());

    // Goals: NaN, unknown frame — the goal is dropped, the robot stops.
    p.goal.publish(&goal("odom", f64::NAN, 1.0)).unwrap();
    refused += 1;
    good(&p);
    assert!(p.stopped(), "NaN goal: zero Twist");
    assert!(book.has(&["refused goal_pose message", "not finite"]));
    assert!(book.has(&["zero Twist: no goal"]));
    p.goal.publish(&goal("map", 3.0, 1.0)).unwrap();
    refused += 1;
    good(&p);
    assert!(p.stopped(), "goal in an unknown frame: zero Twist");
    assert!(book.has(&["refused goal_pose message", "\"map\""]));
    p.goal.publish(&goal("odom", 3.0, 1.0)).unwrap();
    good(&p);
    assert!(p.moving());

    // Reaching the goal: zero Twist and the goal cleared.
    p.odom.publish(&odom(2.9, 1.0)).unwrap();
    good(&p);
    assert!(p.stopped(), "at the goal: zero Twist");
    assert!(book.has(&["zero Twist: goal (3.000, 1.000) reached"]));

    stop.store(true, Ordering::SeqCst);
    let stats = drive.join().expect("the drive node did not panic").unwrap();
    assert_eq!(stats.refused, refused, "{stats:?}");
    assert_eq!(stats.reached, 1);
}

#[test]
fn stale_input_stops_the_robot_on_remapped_topics() {
    let (_router, conn) = router();
    let book = Logbook::default();
    let (stop, drive) = start_drive(&conn, "/robot2", 0.3, &book);
    let p = Probe::new(&conn, "/robot2");
    connected(&p);
    p.goal.publish(&goal("odom", 3.0, 1.0)).unwrap();
    p.odom.publish(&odom(0.0, 0.0)).unwrap();
    p.scan.publish(&scan("base_scan", 180, 3.0)).unwrap();
    assert!(p.moving(), "fresh input drives");
    // Nothing more for 0.6 s: past the 0.3 s limit the node sends zero at the control rate.
    std::thread::sleep(Duration::from_millis(600));
    assert!(p.stopped(), "stale: zero Twist");
    assert!(
        book.has(&["zero Twist: scan is stale"]),
        "{:#?}",
        book.lines()
    );
    stop.store(true, Ordering::SeqCst);
    drive.join().unwrap().unwrap();
}
