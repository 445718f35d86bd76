//! Figures, drawn once and written both as PNG (to look at) and SVG (to publish).
//!
//! Every figure implements [`Figure`]; [`save`] renders it to `STEM.png` and `STEM.svg`.
//! Text uses an embedded DejaVu Sans, so no system font configuration is needed.

pub mod ablation;
pub mod coinfer;
pub mod curves;
pub mod laser;
pub mod scaling;
pub mod world;

use anyhow::{Context, Result, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Once;

/// Something that can draw itself onto any plotters backend.
pub trait Figure {
    /// Pixel size of the figure (width, height).
    fn size(&self) -> (u32, u32);
    /// Draws the whole figure onto `root`.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static;
}

/// Registers the embedded font once per process under the family name `sans-serif`.
pub fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // Registration fails only on an invalid font file; the embedded one is valid.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
        let _ = plotters::style::register_font("sans-serif", FontStyle::Bold, dejavu::sans::bold());
    });
}

/// Renders `fig` to `stem.png` and `stem.svg` (each written atomically); returns both paths.
pub fn save(fig: &impl Figure, stem: &Path) -> Result<(PathBuf, PathBuf)> {
    register_font();
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    let (w, h) = fig.size();
    if let Some(dir) = stem.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create folder {}", dir.display()))?;
    }

    // The bitmap backend picks the format from the extension, so the temporary file of
    // the crash-safe write keeps `.png` at the end.
    runfs::replace_with(&png, ".png", |tmp| {
        let root = BitMapBackend::new(tmp, (w, h)).into_drawing_area();
        fig.draw(&root)
            .map_err(|e| std::io::Error::other(format!("drawing: {e:#}")))?;
        root.present()
            .map_err(|e| std::io::Error::other(e.to_string()))
    })
    .with_context(|| format!("drawing {}", png.display()))?;

    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, (w, h)).into_drawing_area();
        fig.draw(&root)
            .with_context(|| format!("drawing {}", svg.display()))?;
        root.present()
            .map_err(|e| anyhow!("rendering {}: {e}", svg.display()))?;
    }
    crate::runs::write_atomic(&svg, text.as_bytes())?;
    Ok((png, svg))
}
