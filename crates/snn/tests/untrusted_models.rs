//! Model files are untrusted input: everything a training config would reject, and every
//! size that would exhaust memory, is an error naming the file and the key (issue 17,
//! findings 4 and 6). Each case loaded and produced garbage, or aborted, before the checks.

use nn::tensorio::{self, Tensors};
use snn::{ActorConfig, SpikingActor};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

struct Files {
    dir: tempfile::TempDir,
    actor: SpikingActor,
}

impl Files {
    fn new() -> Self {
        Files {
            dir: tempfile::tempdir().unwrap(),
            actor: SpikingActor::with_seed(ActorConfig::default(), 11),
        }
    }
    fn write(&self, name: &str, t: &Tensors, m: &BTreeMap<String, String>) -> PathBuf {
        let p = self.dir.path().join(name);
        tensorio::save(&p, t, m).unwrap();
        p
    }
    /// The error of loading the default Actor with metadata `key` set to `value`.
    fn meta_err(&self, key: &str, value: &str) -> String {
        let mut m = self.actor.metadata();
        m.insert(key.into(), value.into());
        let p = self.write("m.safetensors", &self.actor.tensors(), &m);
        err(&p)
    }
}

fn err(p: &Path) -> String {
    SpikingActor::load(p).unwrap_err().to_string()
}

#[test]
fn huge_t_is_refused_before_any_allocation() {
    let f = Files::new();
    // T = 1e9 aborted on a 512 GB allocation; T = u64::MAX panicked (capacity overflow).
    for t in ["1000000000", &u64::MAX.to_string()] {
        let e = f.meta_err("T", t);
        assert!(
            e.contains("m.safetensors")
                && e.contains("`T`")
                && e.contains("PHOTONAV_MAX_SNN_STEPS"),
            "{e}"
        );
    }
    // Within the limit, T = 4 loads.
    let mut m = f.actor.metadata();
    m.insert("T".into(), "4".into());
    let p = f.write("ok.safetensors", &f.actor.tensors(), &m);
    assert_eq!(SpikingActor::load(&p).unwrap().config.steps, 4);
}

#[test]
fn settings_a_training_config_rejects_are_rejected() {
    let f = Files::new();
    for (key, value, needle) in [
        ("v_th", "0", "positive"),
        ("v_th", "-1", "positive"),
        ("beta", "5", "[0, 1]"),
        ("beta", "-0.1", "[0, 1]"),
        ("surrogate_slope", "0", "positive"),
    ] {
        let e = f.meta_err(key, value);
        assert!(
            e.contains(&format!("`{key}`")) && e.contains(needle),
            "{key}={value}: {e}"
        );
    }
    let mut scale = vec!["0.1"; 24];
    scale[3] = "NaN";
    let e = f.meta_err("input_scale", &scale.join(","));
    assert!(e.contains("input_scale") && e.contains("finite"), "{e}");
    scale[3] = "inf";
    let e = f.meta_err("input_scale", &scale.join(","));
    assert!(e.contains("input_scale") && e.contains("finite"), "{e}");
}

#[test]
fn non_finite_weights_are_rejected_in_every_layer() {
    let f = Files::new();
    // fc3 is unconstrained: a NaN there gave `"action":[null,…]` and a 0% "result".
    for (name, v) in [
        ("fc3.weight", f32::NAN),
        ("fc3.weight", f32::INFINITY),
        ("fc1.weight", f32::NAN),
    ] {
        let mut t = f.actor.tensors();
        t.get_mut(name).unwrap().1[5] = v;
        let p = f.write("w.safetensors", &t, &f.actor.metadata());
        let e = err(&p);
        assert!(
            e.contains("w.safetensors") && e.contains(name) && e.contains("non-finite"),
            "{name}: {e}"
        );
    }
}

#[test]
fn extra_tensors_are_named_not_ignored() {
    let f = Files::new();
    let mut t = f.actor.tensors();
    t.insert("fc1.bias".into(), (vec![128], vec![0.5; 128]));
    let p = f.write("bias.safetensors", &t, &f.actor.metadata());
    let e = err(&p);
    assert!(
        e.contains("bias.safetensors") && e.contains("`fc1.bias`"),
        "{e}"
    );
}

#[test]
fn a_file_past_the_size_limit_is_not_read_whole() {
    // /dev/zero as a model: the read stops at the limit instead of growing without end.
    if !Path::new("/dev/zero").exists() {
        return;
    }
    // SAFETY: this test binary's other tests do not read this variable.
    unsafe { std::env::set_var("PHOTONAV_MAX_FILE_BYTES", "1000000") };
    let e = err(Path::new("/dev/zero"));
    unsafe { std::env::remove_var("PHOTONAV_MAX_FILE_BYTES") };
    assert!(
        e.contains("/dev/zero") && e.contains("PHOTONAV_MAX_FILE_BYTES"),
        "{e}"
    );
}

#[test]
fn obs_history_is_bounded_and_must_match_fc1() {
    let f = Files::new();
    for (v, want) in [
        ("100000", "PHOTONAV_MAX_OBS_HISTORY"),
        ("-1", "`obs_history`"),
        ("two", "`obs_history`"),
    ] {
        let e = f.meta_err("obs_history", v);
        assert!(e.contains("m.safetensors") && e.contains(want), "{v}: {e}");
    }
    // One earlier scan means fc1 reads 44 values; the default Actor's fc1 reads 24.
    let e = f.meta_err("obs_history", "1");
    assert!(e.contains("fc1.weight") && e.contains("44"), "{e}");
}
