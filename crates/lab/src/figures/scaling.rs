//! The env-scaling figure: steps/s against disc count and against ray count, one line per
//! broad phase, on log–log axes; and [`write`], which measures and writes it.

use super::Figure;
use anyhow::{Context, Result};
use navsim::BroadPhase;
use navsim::workload::{ScalingPoint, Sweep};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// Two log–log panels of a scaling study.
pub struct ScalingFigure {
    /// Title over both panels (names the machine).
    pub title: String,
    /// The measured points.
    pub points: Vec<ScalingPoint>,
}

const METHODS: [(BroadPhase, RGBColor); 3] = [
    (BroadPhase::BruteForce, RGBColor(200, 60, 40)),
    (BroadPhase::Culled, RGBColor(40, 110, 200)),
    (BroadPhase::Grid, RGBColor(30, 150, 60)),
];

impl Figure for ScalingFigure {
    fn size(&self) -> (u32, u32) {
        (1200, 520)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let root = root.titled(&self.title, ("sans-serif", 22))?;
        let panels = root.split_evenly((1, 2));
        for (panel, sweep) in panels.iter().zip([Sweep::Discs, Sweep::Rays]) {
            let pts: Vec<&ScalingPoint> = self.points.iter().filter(|p| p.sweep == sweep).collect();
            let x_of = |p: &ScalingPoint| match sweep {
                Sweep::Discs => p.discs as f64,
                Sweep::Rays => p.rays as f64,
            };
            let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, 0.0f64, f64::MAX, 0.0f64);
            for p in &pts {
                x0 = x0.min(x_of(p));
                x1 = x1.max(x_of(p));
                y0 = y0.min(p.steps_per_s);
                y1 = y1.max(p.steps_per_s);
            }
            if pts.is_empty() {
                (x0, x1, y0, y1) = (1.0, 10.0, 1.0, 10.0);
            }
            let caption = match sweep {
                Sweep::Discs => "against disc count (180 rays)".to_string(),
                Sweep::Rays => format!(
                    "against ray count ({} discs)",
                    pts.first().map_or(0, |p| p.discs)
                ),
            };
            let mut chart = ChartBuilder::on(panel)
                .caption(caption, ("sans-serif", 18))
                .margin(14)
                .x_label_area_size(44)
                .y_label_area_size(70)
                .build_cartesian_2d(
                    (x0 * 0.8..x1 * 1.25).log_scale(),
                    (y0 * 0.5..y1 * 2.0).log_scale(),
                )?;
            chart
                .configure_mesh()
                .x_desc(match sweep {
                    Sweep::Discs => "static discs in the 10 m × 10 m room",
                    Sweep::Rays => "LiDAR rays",
                })
                .y_desc("env steps/s (one core)")
                .y_label_formatter(&|v| format!("{v:.0}"))
                .x_label_formatter(&|v| {
                    // Only 1, 2 and 5 times a power of ten: log axes crowd otherwise.
                    let lead = v / 10f64.powf(v.log10().floor());
                    if [1.0, 2.0, 5.0].iter().any(|l| (lead - l).abs() < 1e-6) {
                        format!("{v:.0}")
                    } else {
                        String::new()
                    }
                })
                .label_style(("sans-serif", 14))
                .draw()?;
            for (bp, color) in METHODS {
                let line: Vec<(f64, f64)> = pts
                    .iter()
                    .filter(|p| p.broad_phase == bp)
                    .map(|p| (x_of(p), p.steps_per_s))
                    .collect();
                if line.is_empty() {
                    continue;
                }
                chart
                    .draw_series(LineSeries::new(line.clone(), color.stroke_width(2)))?
                    .label(bp.name())
                    .legend(move |(x, y)| {
                        PathElement::new([(x, y), (x + 20, y)], color.stroke_width(2))
                    });
                chart.draw_series(line.iter().map(|&q| Circle::new(q, 4, color.filled())))?;
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::LowerLeft)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 14))
                .draw()?;
        }
        Ok(())
    }
}

/// Measures the scaling study (`seconds` per point) and writes `env-scaling.png`,
/// `env-scaling.svg` and `env-scaling.md` (the table) into `dir`; returns the paths.
pub fn write(dir: &Path, seconds: f64, machine: &str) -> Result<Vec<PathBuf>> {
    let points = navsim::workload::scaling_study(seconds);
    let fig = ScalingFigure {
        title: format!("navsim env steps/s, resets excluded ({machine})"),
        points,
    };
    let (png, svg) = super::save(&fig, &dir.join("env-scaling"))?;
    let md = dir.join("env-scaling.md");
    std::fs::write(&md, navsim::workload::scaling_table(&fig.points))
        .with_context(|| format!("writing {}", md.display()))?;
    Ok(vec![png, svg, md])
}

/// The CPU model and core count, for figure titles (`"unknown CPU"` where `/proc/cpuinfo`
/// cannot be read).
pub fn machine() -> String {
    let model = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    format!("{model}, {cores} cores")
}
