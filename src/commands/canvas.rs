//! What the PNG figures of `demo` and `report` share: the embedded font, the error type and a
//! white bitmap canvas. Text goes through `plotters`' pure-Rust `ab_glyph` rasterizer with
//! DejaVu Sans embedded in the binary, so no system font library (fontconfig, freetype) is
//! needed.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};

/// The family name the embedded font is registered under.
pub const FONT: &str = "sans-serif";

/// Errors of drawing a figure.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The embedded font did not parse (a broken build).
    #[error("the embedded DejaVu Sans font could not be loaded")]
    Font,
    /// Drawing or encoding failed.
    #[error("cannot draw {path}: {message}")]
    Draw {
        /// The PNG.
        path: PathBuf,
        /// What plotters said.
        message: String,
    },
    /// A panel with nothing to show.
    #[error("{path}: panel `{title}` has no finite data")]
    Empty {
        /// The PNG.
        path: PathBuf,
        /// The panel.
        title: String,
    },
}

/// `PlotError::Draw` for `path` from whatever plotters reports.
pub fn draw_error(path: &Path, e: &dyn std::fmt::Display) -> PlotError {
    PlotError::Draw {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// Register the embedded font and open a white PNG canvas of `size` pixels at `path`.
pub fn canvas(
    path: &Path,
    size: (u32, u32),
) -> Result<DrawingArea<BitMapBackend<'_>, Shift>, PlotError> {
    register_font(FONT, FontStyle::Normal, dejavu::sans::regular()).map_err(|_| PlotError::Font)?;
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| draw_error(path, &e))?;
    Ok(root)
}
