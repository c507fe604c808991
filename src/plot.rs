//! Figures with plotters: what every figure of the crate shares (the TrueType font that text needs, the error
//! type). Used by the report ([`crate::report`]) and by `examples/plot_training.rs`.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use plotters::style::FontStyle;
use thiserror::Error;

/// Where Debian installs DejaVu Sans (package `fonts-dejavu-core`): the default font of the figures.
pub const DEFAULT_FONT: &str = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";

/// The font family name figures draw their text with (registered by [`register_font`]).
pub const FONT_FAMILY: &str = "sans-serif";

/// A figure could not be drawn.
#[derive(Debug, Error)]
pub enum PlotError {
    /// The font file could not be read or is not a TrueType/OpenType font.
    #[error("font {path}: {reason} (install fonts-dejavu-core or pass --font PATH)")]
    Font {
        /// The font file.
        path: String,
        /// What went wrong.
        reason: String,
    },
    /// plotters failed while drawing or encoding a figure.
    #[error("figure {path}: {reason}")]
    Draw {
        /// The PNG file.
        path: String,
        /// plotters' message.
        reason: String,
    },
}

impl PlotError {
    /// A [`PlotError::Draw`] for the figure at `path`.
    pub fn draw(path: &Path, e: impl std::fmt::Display) -> Self {
        Self::Draw {
            path: path.display().to_string(),
            reason: e.to_string(),
        }
    }
}

/// The font file registered last (plotters keeps registered fonts for the life of the process).
static REGISTERED: Mutex<Option<PathBuf>> = Mutex::new(None);

/// Registers the TrueType font at `path` as [`FONT_FAMILY`] for every later figure of the process (once per
/// path: registering the same file again does nothing).
///
/// # Errors
/// [`PlotError::Font`] if the file cannot be read or parsed.
pub fn register_font(path: &Path) -> Result<(), PlotError> {
    let mut last = REGISTERED.lock().unwrap_or_else(|p| p.into_inner());
    if last.as_deref() == Some(path) {
        return Ok(());
    }
    let bad = |reason: String| PlotError::Font {
        path: path.display().to_string(),
        reason,
    };
    let bytes = std::fs::read(path).map_err(|e| bad(e.to_string()))?;
    // plotters wants the font for the life of the process; this is leaked once per font file.
    plotters::style::register_font(
        FONT_FAMILY,
        FontStyle::Normal,
        Box::leak(bytes.into_boxed_slice()),
    )
    .map_err(|_| bad("not a TrueType/OpenType font".into()))?;
    *last = Some(path.to_path_buf());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_and_malformed_fonts_are_errors_naming_the_file() {
        let err = register_font(Path::new("/nonexistent/font.ttf")).unwrap_err();
        assert!(err.to_string().contains("/nonexistent/font.ttf"), "{err}");
        let junk = std::env::temp_dir().join(format!("hafo_not_a_font_{}", std::process::id()));
        std::fs::write(&junk, b"definitely not a font").unwrap();
        let err = register_font(&junk).unwrap_err();
        assert!(err.to_string().contains("not a TrueType"), "{err}");
        std::fs::remove_file(&junk).ok();
    }
}
