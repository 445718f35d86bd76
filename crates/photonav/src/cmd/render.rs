//! `photonav render`.

/// Arguments of `photonav render`.
#[derive(clap::Args)]
pub struct RenderArgs {}

/// Runs `photonav render`.
pub fn run(_args: &RenderArgs) -> anyhow::Result<()> {
    anyhow::bail!("not yet implemented")
}
