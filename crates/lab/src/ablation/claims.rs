//! Which of a paper's statements an ablation grid supports: bootstrap confidence intervals
//! over seeds, and a verdict per claim ("holds", "does not hold", "cannot be decided").
//!
//! A grid file states the claims it tests:
//!
//! ```toml
//! [[claim]]
//! text = "128×128 is the best hidden size"
//! best = "128x128-T1"                       # this setting beats each of `over`
//! over = ["100x100-T1", "256x256-T1", "512x512-T1"]
//!
//! [[claim]]
//! text = "The W ≥ 0 constraint costs nothing"
//! same = ["128x128-T1-constrained", "128x128-T1"]   # these two are equal ...
//! margin = 0.10                                      # ... to within this (success, fraction)
//! ```
//!
//! Intervals are percentile bootstraps over seeds: each setting's per-seed values are
//! resampled with replacement, [`RESAMPLES`] times from a fixed seed, so the same runs give
//! the same intervals. A difference between two settings resamples each on its own (the
//! settings' runs are independent).

use anyhow::{Result, bail};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Bootstrap resamples per interval.
pub const RESAMPLES: usize = 10_000;
/// Coverage of the intervals.
pub const LEVEL: f64 = 0.95;
/// Fewest seeds per setting for an interval. With two, a resample's mean takes only three
/// values and the percentile "interval" is the range of the two seeds, a statement about
/// nothing but those two runs; so a claim stays undecided until every setting it compares
/// has three.
pub const MIN_SEEDS: usize = 3;
/// Seed of the resampling (any fixed value: the intervals must repeat).
const BOOTSTRAP_SEED: u64 = 0x0b00_7575;

/// A closed interval `[lo, hi]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Interval {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

/// The `q`-quantile of sorted `v` (linear between order statistics).
fn quantile(v: &[f64], q: f64) -> f64 {
    let x = q * (v.len() - 1) as f64;
    let (i, f) = (x.floor() as usize, x - x.floor());
    if i + 1 < v.len() {
        v[i] + f * (v[i + 1] - v[i])
    } else {
        v[i]
    }
}

fn resampled_mean(values: &[f64], rng: &mut ChaCha8Rng) -> f64 {
    let n = values.len();
    (0..n).map(|_| values[rng.random_range(0..n)]).sum::<f64>() / n as f64
}

fn percentile_interval(mut stats: Vec<f64>) -> Interval {
    stats.sort_by(f64::total_cmp);
    let tail = (1.0 - LEVEL) / 2.0;
    Interval {
        lo: quantile(&stats, tail),
        hi: quantile(&stats, 1.0 - tail),
    }
}

/// The 95% percentile-bootstrap interval of the mean of `values` (one per seed); `None`
/// with fewer than [`MIN_SEEDS`] values or any non-finite one.
pub fn mean_interval(values: &[f64]) -> Option<Interval> {
    if values.len() < MIN_SEEDS || !values.iter().all(|v| v.is_finite()) {
        return None;
    }
    let rng = &mut ChaCha8Rng::seed_from_u64(BOOTSTRAP_SEED);
    Some(percentile_interval(
        (0..RESAMPLES)
            .map(|_| resampled_mean(values, rng))
            .collect(),
    ))
}

/// The 95% bootstrap interval of `mean(a) − mean(b)`, each resampled on its own; `None`
/// unless both have at least [`MIN_SEEDS`] finite values.
pub fn difference_interval(a: &[f64], b: &[f64]) -> Option<Interval> {
    let ok = |v: &[f64]| v.len() >= MIN_SEEDS && v.iter().all(|x| x.is_finite());
    if !ok(a) || !ok(b) {
        return None;
    }
    let rng = &mut ChaCha8Rng::seed_from_u64(BOOTSTRAP_SEED);
    Some(percentile_interval(
        (0..RESAMPLES)
            .map(|_| resampled_mean(a, rng) - resampled_mean(b, rng))
            .collect(),
    ))
}

/// A statement of the paper to test, as written in the grid file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Claim {
    /// The statement, as the report prints it.
    pub text: String,
    /// "`best` beats every setting of `over`".
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub best: Option<String>,
    /// The settings `best` should beat.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub over: Vec<String>,
    /// "These two settings are equal to within `margin`".
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub same: Vec<String>,
    /// The largest difference (success as a fraction) still counted as equal.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub margin: Option<f64>,
}

impl Claim {
    /// Checks the claim's shape and that it names only settings of the grid.
    pub fn validate(&self, settings: &[&str]) -> Result<()> {
        let known = |n: &String| -> Result<()> {
            if settings.contains(&n.as_str()) {
                Ok(())
            } else {
                bail!(
                    "claim \"{}\": no setting named `{n}` (settings: {})",
                    self.text,
                    settings.join(", ")
                )
            }
        };
        match (&self.best, self.same.len()) {
            (Some(b), 0) if !self.over.is_empty() && self.margin.is_none() => {
                known(b)?;
                self.over.iter().try_for_each(known)
            }
            (None, 2) if self.over.is_empty() => {
                self.same.iter().try_for_each(known)?;
                match self.margin {
                    Some(m) if m.is_finite() && m > 0.0 && m < 1.0 => Ok(()),
                    m => bail!(
                        "claim \"{}\": `margin` must be a fraction in (0, 1) (got {m:?})",
                        self.text
                    ),
                }
            }
            _ => bail!(
                "claim \"{}\": give either `best` and a non-empty `over`, or `same` with two \
                 settings and a `margin`",
                self.text
            ),
        }
    }
}

/// What the intervals say about a claim.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Every interval is on the claim's side.
    Holds,
    /// An interval is on the other side.
    DoesNotHold,
    /// An interval straddles the line (or too few seeds for one).
    CannotBeDecided,
}

impl Verdict {
    /// The words of the report.
    pub fn words(self) -> &'static str {
        match self {
            Verdict::Holds => "holds",
            Verdict::DoesNotHold => "does not hold",
            Verdict::CannotBeDecided => "cannot be decided at this budget",
        }
    }
}

/// One comparison inside a claim: `a − b` and its interval.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Comparison {
    /// The first setting.
    pub a: String,
    /// The second setting.
    pub b: String,
    /// `mean(a) − mean(b)`.
    pub difference: f64,
    /// Its 95% bootstrap interval (`None`: fewer than two seeds on a side).
    pub interval: Option<Interval>,
}

/// A claim judged on one metric.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Judgement {
    /// The verdict.
    pub verdict: Verdict,
    /// The comparisons behind it.
    pub comparisons: Vec<Comparison>,
}

/// Judges `claim` with `values(setting)`, the per-seed values of a setting (e.g. each seed's
/// last-20% success); `None` for a setting without seeds.
pub fn judge<'a>(claim: &Claim, values: impl Fn(&str) -> Option<&'a [f64]>) -> Judgement {
    let compare = |a: &str, b: &str| -> Comparison {
        let (va, vb) = (values(a).unwrap_or(&[]), values(b).unwrap_or(&[]));
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        Comparison {
            a: a.to_string(),
            b: b.to_string(),
            difference: mean(va) - mean(vb),
            interval: difference_interval(va, vb),
        }
    };
    if let Some(best) = &claim.best {
        let comparisons: Vec<Comparison> = claim.over.iter().map(|o| compare(best, o)).collect();
        let verdict = if comparisons
            .iter()
            .any(|c| c.interval.is_some_and(|i| i.hi < 0.0))
        {
            Verdict::DoesNotHold
        } else if comparisons
            .iter()
            .all(|c| c.interval.is_some_and(|i| i.lo > 0.0))
        {
            Verdict::Holds
        } else {
            Verdict::CannotBeDecided
        };
        return Judgement {
            verdict,
            comparisons,
        };
    }
    let c = compare(&claim.same[0], &claim.same[1]);
    let margin = claim.margin.unwrap_or(0.0);
    let verdict = match c.interval {
        None => Verdict::CannotBeDecided,
        Some(i) if i.lo > 0.0 || i.hi < 0.0 => Verdict::DoesNotHold,
        Some(i) if i.lo >= -margin && i.hi <= margin => Verdict::Holds,
        Some(_) => Verdict::CannotBeDecided,
    };
    Judgement {
        verdict,
        comparisons: vec![c],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn intervals_bracket_the_mean_and_shrink_with_agreement() {
        // Identical seeds: every resample has the same mean.
        let i = mean_interval(&[0.5, 0.5, 0.5]).unwrap();
        assert_eq!((i.lo, i.hi), (0.5, 0.5));
        // Two values 0 and 1: a resample's mean is 0, 0.5 or 1 with probability ¼, ½, ¼, so
        // the 2.5% and 97.5% quantiles would be the two seeds themselves: no interval.
        assert_eq!(mean_interval(&[0.0, 1.0]), None);
        // Three values 0, 0, 1: a resample's mean is 0 with probability (2/3)³ = 8/27 > 2.5%
        // and 1 with (1/3)³ = 1/27 > 2.5%, so the quantiles are 0 and 1.
        let i = mean_interval(&[0.0, 0.0, 1.0]).unwrap();
        assert_eq!((i.lo, i.hi), (0.0, 1.0));
        let wide = mean_interval(&[0.5, 0.9, 0.7, 0.6, 0.8]).unwrap();
        assert!(wide.lo < 0.7 && wide.hi > 0.7 && wide.lo >= 0.5 && wide.hi <= 0.9);
        assert_eq!(
            mean_interval(&[0.5, 0.9, 0.7, 0.6, 0.8]),
            Some(wide),
            "repeats"
        );
        assert_eq!(mean_interval(&[0.5]), None);
        assert_eq!(mean_interval(&[0.5, f64::NAN]), None);
        let d = difference_interval(&[0.75, 0.75, 0.75], &[0.5, 0.5, 0.5]).unwrap();
        assert_eq!((d.lo, d.hi), (0.25, 0.25));
        assert_eq!(difference_interval(&[0.75, 0.75], &[0.5, 0.5, 0.5]), None);
        assert_eq!(quantile(&[1.0, 2.0, 3.0], 0.25), 1.5);
    }

    fn table<'a>(rows: &'a [(&'a str, Vec<f64>)]) -> impl Fn(&str) -> Option<&'a [f64]> {
        move |name| {
            rows.iter()
                .find(|(n, _)| *n == name)
                .map(|(_, v)| v.as_slice())
        }
    }

    #[test]
    fn best_of_claims_hold_fail_or_stay_open() {
        let claim = Claim {
            text: "A is best".into(),
            best: Some("A".into()),
            over: vec!["B".into(), "C".into()],
            same: vec![],
            margin: None,
        };
        let clear = [
            ("A", vec![0.9, 0.92, 0.91]),
            ("B", vec![0.5, 0.55, 0.52]),
            ("C", vec![0.7, 0.72, 0.71]),
        ];
        assert_eq!(judge(&claim, table(&clear)).verdict, Verdict::Holds);
        let beaten = [
            ("A", vec![0.5, 0.52, 0.51]),
            ("B", vec![0.9, 0.92, 0.91]),
            ("C", vec![0.2, 0.21, 0.22]),
        ];
        let j = judge(&claim, table(&beaten));
        assert_eq!(j.verdict, Verdict::DoesNotHold);
        assert!((j.comparisons[0].difference + 0.4).abs() < 1e-12);
        let noisy = [
            ("A", vec![0.9, 0.3, 0.6]),
            ("B", vec![0.5, 0.8, 0.4]),
            ("C", vec![0.1, 0.15, 0.12]),
        ];
        assert_eq!(
            judge(&claim, table(&noisy)).verdict,
            Verdict::CannotBeDecided
        );
        // A setting with no finished seed leaves the claim open.
        let missing = [("A", vec![0.9, 0.92]), ("B", vec![0.1, 0.1])];
        assert_eq!(
            judge(&claim, table(&missing)).verdict,
            Verdict::CannotBeDecided
        );
    }

    #[test]
    fn equality_claims_need_the_interval_inside_the_margin() {
        let claim = Claim {
            text: "A equals B".into(),
            best: None,
            over: vec![],
            same: vec!["A".into(), "B".into()],
            margin: Some(0.05),
        };
        let equal = [("A", vec![0.80, 0.82, 0.81]), ("B", vec![0.81, 0.80, 0.82])];
        assert_eq!(judge(&claim, table(&equal)).verdict, Verdict::Holds);
        let apart = [("A", vec![0.60, 0.62, 0.61]), ("B", vec![0.81, 0.80, 0.82])];
        assert_eq!(judge(&claim, table(&apart)).verdict, Verdict::DoesNotHold);
        let vague = [("A", vec![0.5, 0.9, 0.7]), ("B", vec![0.6, 0.95, 0.75])];
        assert_eq!(
            judge(&claim, table(&vague)).verdict,
            Verdict::CannotBeDecided
        );
    }

    #[test]
    fn malformed_claims_are_named() {
        let names = ["A", "B"];
        let mut c = Claim {
            text: "t".into(),
            best: Some("A".into()),
            over: vec!["Z".into()],
            same: vec![],
            margin: None,
        };
        let e = c.validate(&names).unwrap_err().to_string();
        assert!(e.contains("`Z`") && e.contains("A, B"), "{e}");
        c.over.clear();
        assert!(
            c.validate(&names)
                .unwrap_err()
                .to_string()
                .contains("either")
        );
        let s = Claim {
            text: "t".into(),
            best: None,
            over: vec![],
            same: vec!["A".into(), "B".into()],
            margin: Some(1.5),
        };
        assert!(
            s.validate(&names)
                .unwrap_err()
                .to_string()
                .contains("margin")
        );
        assert!(
            Claim {
                margin: Some(0.1),
                ..s
            }
            .validate(&names)
            .is_ok()
        );
    }
}
