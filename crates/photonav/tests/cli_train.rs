//! `photonav train`, `--resume`, `eval` and `act` on a tiny setting.

mod common;

use common::photonav;
use std::path::Path;
use std::process::Output;

fn ok(o: &Output) -> String {
    assert!(
        o.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout.clone()).unwrap()
}

const TINY: &str = r#"
scenario = "scenarios/empty.toml"
total_steps = 600
learning_starts = 100
batch_size = 16
eval_every = 300
eval_episodes = 2
actor_h1 = 16
actor_h2 = 16
critic_hidden = [32, 24]
"#;

#[test]
fn train_resume_eval_act() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("tiny.toml");
    std::fs::write(&cfg, TINY).unwrap();
    let run = dir.path().join("run with spaces");
    let run_s = run.to_str().unwrap();
    let out = ok(&photonav(&[
        "train",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        run_s,
        "--quiet",
    ]));
    let summary: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(summary["epochs"], 2);
    for f in [
        "config.toml",
        "metrics.csv",
        "model.safetensors",
        "checkpoint.safetensors",
        "summary.json",
    ] {
        assert!(run.join(f).exists(), "{f}");
    }
    let metrics = std::fs::read_to_string(run.join("metrics.csv")).unwrap();
    assert!(metrics.starts_with("epoch,env_steps,avg_reward,success_rate,collision_rate,timeout_rate,critic_loss,actor_loss,mean_q,wall_s"));
    assert_eq!(metrics.lines().count(), 3);

    // A second `train` into the same folder refuses; `--resume` continues to 900 steps.
    let o = photonav(&[
        "train",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        run_s,
        "--quiet",
    ]);
    assert!(!o.status.success());
    // The resume continues with the replay buffer saved at step 600 (no refill).
    assert!(run.join("replay.safetensors").exists());
    let o = photonav(&[
        "train", "--resume", "--out", run_s, "--steps", "900", "--quiet",
    ]);
    ok(&o);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!err.contains("refills"), "{err}");
    let metrics = std::fs::read_to_string(run.join("metrics.csv")).unwrap();
    let last = metrics.lines().last().unwrap();
    assert!(last.starts_with("3,900,"), "{last}");
    // Without the file, a resume says so and refills as before.
    std::fs::remove_file(run.join("replay.safetensors")).unwrap();
    let o = photonav(&[
        "train", "--resume", "--out", run_s, "--steps", "1200", "--quiet",
    ]);
    ok(&o);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("no replay buffer saved; the replay buffer refills"),
        "{err}"
    );

    // eval: DESIGN.md's JSON.
    let model = run.join("model.safetensors");
    let out = ok(&photonav(&[
        "eval",
        "--model",
        model.to_str().unwrap(),
        "--scenario",
        "scenarios/empty.toml",
        "--episodes",
        "3",
        "--seed",
        "4",
        "--json",
    ]));
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    for k in [
        "success_rate",
        "collision_rate",
        "timeout_rate",
        "avg_reward",
    ] {
        assert!(v[k].is_number(), "{k}");
    }
    assert_eq!(v["episodes"], 3);
    let sum = v["success_rate"].as_f64().unwrap()
        + v["collision_rate"].as_f64().unwrap()
        + v["timeout_rate"].as_f64().unwrap();
    assert!((sum - 1.0).abs() < 1e-12);
}

#[test]
fn bad_configs_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    for (text, needle) in [
        ("batch_sise = 3\n", "batch_sise"),
        ("gamma = 1.5\n", "gamma"),
        ("surrogate = \"relu\"\n", "surrogate"),
        ("scenario = \"nowhere.toml\"\n", "nowhere.toml"),
    ] {
        let cfg = dir.path().join("bad.toml");
        std::fs::write(&cfg, text).unwrap();
        let o = photonav(&[
            "train",
            "--config",
            cfg.to_str().unwrap(),
            "--out",
            dir.path().join("r").to_str().unwrap(),
            "--quiet",
        ]);
        assert!(!o.status.success());
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(e.contains(needle) && !e.contains("panicked"), "{e}");
    }
    let o = photonav(&[
        "eval",
        "--model",
        Path::new("/nonexistent.safetensors").to_str().unwrap(),
        "--json",
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("nonexistent.safetensors"));
}

#[test]
fn goal_seeker_baseline_evaluates() {
    let out = ok(&photonav(&[
        "eval",
        "--goal-seeker",
        "--scenario",
        "scenarios/empty.toml",
        "--episodes",
        "5",
        "--json",
    ]));
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(v["episodes"], 5);
    // In an empty room the controller cannot hit a box; it reaches most goals.
    assert!(v["success_rate"].as_f64().unwrap() >= 0.6, "{v}");
}

#[test]
fn validation_selects_an_epoch_and_a_killed_row_is_validated_again_to_the_same_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("tiny-validation.toml");
    // Four epochs (300 steps each); validated from step 600 on, so epochs 2–4.
    let text = TINY.replace("total_steps = 600", "total_steps = 1200")
        + "validation_episodes = 4\nvalidation_from_step = 600\n\
           [[validation]]\nscenario = \"scenarios/empty.toml\"\n\
           [[validation]]\nkind = \"corridor\"\n";
    std::fs::write(&cfg, text).unwrap();
    let run = dir.path().join("run");
    let run_s = run.to_str().unwrap();
    let cfg_s = cfg.to_str().unwrap();
    let out = ok(&photonav(&[
        "train", "--config", cfg_s, "--out", run_s, "--quiet",
    ]));
    let summary: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    let read = |p: &Path| std::fs::read_to_string(p).unwrap();
    let csv = read(&run.join("validation.csv"));
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(
        lines[0],
        "epoch,env_steps,success_rate,collision_rate,avg_reward"
    );
    let epochs: Vec<&str> = lines[1..]
        .iter()
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert_eq!(epochs, ["2", "3", "4"]);
    // The summary names the row with the highest success (ties: the later epoch).
    let rows: Vec<(u64, f64)> = lines[1..]
        .iter()
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[0].parse().unwrap(), f[2].parse().unwrap())
        })
        .collect();
    let best = rows.iter().map(|r| r.1).fold(f64::NEG_INFINITY, f64::max);
    let want = rows.iter().rev().find(|r| r.1 == best).unwrap().0;
    assert_eq!(summary["selected_epoch"], want);
    assert_eq!(summary["selected_validation_success"], best);
    assert!(run.join("selected.safetensors").exists());
    if want == 4 {
        assert_eq!(
            std::fs::read(run.join("selected.safetensors")).unwrap(),
            std::fs::read(run.join("model.safetensors")).unwrap()
        );
    }
    // A kill after epoch 4's commit point, before its validation row: resuming validates
    // the loaded Actor again, to the same numbers.
    let without_last = lines[..lines.len() - 1].join("\n") + "\n";
    std::fs::write(run.join("validation.csv"), without_last).unwrap();
    ok(&photonav(&["train", "--resume", "--out", run_s, "--quiet"]));
    assert_eq!(read(&run.join("validation.csv")), csv);

    // Bad entries name the list they are in.
    std::fs::write(
        &cfg,
        TINY.to_string() + "[[validation]]\nkind = \"corridor\"\nweight = 0.0\n",
    )
    .unwrap();
    let o = photonav(&[
        "train",
        "--config",
        cfg_s,
        "--out",
        dir.path().join("bad").to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("validation[0].weight"), "{err}");
}
