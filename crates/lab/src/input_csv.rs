//! Input rows from CSV files: observations for the Actor (`photonav act --obs`: the Actor's
//! raw values per row, 20 LiDAR sectors in m, goal distance in m, heading in rad, v, ω, then
//! 20 sectors per earlier scan of its observation history) and actions for the world
//! (`photonav sim --actions`: `a0,a1` per row).

use anyhow::{Context, Result, bail};
use std::path::Path;

/// Parses observation rows: `width` comma-separated finite numbers per line (24 for the
/// paper's Actor). Blank lines are skipped; a first line that is not all numbers is taken as
/// a header. Errors name the file and line.
pub fn parse_obs_csv(text: &str, path: &Path, width: usize) -> Result<Vec<Vec<f32>>> {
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
        if fields.len() != width {
            bail!(
                "{at}: expected {width} comma-separated values (the model's observation), found {}",
                fields.len()
            );
        }
        let mut row = vec![0.0; width];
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

/// Reads an action CSV: rows of `a0,a1`, an optional header, blank lines skipped.
pub fn read_actions(path: &Path) -> Result<Vec<[f64; 2]>> {
    let text = limits::read_to_string(path)
        .with_context(|| format!("cannot read action file {}", path.display()))?;
    let mut out = Vec::new();
    let mut first = true;
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    for record in reader.records() {
        let record = record.with_context(|| format!("{}: not CSV", path.display()))?;
        if record.iter().all(str::is_empty) {
            continue;
        }
        let nums: Option<Vec<f64>> = record.iter().map(|c| c.parse::<f64>().ok()).collect();
        let may_be_header = std::mem::replace(&mut first, false);
        match nums {
            // The Env would clamp an out-of-range action silently; a file that asks for
            // more than the robot can do is a mistake to report.
            Some(v) if v.len() == 2 && v.iter().all(|x| (-1.0..=1.0).contains(x)) => {
                out.push([v[0], v[1]])
            }
            Some(v) if v.len() == 2 && v.iter().all(|x| x.is_finite()) => bail!(
                "{}: line {}: actions must lie in [-1, 1], got {:?}",
                path.display(),
                record.position().map_or(0, csv::Position::line),
                record.iter().collect::<Vec<_>>().join(",")
            ),
            None if may_be_header => continue, // header row
            _ => bail!(
                "{}: line {}: expected two finite numbers `a0,a1`, got {:?}",
                path.display(),
                record.position().map_or(0, csv::Position::line),
                record.iter().collect::<Vec<_>>().join(",")
            ),
        }
    }
    if out.is_empty() {
        bail!(
            "{}: no actions (expected rows `a0,a1`, each in [-1, 1])",
            path.display()
        );
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use snn::OBS_DIM;

    fn row(v: f32) -> String {
        vec![v.to_string(); OBS_DIM].join(",")
    }

    #[test]
    fn header_optional_blank_lines_skipped() {
        let p = Path::new("o.csv");
        let header: Vec<String> = (0..OBS_DIM).map(|i| format!("x{i}")).collect();
        let text = format!("{}\n{}\n\n{}\n", header.join(","), row(1.5), row(-0.25));
        let rows = parse_obs_csv(&text, p, OBS_DIM).unwrap();
        assert_eq!(rows.len(), 2);
        assert_eq!((rows[0][0], rows[1][23]), (1.5, -0.25));
        assert_eq!(parse_obs_csv(&row(2.0), p, OBS_DIM).unwrap().len(), 1);
        // A model with one earlier scan reads 44 values: a 24-value row is an error.
        let e = parse_obs_csv(&row(2.0), p, 44).unwrap_err().to_string();
        assert!(e.contains("expected 44") && e.contains("found 24"), "{e}");
    }

    #[test]
    fn bad_rows_name_file_and_line() {
        let p = Path::new("obs.csv");
        let e = parse_obs_csv(&format!("{}\n1,2,3\n", row(1.0)), p, OBS_DIM)
            .unwrap_err()
            .to_string();
        assert!(e.contains("obs.csv:2") && e.contains("found 3"), "{e}");
        let mut bad = vec!["1".to_string(); OBS_DIM];
        bad[4] = "abc".into();
        let e = parse_obs_csv(&format!("{}\n{}\n", row(1.0), bad.join(",")), p, OBS_DIM)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("obs.csv:2") && e.contains("value 5") && e.contains("abc"),
            "{e}"
        );
        let e = parse_obs_csv("a,b\n\n", p, OBS_DIM)
            .unwrap_err()
            .to_string();
        assert!(e.contains("no observation rows"), "{e}");
    }

    #[test]
    fn actions_header_comments_and_range() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.csv");
        std::fs::write(&p, "a0,a1\n# a comment\n0.5,-1\n\n1,0.25\n").unwrap();
        assert_eq!(read_actions(&p).unwrap(), vec![[0.5, -1.0], [1.0, 0.25]]);
        std::fs::write(&p, "0.5,0.5\n1.5,0\n").unwrap();
        let e = read_actions(&p).unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("[-1, 1]"), "{e}");
        std::fs::write(&p, "0.5,0.5\n0.5\n").unwrap();
        let e = read_actions(&p).unwrap_err().to_string();
        assert!(
            e.contains("line 2") && e.contains("two finite numbers"),
            "{e}"
        );
    }
}
