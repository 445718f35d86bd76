//! What `photonav coinfer` and `photonav coinfer sweep` print: the studies as text lines or
//! one JSON object per line, so the binary only chooses between them.

use super::{CoinferStudy, SweepStudy, margin_label};
use serde_json::json;
use std::fmt::Write as _;

/// A co-inference study as the text report (counts, margin bins, energy, folder).
pub fn study_text(st: &CoinferStudy) -> String {
    let s = &st.score;
    let mut t = String::new();
    // Writing into a String cannot fail.
    let _ = writeln!(
        t,
        "{}: {} samples × {} channels = {} channel-samples; {} mismatches ({:.3}%): {} extra, {} missed",
        st.label,
        s.samples,
        s.channels,
        s.samples * s.channels,
        s.mismatches,
        100.0 * s.error_rate,
        s.false_positives,
        s.false_negatives
    );
    let _ = writeln!(
        t,
        "{} channel-samples within ±{:.1}% of V_th; noise {}{}",
        st.near_threshold,
        100.0 * st.margin,
        st.noise,
        if st.noise_is_none {
            " (the ideal array: a consistency check, not a lab prediction)"
        } else {
            ""
        }
    );
    let _ = writeln!(
        t,
        "layer 2 fires at {:.1}% of channel-samples; {} of {} channels at every sample",
        100.0 * st.layer2_firing,
        st.layer2_always_on_channels,
        s.channels
    );
    let _ = writeln!(t, "mismatches by |u − V_th| / V_th:");
    for b in &st.error_by_margin.bins {
        let _ = writeln!(
            t,
            "  {:>14}: {:5} of {:6}",
            margin_label(b.lo, b.hi),
            b.mismatches,
            b.samples
        );
    }
    let e = &st.energy;
    let _ = writeln!(
        t,
        "photonic {:.2} ps, {:.3} nJ per inference; CPU Actor {:.1} µs per inference",
        e.latency_ps, e.energy_nj_per_inference, e.cpu_us_per_inference
    );
    let _ = write!(t, "wrote {}", st.dir.display());
    t
}

/// A sweep as lines: one JSON object per point (`json`) or one text line per point, then
/// the levels that reach the paper's rates (and, as text, the folder).
pub fn sweep_lines(st: &SweepStudy, json: bool) -> Vec<String> {
    let mut out = Vec::new();
    for p in &st.points {
        let cal = if p.calibration == coinfer::Calibration::Shared {
            "shared"
        } else {
            "per-device"
        };
        out.push(match (&p.score, json) {
            (Ok(s), true) => {
                json!({"kind": p.kind, "value": p.value, "calibration": cal, "score": s})
                    .to_string()
            }
            (Err(e), true) => {
                json!({"kind": p.kind, "value": p.value, "calibration": cal, "error": e})
                    .to_string()
            }
            (Ok(s), false) => format!(
                "{:9} {:6} {:10}: {:5} mismatches, {:.3}%",
                p.kind,
                p.value,
                cal,
                s.mismatches,
                100.0 * s.error_rate
            ),
            (Err(e), false) => format!("{:9} {:6} {:10}: {e}", p.kind, p.value, cal),
        });
    }
    for p in &st.levels {
        out.push(match (&p.score, json) {
            (Ok(s), true) => json!({"kind": "level", "value": p.level, "noise": st.noise,
                "seeds": p.seeds, "score": s, "band_rel": p.band_rel,
                "error_by_margin": p.by_margin})
            .to_string(),
            (Err(e), true) => {
                json!({"kind": "level", "value": p.level, "noise": st.noise, "error": e})
                    .to_string()
            }
            (Ok(s), false) => format!(
                "level {:5} ({}): {:5} mismatches of {}, {:.4}% (firing band ±{:.3}% of the 50% point)",
                p.level,
                st.noise,
                s.mismatches,
                s.samples * s.channels,
                100.0 * s.error_rate,
                100.0 * p.band_rel
            ),
            (Err(e), false) => format!("level {:5}: {e}", p.level),
        });
    }
    for p in &st.paper {
        out.push(match (json, p.level) {
            (true, _) => json!({"kind": "paper_level", "task": p.task, "paper_rate": p.rate,
                "level": p.level})
            .to_string(),
            (false, Some(l)) => format!(
                "{} reaches the paper's {} rate ({:.3}%) at level {l:.3}",
                st.label,
                p.task,
                100.0 * p.rate
            ),
            (false, None) => format!(
                "{} does not cross the paper's {} rate ({:.3}%) between the levels swept",
                st.label,
                p.task,
                100.0 * p.rate
            ),
        });
    }
    if !json {
        out.push(format!("wrote {}", st.dir.display()));
    }
    out
}
