//! A ROS `sensor_msgs/LaserScan` of any ray count and field of view, resampled into the
//! Actor's LiDAR sectors the way navsim computes them.
//!
//! navsim's LiDAR sees the front 180°: sector `j` of `S` covers the angles
//! `[−90° + j·180°/S, −90° + (j+1)·180°/S)` from the heading (counter-clockwise positive, as
//! in ROS) and holds the minimum reading of the rays inside it, each clipped to
//! `[range_min, range_max]`. A ROS scan is mapped onto that with its own range limits:
//!
//! - ray `k` is at `angle_min + k·angle_increment`, wrapped to `[−π, π]`, so scanners that
//!   count from 0 to 2π (TurtleBot3's LDS) or clockwise (negative increment) work as is;
//! - `+inf` is "no return" and reads `range_max`, `−inf` is "too close" and reads `range_min`
//!   (REP 117); other values outside `[range_min, range_max]` are invalid and skipped
//!   (some drivers send 0 for "no return"); NaN makes the whole scan invalid;
//! - a sector that holds no ray (scans coarser than 9°) takes the ray nearest its centre if
//!   that ray is within one increment of the sector; a sector whose rays are all invalid, or
//!   that the scan does not cover at all, reads `range_max` — it is counted in
//!   [`Sectors::uncovered`] so the caller can say so.

use std::f64::consts::{FRAC_PI_2, PI, TAU};
use thiserror::Error;

/// Most rays a scan may have. Larger scans are refused rather than processed (a real 2D
/// LiDAR has at most a few thousand; this bounds the work per scan).
pub const MAX_RAYS: usize = 100_000;

/// The fields of a `sensor_msgs/msg/LaserScan` this crate reads.
#[derive(Clone, Copy, Debug)]
pub struct ScanView<'a> {
    /// `header.frame_id`.
    pub frame_id: &'a str,
    /// Angle of the first ray (rad).
    pub angle_min: f32,
    /// Angle of the last ray (rad).
    pub angle_max: f32,
    /// Angle between rays (rad; negative for clockwise scanners).
    pub angle_increment: f32,
    /// Smallest valid range (m).
    pub range_min: f32,
    /// Largest valid range (m).
    pub range_max: f32,
    /// One range per ray (m).
    pub ranges: &'a [f32],
}

/// Why a scan was refused.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum ScanError {
    /// The scan has no rays.
    #[error("LaserScan has no rays")]
    Empty,
    /// The scan has more rays than [`MAX_RAYS`].
    #[error("LaserScan has {0} rays, more than the {MAX_RAYS} accepted")]
    TooManyRays(usize),
    /// A geometry field is NaN, infinite or out of its allowed range.
    #[error("LaserScan field {field} = {value} is invalid: {why}")]
    BadField {
        /// The field's name.
        field: &'static str,
        /// Its value.
        value: f32,
        /// What it must be.
        why: &'static str,
    },
    /// The rays span more than a full turn.
    #[error(
        "LaserScan has {rays} rays {angle_increment} rad apart: {span:.2} rad, more than a \
         full turn"
    )]
    TooWide {
        /// Ray count.
        rays: usize,
        /// `angle_increment`.
        angle_increment: f32,
        /// `(rays − 1)·|angle_increment|`.
        span: f64,
    },
    /// `angle_min + (n − 1)·angle_increment` is far from `angle_max`.
    #[error(
        "LaserScan geometry is inconsistent: {rays} rays from {angle_min} rad by \
         {angle_increment} rad end at {end} rad, but angle_max is {angle_max} rad"
    )]
    Inconsistent {
        /// Ray count.
        rays: usize,
        /// `angle_min`.
        angle_min: f32,
        /// `angle_increment`.
        angle_increment: f32,
        /// Where the last ray actually is.
        end: f64,
        /// `angle_max`.
        angle_max: f32,
    },
    /// A range is NaN.
    #[error("LaserScan range {index} of {rays} is NaN")]
    NanRange {
        /// Its index.
        index: usize,
        /// Ray count.
        rays: usize,
    },
}

/// Sector minima of one scan.
#[derive(Clone, Debug, PartialEq)]
pub struct Sectors {
    /// One reading per sector (m), right to left.
    pub values: Vec<f64>,
    /// Sectors with no valid reading (they read `range_max`).
    pub uncovered: usize,
}

/// Checks a scan's geometry and resamples its front 180° into `sectors` sector minima.
pub fn resample(scan: &ScanView<'_>, sectors: usize) -> Result<Sectors, ScanError> {
    assert!(sectors > 0, "at least one sector");
    let n = scan.ranges.len();
    if n == 0 {
        return Err(ScanError::Empty);
    }
    if n > MAX_RAYS {
        return Err(ScanError::TooManyRays(n));
    }
    let bad = |field, value, why| Err(ScanError::BadField { field, value, why });
    if !scan.angle_min.is_finite() || scan.angle_min.abs() > 2.0 * TAU as f32 {
        return bad("angle_min", scan.angle_min, "finite, within ±4π");
    }
    if !scan.angle_max.is_finite() || scan.angle_max.abs() > 2.0 * TAU as f32 {
        return bad("angle_max", scan.angle_max, "finite, within ±4π");
    }
    let inc = f64::from(scan.angle_increment);
    if n > 1 && !(inc.is_finite() && inc != 0.0) {
        return bad(
            "angle_increment",
            scan.angle_increment,
            "finite and non-zero",
        );
    }
    let span = inc.abs() * n.saturating_sub(1) as f64;
    if span > TAU + 1e-3 {
        return Err(ScanError::TooWide {
            rays: n,
            angle_increment: scan.angle_increment,
            span,
        });
    }
    if !(scan.range_min.is_finite() && scan.range_min >= 0.0) {
        return bad("range_min", scan.range_min, "finite and ≥ 0");
    }
    if !(scan.range_max.is_finite() && scan.range_max > scan.range_min) {
        return bad("range_max", scan.range_max, "finite and > range_min");
    }
    let a0 = f64::from(scan.angle_min);
    if n > 1 {
        // Drivers disagree by a ray or so on whether angle_max is the last ray; more than two
        // increments off means the ranges do not belong to these angles.
        let end = a0 + (n - 1) as f64 * inc;
        if (end - f64::from(scan.angle_max)).abs() > 2.0 * inc.abs() + 1e-4 {
            return Err(ScanError::Inconsistent {
                rays: n,
                angle_min: scan.angle_min,
                angle_increment: scan.angle_increment,
                end,
                angle_max: scan.angle_max,
            });
        }
    }
    if let Some(index) = scan.ranges.iter().position(|r| r.is_nan()) {
        return Err(ScanError::NanRange { index, rays: n });
    }

    let (lo, hi) = (f64::from(scan.range_min), f64::from(scan.range_max));
    let reading = |r: f32| -> Option<f64> {
        let r = f64::from(r);
        if r == f64::INFINITY {
            Some(hi)
        } else if r == f64::NEG_INFINITY {
            Some(lo)
        } else if (lo..=hi).contains(&r) {
            Some(r)
        } else {
            None
        }
    };
    let width = PI / sectors as f64;
    let mut min = vec![f64::INFINITY; sectors];
    let mut hit = vec![false; sectors]; // a ray (valid or not) falls in the sector
    for (k, &r) in scan.ranges.iter().enumerate() {
        let a = navsim::geometry::wrap_angle(a0 + k as f64 * inc);
        if !(-FRAC_PI_2..=FRAC_PI_2).contains(&a) {
            continue;
        }
        let j = (((a + FRAC_PI_2) / width) as usize).min(sectors - 1);
        hit[j] = true;
        if let Some(v) = reading(r) {
            min[j] = min[j].min(v);
        }
    }
    let mut uncovered = 0;
    for j in 0..sectors {
        if !hit[j] && n > 1 {
            // Coarse scan: the ray nearest the sector centre, if within one increment.
            let centre = -FRAC_PI_2 + (j as f64 + 0.5) * width;
            for c in [centre, centre + TAU, centre - TAU] {
                let k = ((c - a0) / inc).round();
                if k < 0.0 || k >= n as f64 {
                    continue;
                }
                let ray = a0 + k * inc;
                if (ray - c).abs() <= inc.abs() + 0.5 * width
                    && let Some(v) = reading(scan.ranges[k as usize])
                {
                    min[j] = min[j].min(v);
                }
            }
        }
        if min[j].is_infinite() {
            min[j] = hi;
            uncovered += 1;
        }
    }
    Ok(Sectors {
        values: min,
        uncovered,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn view(angle_min: f32, inc: f32, ranges: &[f32]) -> ScanView<'_> {
        ScanView {
            frame_id: "base_scan",
            angle_min,
            angle_max: angle_min + inc * ranges.len().saturating_sub(1) as f32,
            angle_increment: inc,
            range_min: 0.1,
            range_max: 10.0,
            ranges,
        }
    }

    /// navsim's own 180-ray scan (ray i at −90° + (i + ½)°) gives navsim's own sectors:
    /// the minimum of rays 9j..9j+9.
    #[test]
    fn navsim_scan_gives_navsim_sectors() {
        let ranges: Vec<f32> = (0..180).map(|i| 1.0 + (i % 13) as f32 * 0.5).collect();
        let inc = PI as f32 / 180.0;
        let s = resample(&view(-FRAC_PI_2 as f32 + 0.5 * inc, inc, &ranges), 20).unwrap();
        for j in 0..20 {
            let want = ranges[9 * j..9 * j + 9]
                .iter()
                .copied()
                .fold(f32::MAX, f32::min);
            assert_eq!(s.values[j], f64::from(want), "sector {j}");
        }
        assert_eq!(s.uncovered, 0);
    }

    /// A TurtleBot3-style scan: 360 rays from 0 to 2π. The front half is rays 270..360 (right)
    /// and 0..90 (left); the back half must not matter.
    #[test]
    fn full_circle_scan_uses_only_the_front() {
        let inc = TAU as f32 / 360.0;
        let mut ranges = vec![5.0f32; 360];
        ranges[180] = 0.5; // straight behind: ignored
        ranges[100] = 0.6; // 100° left: ignored
        ranges[47] = 2.0; // 47° left: sector 15 ([45°, 54°))
        ranges[300] = 3.0; // 60° right (−60°): sector 3 ([−63°, −54°))
        let s = resample(&view(0.0, inc, &ranges), 20).unwrap();
        let mut want = vec![5.0; 20];
        want[15] = 2.0;
        want[3] = 3.0;
        assert_eq!(s.values, want);
        // Clockwise scanner: same rays listed in the opposite order.
        let rev: Vec<f32> = (0..360).map(|k| ranges[(360 - k) % 360]).collect();
        let s2 = resample(&view(0.0, -inc, &rev), 20).unwrap();
        assert_eq!(s2.values, want);
    }

    #[test]
    fn special_values_follow_rep_117() {
        let inc = PI as f32 / 180.0;
        let a0 = -FRAC_PI_2 as f32 + 0.5 * inc;
        let mut ranges = vec![f32::INFINITY; 180];
        ranges[0] = f32::NEG_INFINITY; // too close → range_min
        ranges[9] = 0.0; // invalid (below range_min) → skipped
        ranges[10] = 42.0; // invalid (above range_max) → skipped
        let s = resample(&view(a0, inc, &ranges), 20).unwrap();
        assert_eq!(s.values[0], f64::from(0.1f32));
        assert_eq!(s.values[1], 10.0);
        assert!(s.values.iter().skip(1).all(|&v| v == 10.0));
        assert_eq!(s.uncovered, 0, "+inf is a valid 'no return'");
        // All of sector 1 invalid → range_max and counted uncovered.
        for r in &mut ranges[9..18] {
            *r = 0.0;
        }
        let s = resample(&view(a0, inc, &ranges), 20).unwrap();
        assert_eq!((s.values[1], s.uncovered), (10.0, 1));
    }

    /// Coarser than a sector: 10 rays over 360° (36° apart). Each front sector takes the
    /// ray nearest its centre.
    #[test]
    fn coarse_scan_takes_the_nearest_ray() {
        let ranges: Vec<f32> = (0..10).map(|k| 1.0 + k as f32).collect();
        let inc = TAU as f32 / 10.0;
        let s = resample(&view(0.0, inc, &ranges), 20).unwrap();
        assert_eq!(s.uncovered, 0);
        // Sector 10 is [0°, 9°): the ray at 0° (range 1) lies inside it.
        assert_eq!(s.values[10], 1.0);
        // Sector 13, [27°, 36°) has no ray inside (its border ray 36° belongs to sector 14):
        // centre 31.5°, nearest ray 36° (range 2).
        assert_eq!(s.values[13], 2.0);
        // Sector 0, [−90°, −81°): centre −85.5° = 274.5°, nearest ray 288° (k = 8, range 9).
        assert_eq!(s.values[0], 9.0);
    }

    #[test]
    fn narrow_fov_leaves_sectors_uncovered() {
        // 90° FOV centred ahead (rays at −44.5°..44.5°): sectors 5..15 covered, the other 10
        // read range_max.
        let inc = (FRAC_PI_2 / 90.0) as f32;
        let ranges = vec![1.0f32; 90];
        let s = resample(&view(-44.5 * inc, inc, &ranges), 20).unwrap();
        assert_eq!(s.uncovered, 10);
        assert_eq!(&s.values[5..15], &[1.0; 10]);
        assert_eq!(s.values[0], 10.0);
    }

    #[test]
    fn many_rays_match_the_few_ray_reduction() {
        // 10,000 rays over the front 180°: the same obstacle as a 180-ray scan.
        let n = 10_000;
        let inc = PI as f32 / n as f32;
        let a0 = -FRAC_PI_2 as f32 + 0.5 * inc;
        let ranges: Vec<f32> = (0..n)
            .map(|k| {
                let a = a0 + k as f32 * inc;
                if (0.2..0.3).contains(&a) { 1.5 } else { 8.0 }
            })
            .collect();
        let s = resample(&view(a0, inc, &ranges), 20).unwrap();
        // 0.2..0.3 rad = 11.5°..17.2°: sector 11 ([9°, 18°)).
        let mut want = vec![8.0; 20];
        want[11] = 1.5;
        assert_eq!(s.values, want);
    }

    #[test]
    fn bad_scans_are_refused_with_the_reason() {
        let inc = PI as f32 / 180.0;
        assert_eq!(resample(&view(0.0, inc, &[]), 20), Err(ScanError::Empty));
        let mut r = vec![1.0f32; 180];
        r[77] = f32::NAN;
        assert_eq!(
            resample(&view(0.0, inc, &r), 20),
            Err(ScanError::NanRange {
                index: 77,
                rays: 180
            })
        );
        let ok = vec![1.0f32; 180];
        let mut v = view(0.0, inc, &ok);
        v.angle_max = 3.0 * PI as f32; // 180 rays of 1° cannot end at 540°
        assert!(matches!(
            resample(&v, 20),
            Err(ScanError::Inconsistent { .. })
        ));
        let many = vec![1.0f32; 10_000];
        let mut v = view(0.0, inc, &ok);
        v.ranges = &many; // 10,000 rays 1° apart
        assert!(matches!(
            resample(&v, 20),
            Err(ScanError::TooWide { rays: 10_000, .. })
        ));
        let mut v = view(0.0, inc, &ok);
        v.angle_increment = f32::NAN;
        let e = resample(&v, 20).unwrap_err().to_string();
        assert!(e.contains("angle_increment"), "{e}");
        let mut v = view(0.0, inc, &ok);
        v.range_max = 0.05;
        let e = resample(&v, 20).unwrap_err().to_string();
        assert!(e.contains("range_max"), "{e}");
        let big = vec![1.0f32; MAX_RAYS + 1];
        assert_eq!(
            resample(&view(0.0, 1e-5, &big), 20),
            Err(ScanError::TooManyRays(MAX_RAYS + 1))
        );
    }
}
