//! `lab`: the paper's experiments as functions — plain option structs in, typed results
//! out, run folders on disk — for the `photonav` binary (which only parses arguments, shows
//! progress and prints) and for anyone scripting an experiment.
//!
//! | module | experiment |
//! |---|---|
//! | [`run`] | the whole paper with one model: evaluation, co-inference, energy, report |
//! | [`train`] | a TD3 training run into a run folder, resumable |
//! | [`eval`] | a model (or the goal seeker, or the laser in the loop) on random episodes |
//! | [`suite`] | benchmark suites of fixed tasks: success, time, path length, BARN score |
//! | [`worlds`] | generated benchmark worlds (BARN-style clutter) written as scenario files |
//! | [`coinfer`] | co-inference on the laser array, noise sweeps, lab export |
//! | [`margin`] | a hardware-aware layer 2 by a margin fit, without retraining |
//! | [`laser`] | the laser neuron's demo figures and speed workload |
//! | [`input_csv`] | observation and action rows from CSV files (`photonav act`, `sim`) |
//! | [`bench`] | `photonav bench`: machine, speed figures, GEMM limit, Python baselines, ratios |
//! | [`ablation`] | grids of settings × seeds, run here or on Slurm, aggregated |
//! | [`report`] | `report.md` / `report.html`: sections, figures, provenance |
//! | [`regenerate`] | the report of any run folder again, from its files |
//! | [`figures`] | every figure, PNG + SVG, with plotters |
//!
//! Nothing here parses a command line, draws a progress bar or installs a signal handler:
//! long experiments report progress through a callback and stop when a flag is set.

pub mod ablation;
pub mod bench;
pub mod coinfer;
pub mod eval;
pub mod figures;
pub mod input_csv;
pub mod laser;
pub mod margin;
pub mod metrics_csv;
pub mod regenerate;
pub mod report;
pub mod run;
pub mod runs;
pub mod suite;
pub mod train;
pub mod worlds;

/// Pretty JSON with the keys of every object sorted (the layout our `summary.json` files
/// have always had, whatever the field order of the struct).
pub fn to_sorted_json_pretty(value: &impl serde::Serialize) -> anyhow::Result<String> {
    Ok(serde_json::to_string_pretty(&serde_json::to_value(value)?)?)
}
