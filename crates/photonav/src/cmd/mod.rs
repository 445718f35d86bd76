//! One module per subcommand: each has an `Args` struct (clap) and a `run` function that
//! turns the arguments into `lab` options, runs the experiment and prints its result.
//! Commands do not call each other; what two of them share lives in `lab`.

pub mod ablate;
pub mod act;
pub mod bench;
pub mod coinfer;
pub mod energy;
pub mod eval;
pub mod laser;
pub mod margin_fit;
pub mod render;
pub mod report;
pub mod ros;
pub mod run;
pub mod sim;
pub mod train;
pub mod worlds;

/// A spinner with a message and the elapsed time (one per stage of a long command).
pub fn spinner(name: &str) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new_spinner();
    bar.set_style(
        indicatif::ProgressStyle::with_template("{spinner} {msg} {elapsed}")
            .expect("valid template"),
    );
    bar.set_message(name.to_string());
    bar.enable_steady_tick(std::time::Duration::from_millis(120));
    bar
}

/// A bar of `total` items with a label, hidden when `quiet` (JSON output, logs).
pub fn counter(total: u64, label: &str, quiet: bool) -> indicatif::ProgressBar {
    if quiet {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(total);
    bar.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{{bar:30}} {{pos}}/{{len}} {label}  {{elapsed}}"
        ))
        .expect("valid template"),
    );
    bar
}

/// Parses `n` comma-separated numbers for flag `name` (`--start x,y,yaw`, `--goal x,y`).
pub fn parse_numbers<const N: usize>(name: &str, text: &str) -> anyhow::Result<[f64; N]> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != N {
        anyhow::bail!(
            "--{name} expects {N} comma-separated numbers, got {:?}",
            text
        );
    }
    let mut out = [0.0; N];
    for (o, p) in out.iter_mut().zip(&parts) {
        *o = p
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| {
                anyhow::anyhow!("--{name}: {p:?} is not a finite number (in {text:?})")
            })?;
    }
    Ok(out)
}
