//! `ros sim` + `ros drive` on task1 through an in-process router on a loopback port: the
//! bundled Actor reaches the goal over Zenoh, on the same path as in navsim directly.

mod common;

use common::{Logbook, model, router, scenario, wait_until};
use navsim::Env;
use ros::drive::DriveOptions;
use ros::sim::{SimOptions, SimStatus};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// The reference: the same Actor on task1 in navsim, no ROS in between.
fn offline_steps() -> (usize, bool) {
    let mut env = Env::new(scenario("task1.toml"), 0);
    env.reset_task().unwrap();
    let mut actor = model();
    loop {
        let obs: Vec<f32> = env.obs().iter().map(|&v| v as f32).collect();
        let a = actor.act(&obs);
        let o = env.step([f64::from(a[0]), f64::from(a[1])]);
        if o.done() {
            return (env.steps(), o.reached);
        }
    }
}

#[test]
fn drive_takes_the_sim_to_the_task1_goal() {
    let (offline, offline_reached) = offline_steps();
    assert!(offline_reached, "the bundled model solves task1 in navsim");

    let (_router, conn) = router();
    let book = Logbook::default();
    let stop_sim = Arc::new(AtomicBool::new(false));
    let stop_drive = Arc::new(AtomicBool::new(false));
    let status = Arc::new(Mutex::new(SimStatus::default()));

    // Five times real time: 20 ms per 0.1 s step, ample for a loopback round trip.
    let sim_opts = SimOptions {
        connection: conn.clone(),
        rate: 5.0,
        max_steps: Some(1000),
        ..SimOptions::default()
    };
    let mut env = Env::new(scenario("task1.toml"), 0);
    env.reset_task().unwrap();
    let (log, stop, st) = (book.log(), stop_sim.clone(), status.clone());
    let sim = std::thread::spawn(move || ros::sim::run(env, &sim_opts, &log, &stop, &st));

    let drive_opts = DriveOptions {
        connection: conn,
        ..DriveOptions::default()
    };
    let (log, stop) = (book.log(), stop_drive.clone());
    let drive = std::thread::spawn(move || ros::drive::run(model(), &drive_opts, &log, &stop));

    let done = wait_until(Duration::from_secs(120), || {
        let s = status.lock().unwrap();
        s.reached || s.collided || s.steps >= 1000
    });
    // The drive node sees the arrival in the next odometry and stops the robot.
    let stopped = wait_until(Duration::from_secs(10), || {
        book.has(&["drive: zero Twist: goal (3.000, 1.000) reached"])
    });
    stop_drive.store(true, Ordering::SeqCst);
    let drive = drive.join().expect("drive thread does not panic").unwrap();
    stop_sim.store(true, Ordering::SeqCst);
    let sim = sim.join().expect("sim thread does not panic").unwrap();
    assert!(done, "the episode ends within 2 minutes");
    assert!(stopped, "the drive node stops at the goal");

    assert!(sim.reached, "goal reached over ROS: {sim:?}");
    assert!(!sim.collided);
    assert!(
        book.has(&["drive: new goal (3.000, 1.000) in odom"]),
        "the sim's announced goal reached the drive node"
    );
    assert!(
        drive.reached >= 1,
        "the drive node saw the goal reached: {drive:?}"
    );
    // Same loop as navsim's (scan k → command → step k+1), so the same path from the first
    // command on, unless a command missed its step on a loaded machine.
    let first = sim.first_command_at.expect("commands came") as usize;
    let at_goal = {
        let s = book.lines();
        s.iter()
            .find_map(|l| {
                l.strip_prefix("sim: goal (3.000, 1.000) reached after ")
                    .and_then(|r| r.split(' ').next())
                    .and_then(|n| n.parse::<usize>().ok())
            })
            .expect("the sim logs the step it reached the goal")
    };
    let driven = at_goal - first;
    eprintln!("task1: goal after {driven} driven steps over ROS, {offline} in navsim");
    assert!(
        driven.abs_diff(offline) <= 3,
        "goal after {driven} driven steps over ROS, {offline} in navsim"
    );
}
