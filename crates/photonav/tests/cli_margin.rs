//! `photonav margin-fit`: bad settings name the file and key and write nothing; a small fit
//! of the bundled model writes a loadable Actor whose layer-2 currents moved away from V_th;
//! with `quantize` its weights lie on the grid and no current comes near V_th.

mod common;

use common::photonav;
use snn::SpikingActor;
use std::path::Path;

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn config(dir: &Path, text: &str) -> String {
    let path = dir.join("fit.toml");
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_string()
}

/// `photonav margin-fit --json` of the bundled model with the config file `cfg` into `out`.
fn fit_bundled(cfg: &str, out: &Path) -> std::process::Output {
    photonav(&[
        "margin-fit",
        "--model",
        "models/spiking-td3-default.safetensors",
        "--config",
        cfg,
        "--out",
        out.to_str().unwrap(),
        "--json",
    ])
}

#[test]
fn bad_settings_name_file_and_key_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    for (text, key) in [
        ("margin = 0.0\n", "margin"),
        ("stpes = 10\n", "stpes"),
        ("episodes = 1000000\n", "episodes"),
        ("quantize = 5000\n", "quantize"),
        (
            "[[mix]]\nscenario = \"scenarios/none.toml\"\nweight = 1.0\n",
            "none.toml",
        ),
    ] {
        let cfg = config(dir.path(), text);
        let o = photonav(&[
            "margin-fit",
            "--config",
            &cfg,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(!o.status.success(), "{text}");
        let msg = stderr(&o);
        assert!(msg.contains(key), "{text}: {msg}");
        assert!(!out.exists(), "{text}: wrote {}", out.display());
    }
}

#[test]
fn a_small_fit_writes_a_loadable_actor_with_fewer_currents_near_threshold() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fit");
    let cfg = config(
        dir.path(),
        "episodes = 3\nheldout_episodes = 1\nsteps = 100\nlr = 1e-3\nmargin = 0.05\n\
         [[mix]]\nscenario = \"scenarios/arena.toml\"\nweight = 1.0\n",
    );
    let o = fit_bundled(&cfg, &out);
    assert!(o.status.success(), "{}", stderr(&o));
    let summary: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let fit = &summary["fit"];
    assert!(fit["states"].as_u64().unwrap() > 0);
    let (before, after) = (&fit["before"], &fit["after"]);
    // 5% of V_th is a wide band: the bundled model has currents there, and the fit, which
    // minimises exactly the squared distance into it, leaves fewer.
    let in_band = |b: &serde_json::Value| b["in_band"].as_u64().unwrap();
    assert!(in_band(before) > 0, "{before}");
    assert!(in_band(after) < in_band(before), "{before} -> {after}");
    let loss = summary["loss"].as_array().unwrap();
    let at = |i: usize| loss[i][1].as_f64().unwrap();
    assert!(at(loss.len() - 1) < at(0), "{loss:?}");

    let fitted = SpikingActor::load(&out.join("model.safetensors")).unwrap();
    let original = SpikingActor::load(
        Path::new(common::ROOT)
            .join("models/spiking-td3-default.safetensors")
            .as_path(),
    )
    .unwrap();
    assert_eq!(fitted.fc1.weight.value, original.fc1.weight.value);
    assert_ne!(fitted.fc2.weight.value, original.fc2.weight.value);
    assert!(fitted.fc2.weight.value.iter().all(|&w| w >= 0.0));
    assert!(out.join("config.toml").exists() && out.join("fit.json").exists());

    // A second fit into the same folder would replace the model: an error.
    let again = fit_bundled(&cfg, &out);
    assert!(!again.status.success());
    assert!(
        stderr(&again).contains("model.safetensors exists"),
        "{}",
        stderr(&again)
    );
}

/// `quantize = 33`: q = V_th/33.5, so every fc2 weight is a whole multiple of q and no
/// current, fitted or held out, lies within 1.49% of V_th (`near` counts within 0.1–1%).
#[test]
fn a_grid_fit_puts_every_weight_on_the_grid() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("grid");
    let cfg = config(
        dir.path(),
        "episodes = 2\nheldout_episodes = 1\nsteps = 20\nlr = 1e-4\nmargin = 0.03\nquantize = 33\n\
         [[mix]]\nscenario = \"scenarios/arena.toml\"\nweight = 1.0\n",
    );
    let o = fit_bundled(&cfg, &out);
    assert!(o.status.success(), "{}", stderr(&o));
    let summary: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let q = 1.0 / 33.5;
    assert!((summary["weight_step"].as_f64().unwrap() - q).abs() < 1e-6);
    for set in ["fit", "heldout"] {
        let before = &summary[set]["before"]["near"];
        let after = &summary[set]["after"]["near"];
        for (b, a) in before
            .as_array()
            .unwrap()
            .iter()
            .zip(after.as_array().unwrap())
        {
            if a["within"].as_f64().unwrap() <= 0.0101 {
                assert_eq!(a["samples"], 0, "{set}: {a} (before {b})");
            }
        }
    }
    // The bundled model itself has currents within 1% of V_th on these states.
    assert!(
        summary["fit"]["before"]["near"][3]["samples"]
            .as_u64()
            .unwrap()
            > 0
    );
    let fitted = SpikingActor::load(&out.join("model.safetensors")).unwrap();
    for &w in &fitted.fc2.weight.value {
        let k = f64::from(w) / q;
        assert!(w >= 0.0 && (k - k.round()).abs() < 1e-4, "{w}");
    }
}

/// The shipped hardware-aware model is the bundled model with only layer 2 refitted on
/// `configs/hw-grid.toml`'s grid: the same `fc1` and `fc3`, every `fc2` weight a whole
/// multiple of V_th / 33.5 and ≥ 0, hence no current of any input within 1.49% of V_th.
#[test]
fn the_shipped_hw_model_is_the_bundled_one_with_layer_2_on_the_grid() {
    let root = Path::new(common::ROOT);
    let hw = SpikingActor::load(&root.join("models/spiking-td3-hw.safetensors")).unwrap();
    let base = SpikingActor::load(&root.join("models/spiking-td3-default.safetensors")).unwrap();
    assert_eq!(hw.config.steps, 1);
    assert_eq!(hw.fc1.weight.value, base.fc1.weight.value);
    assert_eq!(hw.fc3.weight.value, base.fc3.weight.value);
    let q = f64::from(hw.config.v_th) / 33.5;
    for &w in &hw.fc2.weight.value {
        let k = f64::from(w) / q;
        assert!(w >= 0.0 && (k - k.round()).abs() < 1e-4, "{w}");
    }
    let cfg = std::fs::read_to_string(root.join("configs/hw-grid.toml")).unwrap();
    assert!(cfg.contains("quantize = 33"), "configs/hw-grid.toml");
}
