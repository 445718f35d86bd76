//! What `photonav` does with no arguments.

/// Runs the default job.
pub fn run() -> anyhow::Result<()> {
    anyhow::bail!("not yet implemented")
}
