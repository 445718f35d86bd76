//! `photonav bench`.

/// Arguments of `photonav bench`.
#[derive(clap::Args)]
pub struct BenchArgs {}

/// Runs `photonav bench`.
pub fn run(_args: &BenchArgs) -> anyhow::Result<()> {
    anyhow::bail!("not yet implemented")
}
