//! `photonav sim`.

/// Arguments of `photonav sim`.
#[derive(clap::Args)]
pub struct SimArgs {}

/// Runs `photonav sim`.
pub fn run(_args: &SimArgs) -> anyhow::Result<()> {
    anyhow::bail!("not yet implemented")
}
