//! One module per subcommand: each has an `Args` struct (clap) and a `run` function.

pub mod ablate;
pub mod act;
pub mod bench;
pub mod coinfer;
pub mod energy;
pub mod eval;
pub mod laser;
pub mod render;
pub mod report;
pub mod run;
pub mod sim;
pub mod train;

/// Noiseless co-inference of `model` on task1 and task2 into `dir/coinfer-taskN/`: the
/// score of each task plus the figure stems for the report.
pub fn coinfer_stage(
    model: &std::path::Path,
    dir: &std::path::Path,
) -> anyhow::Result<serde_json::Value> {
    let mut out = serde_json::Map::new();
    for task in ["task1", "task2"] {
        let sub = format!("coinfer-{task}");
        let full = coinfer::offline_quiet(model, task, &dir.join(&sub))?;
        let mut score = full["score"].clone();
        let figures: Vec<String> = std::fs::read_dir(dir.join(&sub))?
            .filter_map(|e| e.ok())
            .filter_map(|e| e.file_name().to_str().map(String::from))
            .filter_map(|f| f.strip_suffix(".svg").map(|stem| format!("{sub}/{stem}")))
            .collect();
        let mut figures = figures;
        figures.sort();
        score["figures"] = serde_json::json!(figures);
        score["near_threshold"] = full["near_threshold"].clone();
        out.insert(task.to_string(), score);
    }
    Ok(serde_json::Value::Object(out))
}
