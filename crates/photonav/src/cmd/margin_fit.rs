//! `photonav margin-fit`: a hardware-aware layer 2 without retraining ([`lab::margin`]).

use anyhow::Result;
use lab::margin::{MarginFitConfig, MarginFitOptions, margin_fit};
use std::path::PathBuf;

/// Arguments of `photonav margin-fit`.
#[derive(clap::Args)]
pub struct MarginFitArgs {
    /// The Actor to fit (safetensors, T = 1).
    #[arg(long, default_value = "models/spiking-td3-default.safetensors")]
    model: PathBuf,
    /// Settings (TOML: seed, episodes, heldout_episodes, action_noise, margin, steps, lr,
    /// anchor, quantize, [[mix]]); the built-in defaults when omitted. `quantize = k` puts fc2
    /// on multiples of V_th / (k + ½), so no current of any input lies within half a step.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Replaces the config's `seed`.
    #[arg(long)]
    seed: Option<u64>,
    /// Run folder to write: model.safetensors, config.toml, fit.json.
    #[arg(long)]
    out: PathBuf,
    /// Print fit.json and nothing else.
    #[arg(long)]
    json: bool,
}

/// Runs `photonav margin-fit`.
pub fn run(args: &MarginFitArgs) -> Result<()> {
    let mut config = match &args.config {
        Some(p) => MarginFitConfig::from_file(p)?,
        None => MarginFitConfig::default(),
    };
    if let Some(s) = args.seed {
        config.seed = s;
    }
    let steps = config.steps as u64;
    let bar = super::counter(steps, "fit steps", args.json);
    let spin = (!args.json).then(|| super::spinner("collecting states"));
    let summary = margin_fit(
        &MarginFitOptions {
            model: args.model.clone(),
            config,
            out: args.out.clone(),
        },
        |stage, step, loss| {
            if stage == "fit" {
                if let Some(s) = &spin {
                    s.finish_and_clear();
                }
                bar.set_position(step as u64);
                bar.set_message(format!("loss {loss:.3e}"));
            }
        },
    )?;
    bar.finish_and_clear();
    if args.json {
        println!("{}", lab::to_sorted_json_pretty(&summary)?);
        return Ok(());
    }
    let pct = |x: f64| 100.0 * x;
    let within = |band: &lab::margin::Band, edge: f32| {
        band.near
            .iter()
            .find(|n| (n.within - edge).abs() < 1e-6)
            .map_or(0.0, |n| n.rate)
    };
    println!(
        "margin fit of {} (margin {:.1}% of V_th) -> {}",
        summary.model,
        pct(f64::from(summary.margin)),
        args.out.join("model.safetensors").display()
    );
    println!(
        "| states | n | in band before / after | within 0.5% before / after | expected mismatches under `paper` before / after | states whose action changed | layer-2 firing before / after |"
    );
    println!("|---|---|---|---|---|---|---|");
    for (name, set) in [("fitted", &summary.fit), ("held out", &summary.heldout)] {
        println!(
            "| {name} | {} | {:.3}% / {:.3}% | {:.3}% / {:.3}% | {:.4}% / {:.4}% | {} ({:.2}%) | {:.1}% / {:.1}% |",
            set.states,
            pct(set.before.in_band_rate),
            pct(set.after.in_band_rate),
            pct(within(&set.before, 0.005)),
            pct(within(&set.after, 0.005)),
            pct(set.before.expected_mismatch_rate),
            pct(set.after.expected_mismatch_rate),
            set.after.states_changed,
            pct(set.after.states_changed as f64 / set.states.max(1) as f64),
            pct(set.before.firing),
            pct(set.after.firing),
        );
    }
    println!(
        "largest weight change {:.4}, mean fc2 weight {:.4} -> {:.4}; {:.1} s",
        summary.max_weight_change,
        summary.mean_weight_before,
        summary.mean_weight_after,
        summary.wall_s
    );
    Ok(())
}
