//! `photonav coinfer --noise`: bad noise files are errors naming file, key and value and
//! write nothing; `paper` noise writes `error_by_margin`; the noiseless closed loop is
//! labelled as the threshold shortcut it is.

mod common;

use common::photonav;
use snn::{ActorConfig, SpikingActor};
use std::path::Path;

fn small_model(dir: &Path) -> String {
    let path = dir.join("actor.safetensors");
    let cfg = ActorConfig {
        h1: 32,
        h2: 8,
        ..ActorConfig::default()
    };
    let mut actor = SpikingActor::with_seed(cfg, 1);
    let obs: Vec<f32> = (0..16)
        .flat_map(|k| snn::bench::sample_observation().map(|v| v * (0.5 + k as f32 / 16.0)))
        .collect();
    actor.calibrate_firing(&obs, 16, 0.5);
    actor.save(&path).unwrap();
    path.to_str().unwrap().to_string()
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn bad_noise_files_name_file_key_and_value_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let model = small_model(dir.path());
    for (text, want) in [
        (
            "injection_rel_sigma = -0.01\n",
            "injection_rel_sigma = -0.01",
        ),
        ("timing_jitter_ps = nan\n", "timing_jitter_ps = NaN"),
        ("seed = 1\nbias_noise = 2.0\n", "line 2"),
        // Spontaneous emission 20× the physical strength: no 50 % firing point.
        ("langevin = 1.0\nlevel = 20.0\n", "level = 20: channel 0"),
    ] {
        let file = dir.path().join("bad.toml");
        std::fs::write(&file, text).unwrap();
        let out = dir.path().join("out");
        let o = photonav(&[
            "coinfer",
            "--model",
            &model,
            "--task",
            "task1",
            "--max-steps",
            "3",
            "--noise",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        let e = stderr(&o);
        assert!(!o.status.success(), "{text}");
        assert!(e.contains("bad.toml") && e.contains(want), "{text}: {e}");
        assert!(!out.exists(), "{text}: wrote {}", out.display());
    }
}

#[test]
fn paper_noise_writes_error_by_margin() {
    let dir = tempfile::tempdir().unwrap();
    let model = small_model(dir.path());
    let out = dir.path().join("run");
    let o = photonav(&[
        "coinfer",
        "--model",
        &model,
        "--task",
        "task1",
        "--max-steps",
        "4",
        "--noise",
        "paper",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("coinfer.json")).unwrap()).unwrap();
    let bins = v["error_by_margin"]["bins"].as_array().unwrap();
    let samples: u64 = bins.iter().map(|b| b["samples"].as_u64().unwrap()).sum();
    let mismatches: u64 = bins.iter().map(|b| b["mismatches"].as_u64().unwrap()).sum();
    assert_eq!(samples, 4 * 8);
    assert_eq!(Some(mismatches), v["score"]["mismatches"].as_u64());
    assert_eq!(bins[0]["lo"].as_f64(), Some(0.0));
    assert!(bins.last().unwrap()["hi"].is_null());
    assert_eq!(v["noise"], "paper");
    assert_eq!(v["calibration"]["under_noise"], true);
    assert!(out.join("error_by_margin.png").exists());
}

#[test]
fn the_noiseless_closed_loop_is_labelled_the_threshold_shortcut() {
    let dir = tempfile::tempdir().unwrap();
    let model = small_model(dir.path());
    let o = photonav(&[
        "eval",
        "--model",
        &model,
        "--episodes",
        "1",
        "--laser-in-the-loop",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["layer2"], "noiseless-threshold-shortcut");
    assert_eq!(v["layer2_label"], "threshold shortcut (noiseless)");
    let o = photonav(&["eval", "--help"]);
    let help = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(help.contains("noiseless threshold shortcut"), "{help}");
}
