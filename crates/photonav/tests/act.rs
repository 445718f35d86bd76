//! `photonav act` end to end: a saved Actor, a CSV of observations, JSON lines out.

use snn::{ActorConfig, SpikingActor};
use std::process::Command;

#[test]
fn act_prints_one_json_line_per_row_matching_the_library() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("actor.safetensors");
    let mut actor = SpikingActor::with_seed(ActorConfig::default(), 1);
    actor.save(&model).unwrap();
    let obs: Vec<[f32; 24]> = (0..3)
        .map(|k| std::array::from_fn(|i| 0.5 + (i + k) as f32 * 0.3))
        .collect();
    let csv: String = std::iter::once(
        (0..24)
            .map(|i| format!("o{i}"))
            .collect::<Vec<_>>()
            .join(","),
    )
    .chain(obs.iter().map(|o| {
        o.iter()
            .map(|v| v.to_string())
            .collect::<Vec<_>>()
            .join(",")
    }))
    .collect::<Vec<_>>()
    .join("\n");
    let csv_path = dir.path().join("obs.csv");
    std::fs::write(&csv_path, csv).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_photonav"))
        .args([
            "act",
            "--model",
            model.to_str().unwrap(),
            "--obs",
            csv_path.to_str().unwrap(),
            "--json",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lines: Vec<serde_json::Value> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 3);
    for (line, o) in lines.iter().zip(&obs) {
        let taps = actor.act_with_taps(o);
        let action: Vec<f32> = serde_json::from_value(line["action"].clone()).unwrap();
        assert_eq!(action, taps.action.to_vec());
        let current: Vec<f32> = serde_json::from_value(line["layer2_current"].clone()).unwrap();
        assert_eq!(current, taps.layer2_current);
        let spikes: Vec<u8> = serde_json::from_value(line["layer2_spikes"].clone()).unwrap();
        assert_eq!(spikes.len(), 128); // ActorConfig::default()'s layer 2
        assert!(
            spikes
                .iter()
                .zip(&taps.layer2_spikes)
                .all(|(&a, &b)| a as f32 == b)
        );
    }

    std::fs::write(&csv_path, "1,2,3\n").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_photonav"))
        .args([
            "act",
            "--model",
            model.to_str().unwrap(),
            "--obs",
            csv_path.to_str().unwrap(),
            "--json",
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("obs.csv:1") && err.contains("expected 24"),
        "{err}"
    );
}
