//! `photonav ros router | sim | drive` as a user runs them: three processes talking over
//! Zenoh, the bundled model driving the sim to task1's goal. Without the `ros` feature,
//! `photonav ros` says how to get it.

mod common;

#[cfg(not(feature = "ros"))]
#[test]
fn ros_says_it_needs_the_feature() {
    let o = common::photonav(&["ros", "drive", "--router", "tcp/127.0.0.1:7447"]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--features ros"), "{err}");
}

#[cfg(feature = "ros")]
#[test]
fn drive_takes_the_sim_to_the_task1_goal_over_zenoh() {
    use std::io::{BufRead, BufReader};
    use std::process::{Child, Command, Stdio};
    use std::sync::mpsc;
    use std::time::{Duration, Instant};

    /// Starts `photonav ARGS`, sending its stderr lines (tagged) to `tx`.
    fn spawn(args: &[&str], tag: &'static str, tx: &mpsc::Sender<(&'static str, String)>) -> Child {
        let mut child = Command::new(common::EXE)
            .args(args)
            .current_dir(common::ROOT)
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let err = child.stderr.take().unwrap();
        let tx = tx.clone();
        std::thread::spawn(move || {
            for line in BufReader::new(err).lines().map_while(Result::ok) {
                eprintln!("[{tag}] {line}");
                let _ = tx.send((tag, line));
            }
        });
        child
    }

    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let ep = format!("tcp/127.0.0.1:{port}");
    let (tx, rx) = mpsc::channel();
    let mut router = spawn(&["ros", "router", "--listen", &ep], "router", &tx);
    let mut sim = spawn(
        &[
            "ros",
            "sim",
            "--scenario",
            "scenarios/task1.toml",
            "--router",
            &ep,
            "--rate",
            "5",
            "--steps",
            "1000",
        ],
        "sim",
        &tx,
    );
    let mut drive = spawn(&["ros", "drive", "--router", &ep], "drive", &tx);

    let end = Instant::now() + Duration::from_secs(120);
    let (mut reached, mut stopped) = (false, false);
    while Instant::now() < end && !(reached && stopped) {
        let Ok((tag, line)) = rx.recv_timeout(Duration::from_millis(200)) else {
            continue;
        };
        reached |= tag == "sim" && line.contains("goal (3.000, 1.000) reached after");
        stopped |= tag == "drive" && line.contains("zero Twist: goal (3.000, 1.000) reached");
        assert!(!line.contains("collision"), "{line}");
    }
    for c in [&mut drive, &mut sim, &mut router] {
        let _ = c.kill();
        let _ = c.wait();
    }
    assert!(reached, "the sim reports the goal reached");
    assert!(stopped, "the drive node stops the robot at the goal");
}
