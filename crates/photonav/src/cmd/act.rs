//! `photonav act`: the spiking Actor on recorded observations — what a lab feeds its
//! hardware, and how other tools check our Actor.
//!
//! Output with `--json`, one object per CSV row:
//! `{"action":[a0,a1],"layer2_current":[…],"layer2_spikes":[…]}`; the layer-2 arrays hold
//! `T × H2` values, time-major (exactly H2 when T = 1), spikes as 0/1.

use anyhow::{Context, Result};
use snn::SpikingActor;
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `photonav act`.
#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct ActArgs {
    /// Actor model file (safetensors, as written by `photonav train`).
    #[arg(long)]
    pub model: PathBuf,
    /// Observations: CSV with 24 raw values per row (LiDAR ×20 m, goal distance m, heading
    /// rad, v, ω; then 20 sectors per earlier scan for a model trained with
    /// `obs_history`), header line optional.
    #[arg(long)]
    pub obs: PathBuf,
    /// Print JSON only: one object per observation row.
    #[arg(long)]
    pub json: bool,
}

/// Runs `photonav act`.
pub fn run(args: &ActArgs) -> Result<()> {
    // The batch-1 path (same numbers as `SpikingActor::act_with_taps`).
    let actor = SpikingActor::load(&args.model)?;
    let width = actor.config.obs_dim();
    let mut actor = actor.inference();
    let text = limits::read_to_string(&args.obs)
        .with_context(|| format!("cannot read {}", args.obs.display()))?;
    let rows = lab::input_csv::parse_obs_csv(&text, &args.obs, width)?;
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    if !args.json {
        writeln!(
            out,
            "{:>5} {:>9} {:>9} {:>14}",
            "row", "a0", "a1", "layer2 spikes"
        )?;
    }
    for (i, obs) in rows.iter().enumerate() {
        let taps = actor.act_with_taps(obs);
        if args.json {
            let spikes: Vec<u8> = taps
                .layer2_spikes
                .iter()
                .map(|&s| u8::from(s > 0.5))
                .collect();
            let line = serde_json::json!({
                "action": taps.action,
                "layer2_current": taps.layer2_current,
                "layer2_spikes": spikes,
            });
            writeln!(out, "{line}")?;
        } else {
            let fired = taps.layer2_spikes.iter().filter(|&&s| s > 0.5).count();
            writeln!(
                out,
                "{:>5} {:>9.4} {:>9.4} {:>8}/{}",
                i + 1,
                taps.action[0],
                taps.action[1],
                fired,
                taps.layer2_spikes.len()
            )?;
        }
    }
    out.flush()?;
    Ok(())
}
