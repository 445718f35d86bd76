//! `metrics.csv` of a training run: one row per evaluation epoch.

use anyhow::{Context, Result, bail};
use std::path::Path;
use td3::{EpochMetrics, METRICS_COLUMNS};

/// Renders rows as CSV with the standard header.
pub fn to_csv(rows: &[EpochMetrics]) -> String {
    let mut s = METRICS_COLUMNS.join(",");
    s.push('\n');
    for r in rows {
        let v: Vec<String> = r.values().iter().map(|x| format!("{x}")).collect();
        s.push_str(&v.join(","));
        s.push('\n');
    }
    s
}

/// Reads a `metrics.csv`; errors name the file, line and column.
pub fn read(path: &Path) -> Result<Vec<EpochMetrics>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((_, header)) = lines.next() else {
        bail!(
            "{}: empty file (expected a header line: {})",
            path.display(),
            METRICS_COLUMNS.join(",")
        );
    };
    let cols: Vec<&str> = header.split(',').map(str::trim).collect();
    let index = |name: &str| cols.iter().position(|c| *c == name);
    let required = ["epoch", "env_steps", "avg_reward", "success_rate"];
    for r in required {
        if index(r).is_none() {
            bail!(
                "{}: line 1: missing column `{r}` (header: {header})",
                path.display()
            );
        }
    }
    let mut rows = Vec::new();
    for (i, line) in lines {
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        if cells.len() != cols.len() {
            bail!(
                "{}: line {}: {} values, the header has {}",
                path.display(),
                i + 1,
                cells.len(),
                cols.len()
            );
        }
        let get = |name: &str| -> Result<f64> {
            match index(name) {
                None => Ok(0.0),
                Some(j) => cells[j]
                    .parse::<f64>()
                    .ok()
                    .filter(|v| !v.is_nan() || name != "epoch")
                    .with_context(|| {
                        format!(
                            "{}: line {}: column `{name}`: {:?} is not a number",
                            path.display(),
                            i + 1,
                            cells[j]
                        )
                    }),
            }
        };
        rows.push(EpochMetrics {
            epoch: get("epoch")? as u64,
            env_steps: get("env_steps")? as u64,
            avg_reward: get("avg_reward")?,
            success_rate: get("success_rate")?,
            collision_rate: get("collision_rate")?,
            timeout_rate: get("timeout_rate")?,
            critic_loss: get("critic_loss")?,
            actor_loss: get("actor_loss")?,
            mean_q: get("mean_q")?,
            wall_s: get("wall_s")?,
            goal_radius: get("goal_radius")?,
            train_success_rate: get("train_success_rate")?,
            firing_l1: get("firing_l1")?,
            firing_l2: get("firing_l2")?,
        });
    }
    Ok(rows)
}
