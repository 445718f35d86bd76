//! Full learner checkpoints for `--resume`: all six networks, both Adam states, the update
//! count and the update RNG position, in one safetensors file. (The replay buffer has a
//! file of its own, [`crate::ReplayBuffer::save`]; without it a resumed run refills it.)

use crate::agent::Td3;
use crate::critic::Critic;
use crate::train::{EpochMetrics, METRICS_COLUMNS};
use nn::tensorio::{self, Tensors};
use nn::{Param, TensorFile, TensorIoError};
use snn::SpikingActor;
use std::collections::BTreeMap;
use std::path::Path;

fn put<'a>(t: &mut Tensors, prefix: &str, names: &[&str], params: impl Iterator<Item = &'a Param>) {
    for (name, p) in names.iter().zip(params) {
        t.insert(
            format!("{prefix}.{name}"),
            (p.shape.clone(), p.value.clone()),
        );
    }
}

const ACTOR: [&str; 3] = ["fc1.weight", "fc2.weight", "fc3.weight"];
/// One Adam moment per tensor.
type Moments = Vec<Vec<f32>>;

const ADAMS: [&str; 3] = ["adam_actor", "adam_critic1", "adam_critic2"];
const CRITIC: [&str; 6] = [
    "l1.weight",
    "l1.bias",
    "l2.weight",
    "l2.bias",
    "l3.weight",
    "l3.bias",
];

fn take<'a>(
    f: &TensorFile,
    prefix: &str,
    names: &[&str],
    params: impl Iterator<Item = &'a mut Param>,
) -> Result<(), TensorIoError> {
    for (name, p) in names.iter().zip(params) {
        let v = f.tensor(&format!("{prefix}.{name}"), &p.shape)?;
        p.value.copy_from_slice(v);
    }
    Ok(())
}

fn put_adam(t: &mut Tensors, prefix: &str, state: (u64, &[Vec<f32>], &[Vec<f32>])) {
    for (i, (m, v)) in state.1.iter().zip(state.2).enumerate() {
        t.insert(format!("{prefix}.m.{i}"), (vec![m.len()], m.clone()));
        t.insert(format!("{prefix}.v.{i}"), (vec![v.len()], v.clone()));
    }
}

fn take_adam(
    f: &TensorFile,
    prefix: &str,
    lens: &[usize],
) -> Result<(Moments, Moments), TensorIoError> {
    let get = |k: &str, i: usize, n: usize| {
        f.tensor(&format!("{prefix}.{k}.{i}"), &[n])
            .map(<[f32]>::to_vec)
    };
    let m = lens
        .iter()
        .enumerate()
        .map(|(i, &n)| get("m", i, n))
        .collect::<Result<_, _>>()?;
    let v = lens
        .iter()
        .enumerate()
        .map(|(i, &n)| get("v", i, n))
        .collect::<Result<_, _>>()?;
    Ok((m, v))
}

/// Metadata key of the epoch row a checkpoint commits (the values of
/// [`EpochMetrics::values`], comma-separated, in [`METRICS_COLUMNS`] order).
pub const EPOCH_ROW_KEY: &str = "epoch_metrics";

/// The epoch row stored in the checkpoint at `path`: `None` for a checkpoint written before
/// rows were stored (or by [`Td3::save_checkpoint`]). Errors name the file.
pub fn read_epoch_row(path: &Path) -> Result<Option<EpochMetrics>, TensorIoError> {
    let f = TensorFile::load(path)?;
    epoch_row(&f)
}

fn epoch_row(f: &TensorFile) -> Result<Option<EpochMetrics>, TensorIoError> {
    let Some(text) = f.metadata.get(EPOCH_ROW_KEY) else {
        return Ok(None);
    };
    let values: Vec<f64> = text
        .split(',')
        .map(|v| v.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|e| f.bad_meta(EPOCH_ROW_KEY, &e.to_string()))?;
    let values: [f64; METRICS_COLUMNS.len()] = values.try_into().map_err(|v: Vec<f64>| {
        f.bad_meta(
            EPOCH_ROW_KEY,
            &format!("{} values, expected {}", v.len(), METRICS_COLUMNS.len()),
        )
    })?;
    Ok(Some(EpochMetrics::from_values(values)))
}

impl Td3 {
    /// Saves the whole learner state to `path` (atomically, fsynced) as the commit point of
    /// epoch `row`: the row travels inside the checkpoint, so `metrics.csv` can always be
    /// brought level with the weights on resume (see [`crate::resume`]).
    pub fn save_epoch_checkpoint(
        &self,
        path: &Path,
        row: &EpochMetrics,
    ) -> Result<(), TensorIoError> {
        let values: Vec<String> = row.values().iter().map(|v| format!("{v}")).collect();
        self.save_with(path, Some(values.join(",")))
    }

    /// Saves the whole learner state to `path` (atomically).
    pub fn save_checkpoint(&self, path: &Path) -> Result<(), TensorIoError> {
        self.save_with(path, None)
    }

    fn save_with(&self, path: &Path, row: Option<String>) -> Result<(), TensorIoError> {
        let mut t = Tensors::new();
        put(&mut t, "actor", &ACTOR, self.actor.params());
        put(&mut t, "actor_target", &ACTOR, self.actor_target.params());
        for (prefix, c) in [
            ("critic1", &self.critic1),
            ("critic2", &self.critic2),
            ("critic1_target", &self.critic1_target),
            ("critic2_target", &self.critic2_target),
        ] {
            put(&mut t, prefix, &CRITIC, c.params());
        }
        let opts = self.optimizers();
        for (name, opt) in ADAMS.iter().zip(opts) {
            put_adam(&mut t, name, opt.state());
        }
        let mut meta: BTreeMap<String, String> = self.actor.metadata();
        meta.insert("checkpoint".into(), "photonav-td3/1".into());
        meta.insert("updates".into(), self.updates().to_string());
        for (name, opt) in ADAMS.iter().zip(opts) {
            meta.insert(format!("{name}_steps"), opt.state().0.to_string());
        }
        meta.insert(
            "update_rng_word_pos".into(),
            self.rng_word_pos().to_string(),
        );
        if let Some(row) = row {
            meta.insert(EPOCH_ROW_KEY.into(), row);
        }
        tensorio::save(path, &t, &meta)
    }

    /// Restores a state saved by [`Td3::save_checkpoint`] into this learner, which must have
    /// been built from the same config (every tensor's shape is checked).
    pub fn load_checkpoint(&mut self, path: &Path) -> Result<(), TensorIoError> {
        let f = TensorFile::load(path)?;
        if f.meta("checkpoint")? != "photonav-td3/1" {
            return Err(f.bad_meta("checkpoint", "expected photonav-td3/1"));
        }
        // Actor run info must match what this learner was built with.
        let saved = SpikingActor::from_file(&f_actor_view(&f)?)?;
        if saved.config != self.actor.config {
            return Err(f.bad_meta(
                "T",
                "Actor settings in the checkpoint differ from the config",
            ));
        }
        take(&f, "actor", &ACTOR, self.actor.params_mut())?;
        take(&f, "actor_target", &ACTOR, self.actor_target.params_mut())?;
        let critics: [(&str, &mut Critic); 4] = [
            ("critic1", &mut self.critic1),
            ("critic2", &mut self.critic2),
            ("critic1_target", &mut self.critic1_target),
            ("critic2_target", &mut self.critic2_target),
        ];
        for (prefix, c) in critics {
            take(&f, prefix, &CRITIC, c.params_mut())?;
        }
        let lens: [Vec<usize>; 3] = [
            self.actor.params().map(Param::len).collect(),
            self.critic1.params().map(Param::len).collect(),
            self.critic2.params().map(Param::len).collect(),
        ];
        let mut states = Vec::new();
        for (name, lens) in ADAMS.iter().zip(&lens) {
            let (m, v) = take_adam(&f, name, lens)?;
            let steps: u64 = f.meta_parse(&format!("{name}_steps"))?;
            states.push((steps, m, v));
        }
        let updates: u64 = f.meta_parse("updates")?;
        let pos: u128 = f.meta_parse("update_rng_word_pos")?;
        for (opt, (steps, m, v)) in self.optimizers_mut().into_iter().zip(states) {
            let ok = opt.set_state(steps, m, v);
            assert!(
                ok,
                "Adam state lengths were checked against the tensor shapes"
            );
        }
        self.restore_counters(updates, pos);
        Ok(())
    }
}

/// The checkpoint's Actor tensors under their model-file names, with its metadata.
fn f_actor_view(f: &TensorFile) -> Result<TensorFile, TensorIoError> {
    let mut t = Tensors::new();
    for name in ACTOR {
        let key = format!("actor.{name}");
        let shape = f.shape(&key)?.to_vec();
        t.insert(
            name.to_string(),
            (shape.clone(), f.tensor(&key, &shape)?.to_vec()),
        );
    }
    let bytes = tensorio::to_bytes(&t, &f.metadata).map_err(|e| TensorIoError::Corrupt {
        path: f.path.clone(),
        reason: e.to_string(),
    })?;
    TensorFile::from_bytes(&f.path, &bytes)
}
