//! One module per subcommand: each has an `Args` struct (clap) and a `run` function.

pub mod ablate;
pub mod act;
pub mod bench;
pub mod energy;
pub mod eval;
pub mod laser;
pub mod render;
pub mod run;
pub mod sim;
pub mod train;

/// Co-inference of `model` on task1 and task2 (JSON per task), or `null` until the
/// `coinfer` crate lands.
pub fn coinfer_stage(
    _model: &std::path::Path,
    _dir: &std::path::Path,
) -> anyhow::Result<serde_json::Value> {
    Ok(serde_json::Value::Null)
}
