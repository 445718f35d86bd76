//! Bringing a run folder back to one consistent epoch before `--resume` continues it.
//!
//! An epoch is saved in this order, each file through a temporary file, fsync, rename and
//! an fsync of the folder:
//!
//! 1. `checkpoint.safetensors`: weights, optimizer state and the epoch's metrics row. This is
//!    the commit point: once it is renamed into place the epoch is saved.
//! 2. `model.safetensors`: the Actor alone (a copy of what 1 holds).
//! 3. `best.safetensors`, when no earlier epoch did better (also from 1).
//! 4. `metrics.csv`: every row so far (its last row is also in 1).
//!
//! A kill at any point therefore leaves a checkpoint at epoch E and `metrics.csv` at epoch E
//! or E − 1; [`reconcile`] appends the missing row from the checkpoint. Folders written before
//! this order (metrics first) could hold metrics one epoch *ahead* of the checkpoint; those
//! rows are dropped, because the weights that produced them are gone. Either repair is
//! reported so the caller can say so.

use crate::train::EpochMetrics;
use std::fmt;
use std::path::{Path, PathBuf};

/// What the checkpoint file of a run folder says about its epoch.
#[derive(Clone, Debug, PartialEq)]
pub enum CheckpointState {
    /// No checkpoint file: nothing was committed.
    Missing,
    /// A checkpoint from before epoch rows were stored in it.
    Legacy,
    /// A checkpoint that commits this epoch row.
    At(EpochMetrics),
}

/// How [`reconcile`] made the folder consistent.
#[derive(Clone, Debug, PartialEq)]
pub enum Repair {
    /// Metrics and checkpoint already agreed.
    Consistent,
    /// No checkpoint: the run starts again from step 0, dropping this many metrics rows.
    Fresh {
        /// Rows of `metrics.csv` that no checkpoint backs.
        dropped_rows: usize,
    },
    /// `metrics.csv` was one epoch behind the checkpoint; the checkpoint's row was appended.
    RolledForward {
        /// The epoch restored.
        epoch: u64,
    },
    /// `metrics.csv` ran ahead of the checkpoint; its rows after the checkpoint were dropped.
    RolledBack {
        /// The last epoch in `metrics.csv`.
        from: u64,
        /// The checkpoint's epoch, where the run continues.
        to: u64,
    },
    /// `metrics.csv` ends more than one epoch before the checkpoint (it was replaced or cut
    /// by hand): the run continues after the metrics' last epoch with the checkpoint's newer
    /// weights, running the missing epochs again.
    Behind {
        /// The last epoch in `metrics.csv`.
        metrics: u64,
        /// The checkpoint's epoch.
        checkpoint: u64,
    },
    /// A checkpoint without its epoch row: `metrics.csv` is trusted as it is.
    Legacy,
}

impl fmt::Display for Repair {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Repair::Consistent => write!(f, "checkpoint and metrics agree"),
            Repair::Fresh { dropped_rows: 0 } => {
                write!(f, "no checkpoint yet: starting the run from step 0")
            }
            Repair::Fresh { dropped_rows } => write!(
                f,
                "no checkpoint: dropped {dropped_rows} metrics row(s) no checkpoint backs, \
                 starting the run from step 0"
            ),
            Repair::RolledForward { epoch } => write!(
                f,
                "metrics.csv was one epoch behind the checkpoint: restored epoch {epoch}'s row \
                 from the checkpoint"
            ),
            Repair::RolledBack { from, to } => write!(
                f,
                "metrics.csv ran ahead of the checkpoint (epoch {from} vs {to}): rolled back to \
                 epoch {to}, the last consistent one"
            ),
            Repair::Behind {
                metrics,
                checkpoint,
            } => write!(
                f,
                "metrics.csv ends at epoch {metrics} but the checkpoint is at epoch {checkpoint}: \
                 continuing after epoch {metrics} with the checkpoint's newer weights (epochs \
                 {}–{checkpoint} run again)",
                metrics + 1
            ),
            Repair::Legacy => write!(
                f,
                "checkpoint from an older photonav (no epoch row): trusting metrics.csv as it is"
            ),
        }
    }
}

/// A folder that cannot be brought to a consistent epoch.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct ResumeError(String);

/// The metrics rows to continue from, given what `metrics.csv` holds and what the checkpoint
/// commits (see the module docs for the cases). Rows must number epochs 1, 2, 3, ….
pub fn reconcile(
    mut rows: Vec<EpochMetrics>,
    checkpoint: &CheckpointState,
) -> Result<(Vec<EpochMetrics>, Repair), ResumeError> {
    if let Some((i, r)) = rows
        .iter()
        .enumerate()
        .find(|(i, r)| r.epoch != *i as u64 + 1)
    {
        return Err(ResumeError(format!(
            "metrics.csv: row {} has epoch {}, expected {} (rows must number epochs 1, 2, 3, …)",
            i + 1,
            r.epoch,
            i + 1
        )));
    }
    let n = rows.len() as u64;
    let row = match checkpoint {
        CheckpointState::Missing => {
            let dropped_rows = rows.len();
            return Ok((Vec::new(), Repair::Fresh { dropped_rows }));
        }
        CheckpointState::Legacy => return Ok((rows, Repair::Legacy)),
        CheckpointState::At(row) => row,
    };
    let e = row.epoch;
    let agrees = |rows: &[EpochMetrics]| {
        let last = &rows[rows.len() - 1];
        if last.env_steps == row.env_steps {
            Ok(())
        } else {
            Err(ResumeError(format!(
                "metrics.csv epoch {e} is at {} env steps, the checkpoint's at {}: not the same run?",
                last.env_steps, row.env_steps
            )))
        }
    };
    if e == 0 {
        return Err(ResumeError(
            "the checkpoint's epoch row says epoch 0".into(),
        ));
    }
    if n == e {
        agrees(&rows)?;
        Ok((rows, Repair::Consistent))
    } else if n + 1 == e {
        rows.push(row.clone());
        Ok((rows, Repair::RolledForward { epoch: e }))
    } else if n > e {
        rows.truncate(e as usize);
        agrees(&rows)?;
        Ok((rows, Repair::RolledBack { from: n, to: e }))
    } else if n > 0 {
        Ok((
            rows,
            Repair::Behind {
                metrics: n,
                checkpoint: e,
            },
        ))
    } else {
        // No row to continue after: the run can only start again.
        Ok((Vec::new(), Repair::Fresh { dropped_rows: 0 }))
    }
}

/// Removes the temporary files an interrupted save left in `dir` beside the `files` a run
/// folder saves, and returns their paths: `.NAME.XXXXXX` (runfs / tempfile), `NAME.PID.tmp`
/// (earlier photonav) and tempfile's default `.tmpXXXXXX`. Call it only while owning the
/// folder (see `runfs::RunLock`): a live writer's temporary file looks the same.
pub fn remove_stale_temps(dir: &Path, files: &[&str]) -> std::io::Result<Vec<PathBuf>> {
    let mut removed = Vec::new();
    for entry in std::fs::read_dir(dir)? {
        let entry = entry?;
        let name = entry.file_name();
        let name = name.to_string_lossy();
        let temp = name.starts_with(".tmp")
            || files.iter().any(|f| {
                name.starts_with(&format!(".{f}."))
                    || (name.starts_with(&format!("{f}.")) && name.ends_with(".tmp"))
            });
        if temp && entry.file_type()?.is_file() {
            std::fs::remove_file(entry.path())?;
            removed.push(entry.path());
        }
    }
    removed.sort();
    Ok(removed)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(epoch: u64) -> EpochMetrics {
        EpochMetrics {
            epoch,
            env_steps: 100 * epoch,
            success_rate: 0.1 * epoch as f64,
            ..EpochMetrics::default()
        }
    }

    fn rows(n: u64) -> Vec<EpochMetrics> {
        (1..=n).map(row).collect()
    }

    #[test]
    fn agreeing_files_are_left_alone() {
        let (r, rep) = reconcile(rows(3), &CheckpointState::At(row(3))).unwrap();
        assert_eq!((r, rep), (rows(3), Repair::Consistent));
    }

    #[test]
    fn a_kill_after_the_checkpoint_restores_the_row_from_it() {
        let (r, rep) = reconcile(rows(2), &CheckpointState::At(row(3))).unwrap();
        assert_eq!((r, rep), (rows(3), Repair::RolledForward { epoch: 3 }));
        // The very first checkpoint: no metrics.csv yet.
        let (r, rep) = reconcile(Vec::new(), &CheckpointState::At(row(1))).unwrap();
        assert_eq!((r, rep), (rows(1), Repair::RolledForward { epoch: 1 }));
    }

    #[test]
    fn metrics_ahead_of_the_checkpoint_roll_back_and_say_so() {
        let (r, rep) = reconcile(rows(4), &CheckpointState::At(row(3))).unwrap();
        assert_eq!(r, rows(3));
        assert_eq!(rep, Repair::RolledBack { from: 4, to: 3 });
        assert!(rep.to_string().contains("rolled back to epoch 3"), "{rep}");
    }

    #[test]
    fn no_checkpoint_starts_over_and_counts_what_it_drops() {
        let (r, rep) = reconcile(rows(1), &CheckpointState::Missing).unwrap();
        assert!(r.is_empty());
        assert_eq!(rep, Repair::Fresh { dropped_rows: 1 });
        let (_, rep) = reconcile(Vec::new(), &CheckpointState::Missing).unwrap();
        assert_eq!(
            rep.to_string(),
            "no checkpoint yet: starting the run from step 0"
        );
    }

    #[test]
    fn metrics_cut_by_hand_continue_after_their_last_row_and_say_so() {
        let (r, rep) = reconcile(rows(1), &CheckpointState::At(row(3))).unwrap();
        assert_eq!(r, rows(1));
        assert_eq!(
            rep,
            Repair::Behind {
                metrics: 1,
                checkpoint: 3
            }
        );
        assert!(rep.to_string().contains("epochs 2–3 run again"), "{rep}");
    }

    #[test]
    fn gaps_and_foreign_rows_are_errors() {
        let mut other = row(2);
        other.env_steps = 7;
        let e = reconcile(rows(2), &CheckpointState::At(other)).unwrap_err();
        assert!(e.to_string().contains("not the same run"), "{e}");
        let mut bad = rows(3);
        bad[1].epoch = 5;
        assert!(reconcile(bad, &CheckpointState::Legacy).is_err());
    }

    #[test]
    fn stale_temps_are_removed_and_nothing_else() {
        let dir = tempfile::tempdir().unwrap();
        for name in [
            "metrics.csv.123.tmp",
            ".tmpAbC12",
            ".checkpoint.safetensors.x7Yq2",
            "metrics.csv",
            "config.toml",
            ".notes",
            "lock",
        ] {
            std::fs::write(dir.path().join(name), "x").unwrap();
        }
        let files = ["metrics.csv", "checkpoint.safetensors", "config.toml"];
        let removed = remove_stale_temps(dir.path(), &files).unwrap();
        let names: Vec<_> = removed
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        assert_eq!(
            names,
            [
                ".checkpoint.safetensors.x7Yq2",
                ".tmpAbC12",
                "metrics.csv.123.tmp"
            ]
        );
        for kept in ["metrics.csv", "config.toml", ".notes", "lock"] {
            assert!(dir.path().join(kept).exists(), "{kept}");
        }
    }
}
