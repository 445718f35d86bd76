//! A client that is not ours talks to `ros sim`: Python's `eclipse-zenoh` with `rosbags`
//! for CDR (from PyPI, in a venv this test makes under the target dir and keeps) decodes a
//! `/scan` LaserScan, finds the `/cmd_vel` subscriber through its liveliness token, and
//! publishes Twists that move the simulated robot.

mod common;

use common::{Logbook, router, scenario, wait_until};
use navsim::Env;
use ros::sim::{SimOptions, SimStatus};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Pinned so the test means the same thing every run.
const PACKAGES: [&str; 2] = ["eclipse-zenoh==1.10.2", "rosbags==0.11.9"];

/// A venv with the packages, made once and reused.
fn venv() -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("ros-pyenv");
    let python = dir.join("bin/python");
    let marker = dir.join(format!("installed-{}", PACKAGES.join("-")));
    if marker.exists() {
        return python;
    }
    let run = |c: &mut Command, what: &str| {
        let out = c
            .output()
            .unwrap_or_else(|e| panic!("{what}: cannot run: {e}"));
        assert!(
            out.status.success(),
            "{what} failed:\n{}\n{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
    };
    run(
        Command::new("python3")
            .args(["-m", "venv", "--clear"])
            .arg(&dir),
        "python3 -m venv (install python3 and python3-venv)",
    );
    run(
        Command::new(&python)
            .args([
                "-m",
                "pip",
                "install",
                "--quiet",
                "--disable-pip-version-check",
            ])
            .args(PACKAGES),
        "pip install eclipse-zenoh rosbags (needs PyPI)",
    );
    std::fs::write(&marker, "").unwrap();
    python
}

#[test]
fn python_zenoh_client_reads_the_scan_and_drives_the_sim() {
    let python = venv();
    let (_router, conn) = router();
    let book = Logbook::default();
    let stop = Arc::new(AtomicBool::new(false));
    let status = Arc::new(Mutex::new(SimStatus::default()));
    let mut env = Env::new(scenario("task1.toml"), 0);
    env.reset_task().unwrap();
    let start = env.pose();
    let lidar = env.lidar().clone();
    let opts = SimOptions {
        connection: conn.clone(),
        ..SimOptions::default()
    };
    let (log, s, st) = (book.log(), stop.clone(), status.clone());
    let sim = std::thread::spawn(move || ros::sim::run(env, &opts, &log, &s, &st));
    assert!(wait_until(Duration::from_secs(20), || {
        status.lock().unwrap().steps >= 1
    }));

    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/py/ros_client.py");
    let mut child = Command::new(&python)
        .arg(&script)
        .args([conn.router.as_str(), "0", "3.0"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("python runs");
    let t0 = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if t0.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            panic!("the Python client did not finish in 2 minutes");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let out = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "Python client failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Let the sim's command watchdog (0.5 s) stop the robot, then stop the sim.
    std::thread::sleep(Duration::from_millis(800));
    stop.store(true, Ordering::SeqCst);
    let end = sim.join().expect("sim did not panic").unwrap();

    let v: serde_json::Value = serde_json::from_str(stdout.trim()).expect("one JSON line");
    eprintln!("{v:#}");
    // The LaserScan, as rosbags decoded it, is the sim's LiDAR.
    let scan = &v["scan"];
    assert_eq!(scan["frame_id"], "base_scan");
    assert_eq!(scan["n"], lidar.rays);
    let f = |k: &str| scan[k].as_f64().unwrap();
    assert_eq!(f("angle_min"), f64::from(lidar.ray_angle(0) as f32));
    assert_eq!(
        f("angle_max"),
        f64::from(lidar.ray_angle(lidar.rays - 1) as f32)
    );
    assert!((f("angle_increment") - std::f64::consts::PI / 180.0).abs() < 1e-6);
    assert_eq!((f("range_min"), f("range_max")), (0.1f32 as f64, 10.0));
    assert_eq!(scan["in_limits"], true);
    assert!(f("min_range") < 10.0, "task1's walls are in view");
    let key = v["scan_key"].as_str().unwrap();
    assert!(
        key.starts_with("0/scan/sensor_msgs::msg::dds_::LaserScan_/RIHS01_"),
        "rmw_zenoh key expression: {key}"
    );
    assert_eq!(
        v["scan_attachment_len"], 33,
        "i64 seq, i64 stamp, 16-byte gid"
    );
    assert_eq!(v["cmd_vel_node"], "photonav_sim");
    assert!(
        v["cmd_vel_key"]
            .as_str()
            .unwrap()
            .starts_with("0/cmd_vel/geometry_msgs::msg::dds_::Twist_/RIHS01_")
    );
    let sent = v["twists_sent"].as_u64().unwrap();
    assert!(sent >= 30, "{sent} Twists sent");

    // The Twists moved the robot: 0.5 m/s and 0.3 rad/s for about 3 s.
    assert_eq!(end.refused, 0, "every Twist accepted");
    assert!(end.commands >= 30, "{} Twists taken", end.commands);
    let moved = (end.pose.x - start.x).hypot(end.pose.y - start.y);
    let turned = navsim::geometry::wrap_angle(end.pose.yaw - start.yaw);
    assert!((0.8..=2.0).contains(&moved), "moved {moved} m");
    assert!(
        (0.4..=1.2).contains(&turned),
        "turned {turned} rad (counter-clockwise)"
    );
    assert!(!end.collided);
}
