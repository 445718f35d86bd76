//! `photonav coinfer` end to end on a small seeded Actor (8 lasers, a few steps): the JSON
//! keys of DESIGN.md, the run folder's figures, and export → score with zero mismatches.

use snn::{ActorConfig, SpikingActor};
use std::path::Path;
use std::process::Command;

fn photonav(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_photonav"))
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn small_model(dir: &Path) -> String {
    let path = dir.join("actor.safetensors");
    let cfg = ActorConfig {
        h1: 32,
        h2: 8,
        ..ActorConfig::default()
    };
    let mut actor = SpikingActor::with_seed(cfg, 1);
    // About half of layer 2 fires, so the traces hold both quiet and spiking slots.
    let obs: Vec<f32> = (0..16)
        .flat_map(|k| snn::bench::sample_observation().map(|v| v * (0.5 + k as f32 / 16.0)))
        .collect();
    actor.calibrate_firing(&obs, 16, 0.5);
    actor.save(&path).unwrap();
    path.to_str().unwrap().to_string()
}

#[test]
fn coinfer_json_figures_and_export_score_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let model = small_model(dir.path());
    let run = dir.path().join("run");
    let (ok, out, err) = photonav(&[
        "coinfer",
        "--model",
        &model,
        "--task",
        "task1",
        "--max-steps",
        "6",
        "--json",
        "--out",
        run.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    let keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
    let mut want = [
        "samples",
        "channels",
        "mismatches",
        "error_rate",
        "false_positives",
        "false_negatives",
    ];
    want.sort_unstable();
    let mut got = keys.clone();
    got.sort_unstable();
    assert_eq!(got, want);
    assert_eq!(
        (v["samples"].as_u64(), v["channels"].as_u64()),
        (Some(6), Some(8))
    );
    for f in [
        "trajectory.png",
        "trajectory.svg",
        "discrepancy_map.png",
        "coinfer.md",
        "coinfer.json",
    ] {
        assert!(run.join(f).exists(), "{f} missing");
    }

    let exp = dir.path().join("export");
    let (ok, _, err) = photonav(&[
        "coinfer",
        "export",
        "--model",
        &model,
        "--task",
        "task1",
        "--max-steps",
        "6",
        "--out",
        exp.to_str().unwrap(),
        "--simulate-gsps",
        "100",
    ]);
    assert!(ok, "{err}");
    let traces = exp.join("simulated_traces.csv");
    let (ok, out, err) = photonav(&[
        "coinfer",
        "score",
        "--traces",
        traces.to_str().unwrap(),
        "--expected",
        exp.to_str().unwrap(),
        "--json",
        // The simulator's own detection level, photons (auto is tested in the library).
        "--threshold",
        "1e6",
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(v["mismatches"].as_u64(), Some(0));

    std::fs::write(dir.path().join("empty.csv"), "").unwrap();
    let empty = dir.path().join("empty.csv");
    let (ok, _, err) = photonav(&[
        "coinfer",
        "score",
        "--traces",
        empty.to_str().unwrap(),
        "--expected",
        exp.to_str().unwrap(),
    ]);
    assert!(!ok && err.contains("empty.csv: the file is empty"), "{err}");
}
