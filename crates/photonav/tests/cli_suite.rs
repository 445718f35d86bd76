//! Fixed tasks and benchmark suites: `photonav worlds barn` writes a suite that
//! `photonav eval --suite` runs, and `eval --scenario` runs a scenario's `[task]`.

mod common;

use common::photonav;
use serde_json::Value;

fn json(out: &std::process::Output) -> Value {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn a_generated_suite_runs_per_file_and_in_total() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let w = json(&photonav(&[
        "worlds", "barn", "--count", "3", "--seed", "4", "--out", d, "--json",
    ]));
    assert_eq!(w["worlds"].as_array().unwrap().len(), 3);
    let first = std::fs::read_to_string(dir.path().join("barn-000.toml")).unwrap();
    assert!(first.contains("[task]"));

    let r = json(&photonav(&["eval", "--suite", d, "--jobs", "2", "--json"]));
    let files = r["files"].as_array().unwrap();
    assert_eq!(files.len(), 3);
    assert!(
        files[0]["file"]
            .as_str()
            .unwrap()
            .ends_with("barn-000.toml")
    );
    let total = &r["total"];
    assert_eq!(total["episodes"], 3);
    let rates: f64 = ["success_rate", "collision_rate", "timeout_rate"]
        .iter()
        .map(|k| total[k].as_f64().unwrap())
        .sum();
    assert!((rates - 1.0).abs() < 1e-12);
    // Every BARN world's optimal time is at least the straight 10 m at 1 m/s.
    for f in files {
        assert!(f["t_opt_s"].as_f64().unwrap() >= 10.0 - 1e-9);
        let score = f["barn_score"].as_f64().unwrap();
        assert!((0.0..=0.5).contains(&score));
    }
    // One thread or two: the same numbers.
    let one = json(&photonav(&["eval", "--suite", d, "--json"]));
    assert_eq!(one, r);
}

#[test]
fn eval_runs_a_scenarios_task_and_suites_reject_free_scenarios() {
    // task1 has no random boxes: every episode is the same fixed task.
    let r = json(&photonav(&[
        "eval",
        "--scenario",
        "scenarios/task1.toml",
        "--episodes",
        "2",
        "--json",
    ]));
    assert_eq!(r["episodes"], 2);
    assert!(r["success_rate"] == 0.0 || r["success_rate"] == 1.0);

    let out = photonav(&["eval", "--suite", "scenarios/arena.toml"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("arena.toml") && err.contains("[task]"),
        "{err}"
    );
}

#[test]
fn perturbation_flags_reach_the_episodes_and_bad_ones_are_refused() {
    let run = |extra: &[&str]| {
        let mut args = vec![
            "eval",
            "--goal-seeker",
            "--episodes",
            "12",
            "--seed",
            "3",
            "--json",
        ];
        args.extend_from_slice(extra);
        json(&photonav(&args))
    };
    let plain = run(&[]);
    // Zero perturbations are the scenario as written, to the bit.
    assert_eq!(
        plain,
        run(&[
            "--lidar-noise",
            "0",
            "--lidar-dropout",
            "0",
            "--action-delay",
            "0"
        ])
    );
    // A robot that obeys 8 control periods (0.8 s) late steers a different course.
    assert_ne!(
        plain["avg_reward"],
        run(&["--action-delay", "8"])["avg_reward"]
    );
    for (flag, value) in [
        ("--lidar-dropout", "1"),
        ("--lidar-noise", "-0.1"),
        ("--action-delay", "1000000"),
    ] {
        let out = photonav(&["eval", "--goal-seeker", flag, value]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains(flag), "{err}");
    }
}
