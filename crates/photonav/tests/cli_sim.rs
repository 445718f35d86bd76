//! `photonav sim` and `photonav render` as a user runs them.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn photonav(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_photonav"))
        .args(args)
        .output()
        .unwrap()
}

fn scenario(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name)
        .display()
        .to_string()
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn lines(o: &Output) -> Vec<serde_json::Value> {
    assert!(
        o.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout.clone())
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

#[test]
fn replays_actions_as_json_lines() {
    let dir = tempfile::tempdir().unwrap();
    let acts = write(dir.path(), "a.csv", "a0,a1\n1.0,0.0\n1.0,0.0\n\n0.0,0.5\n");
    let acts = acts.to_str().unwrap();
    let s = scenario("empty.toml");
    let a = lines(&photonav(&[
        "sim",
        "--scenario",
        &s,
        "--start",
        "-3,-2,0.3",
        "--goal",
        "3,2",
        "--actions",
        acts,
        "--json",
    ]));
    let b = lines(&photonav(&[
        "sim",
        "--scenario",
        &s,
        "--start=-3,-2,0.3",
        "--goal=3,2",
        "--actions",
        acts,
        "--json",
    ]));
    assert_eq!(a, b);
    assert_eq!(a.len(), 3);
    for (k, l) in a.iter().enumerate() {
        assert_eq!(l["step"], k + 1);
        assert_eq!(l["obs"].as_array().unwrap().len(), 24);
        assert_eq!(l["pose"].as_array().unwrap().len(), 3);
        for f in ["terminated", "truncated", "reached", "collided"] {
            assert_eq!(l[f], false, "{f}");
        }
    }
    // First step: 0.1 m along yaw 0.3 from (−3, −2); reward v/2 = 0.5 in the open.
    let p = a[0]["pose"].as_array().unwrap();
    assert!((p[0].as_f64().unwrap() - (-3.0 + 0.1 * 0.3f64.cos())).abs() < 1e-12);
    assert!((p[1].as_f64().unwrap() - (-2.0 + 0.1 * 0.3f64.sin())).abs() < 1e-12);
    assert!((a[0]["reward"].as_f64().unwrap() - 0.5).abs() < 1e-12);
    assert_eq!(a[2]["obs"][22], 0.5);
    assert_eq!(a[2]["obs"][23], 0.5);
}

#[test]
fn stops_at_the_end_of_the_episode_and_plots() {
    let dir = tempfile::tempdir().unwrap();
    let acts = write(dir.path(), "a.csv", &"1,0\n".repeat(100));
    let plot = dir.path().join("ep.png");
    let o = photonav(&[
        "sim",
        "--scenario",
        &scenario("empty.toml"),
        "--start",
        "3.5,0,0",
        "--goal",
        "-3,0",
        "--actions",
        acts.to_str().unwrap(),
        "--json",
        "--plot",
        plot.to_str().unwrap(),
    ]);
    let l = lines(&o);
    let last = l.last().unwrap();
    assert_eq!(last["collided"], true);
    assert_eq!(last["terminated"], true);
    assert!(l.len() < 20);
    assert!(std::fs::metadata(&plot).unwrap().len() > 1000);
    assert!(
        std::fs::read_to_string(dir.path().join("ep.svg"))
            .unwrap()
            .contains("<svg")
    );
}

fn fails_with(args: &[&str], needles: &[&str]) {
    let o = photonav(args);
    assert!(!o.status.success(), "should fail: {args:?}");
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!e.contains("panicked"), "{e}");
    for n in needles {
        assert!(e.contains(n), "stderr {e:?} should contain {n:?}");
    }
}

#[test]
fn bad_input_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let good = write(dir.path(), "a.csv", "1,0\n");
    let good = good.to_str().unwrap();
    let bad_csv = write(dir.path(), "bad.csv", "1,0\n0.5\n");
    let bad_toml = write(
        dir.path(),
        "bad.toml",
        "[world]\nwidth = 10.0\nheight = 10.0\n[lidar]\nrays = 7\n",
    );
    let s = scenario("arena.toml");
    fails_with(
        &[
            "sim",
            "--scenario",
            bad_toml.to_str().unwrap(),
            "--start",
            "0,0,0",
            "--goal",
            "1,1",
            "--actions",
            good,
        ],
        &["bad.toml", "lidar.sectors"],
    );
    fails_with(
        &[
            "sim",
            "--scenario",
            &s,
            "--start",
            "0,0,0",
            "--goal",
            "1,1",
            "--actions",
            bad_csv.to_str().unwrap(),
        ],
        &["bad.csv", "line 2"],
    );
    fails_with(
        &[
            "sim",
            "--scenario",
            &s,
            "--start",
            "9,0,0",
            "--goal",
            "1,1",
            "--actions",
            good,
        ],
        &["start", "outside"],
    );
    fails_with(
        &[
            "sim",
            "--scenario",
            &s,
            "--start",
            "0,0",
            "--goal",
            "1,1",
            "--actions",
            good,
        ],
        &["--start"],
    );
    fails_with(
        &[
            "sim",
            "--scenario",
            &s,
            "--start",
            "0,0,x",
            "--goal",
            "1,1",
            "--actions",
            good,
        ],
        &["--start"],
    );
    fails_with(
        &[
            "sim",
            "--scenario",
            "/nonexistent.toml",
            "--start",
            "0,0,0",
            "--goal",
            "1,1",
            "--actions",
            good,
        ],
        &["nonexistent.toml"],
    );
    fails_with(
        &[
            "sim",
            "--scenario",
            &s,
            "--start",
            "0,0,0",
            "--goal",
            "1,1",
            "--actions",
            "/nonexistent.csv",
        ],
        &["nonexistent.csv"],
    );
}

#[test]
fn render_draws_every_shipped_scenario() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["arena", "empty", "dynamic", "task1", "task2", "office"] {
        let out = dir.path().join(format!("{name}.png"));
        let o = photonav(&[
            "render",
            "--scenario",
            &scenario(&format!("{name}.toml")),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(
            o.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(out.exists() && out.with_extension("svg").exists());
    }
}
