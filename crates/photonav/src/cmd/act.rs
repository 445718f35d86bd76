//! `photonav act`: the spiking Actor on recorded observations — what a lab feeds its
//! hardware, and how other tools check our Actor.
//!
//! Output with `--json`, one object per CSV row:
//! `{"action":[a0,a1],"layer2_current":[…],"layer2_spikes":[…]}`; the layer-2 arrays hold
//! `T × H2` values, time-major (exactly H2 when T = 1), spikes as 0/1.

use anyhow::{Context, Result, bail};
use snn::{OBS_DIM, SpikingActor};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Arguments of `photonav act`.
#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct ActArgs {
    /// Actor model file (safetensors, as written by `photonav train`).
    #[arg(long)]
    pub model: PathBuf,
    /// Observations: CSV with 24 raw values per row (LiDAR ×20 m, goal distance m, heading
    /// rad, v, ω), header line optional.
    #[arg(long)]
    pub obs: PathBuf,
    /// Print JSON only: one object per observation row.
    #[arg(long)]
    pub json: bool,
}

/// Runs `photonav act`.
pub fn run(args: &ActArgs) -> Result<()> {
    // The batch-1 path (same numbers as `SpikingActor::act_with_taps`).
    let mut actor = SpikingActor::load(&args.model)?.inference();
    let text = limits::read_to_string(&args.obs)
        .with_context(|| format!("cannot read {}", args.obs.display()))?;
    let rows = parse_obs_csv(&text, &args.obs)?;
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

/// Parses observation rows: 24 comma-separated finite numbers per line. Blank lines are
/// skipped; a first line that is not all numbers is taken as a header. Errors name the file
/// and line.
pub fn parse_obs_csv(text: &str, path: &Path) -> Result<Vec<[f32; OBS_DIM]>> {
    let mut rows = Vec::new();
    let mut first = true;
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    for record in reader.records() {
        let record = record.with_context(|| format!("{}: not CSV", path.display()))?;
        if record.iter().all(str::is_empty) {
            continue;
        }
        let fields: Vec<&str> = record.iter().collect();
        let values: Vec<Option<f32>> = fields.iter().map(|f| f.parse::<f32>().ok()).collect();
        let is_first = std::mem::replace(&mut first, false);
        if is_first && values.iter().any(Option::is_none) {
            continue; // header
        }
        let line = record.position().map_or(0, csv::Position::line);
        let at = format!("{}:{line}", path.display());
        if fields.len() != OBS_DIM {
            bail!(
                "{at}: expected {OBS_DIM} comma-separated values, found {}",
                fields.len()
            );
        }
        let mut row = [0.0; OBS_DIM];
        for (k, (v, f)) in values.iter().zip(&fields).enumerate() {
            match v {
                Some(x) if x.is_finite() => row[k] = *x,
                _ => bail!("{at}: value {} ({f:?}) is not a finite number", k + 1),
            }
        }
        rows.push(row);
    }
    if rows.is_empty() {
        bail!("{}: no observation rows", path.display());
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(v: f32) -> String {
        vec![v.to_string(); OBS_DIM].join(",")
    }

    #[test]
    fn header_optional_blank_lines_skipped() {
        let p = Path::new("o.csv");
        let header: Vec<String> = (0..OBS_DIM).map(|i| format!("x{i}")).collect();
        let text = format!("{}\n{}\n\n{}\n", header.join(","), row(1.5), row(-0.25));
        let rows = parse_obs_csv(&text, p).unwrap();
        assert_eq!(rows.len(), 2);
        assert_eq!((rows[0][0], rows[1][23]), (1.5, -0.25));
        assert_eq!(parse_obs_csv(&row(2.0), p).unwrap().len(), 1);
    }

    #[test]
    fn bad_rows_name_file_and_line() {
        let p = Path::new("obs.csv");
        let e = parse_obs_csv(&format!("{}\n1,2,3\n", row(1.0)), p)
            .unwrap_err()
            .to_string();
        assert!(e.contains("obs.csv:2") && e.contains("found 3"), "{e}");
        let mut bad = vec!["1".to_string(); OBS_DIM];
        bad[4] = "abc".into();
        let e = parse_obs_csv(&format!("{}\n{}\n", row(1.0), bad.join(",")), p)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("obs.csv:2") && e.contains("value 5") && e.contains("abc"),
            "{e}"
        );
        let e = parse_obs_csv("a,b\n\n", p).unwrap_err().to_string();
        assert!(e.contains("no observation rows"), "{e}");
    }
}
