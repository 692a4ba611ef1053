//! Where a figure is drawn: a PNG (plotters' bitmap, encoded by `image`) or an SVG, at a
//! fixed size, with the one font registered once.

use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The font every figure's text is set in (Debian: fonts-dejavu-core).
pub(crate) const FONT_FILE: &str = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
/// The family name figures ask for.
pub(crate) const FAMILY: &str = "sans-serif";

/// The file formats a figure can be written in, from the output's extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// A bitmap.
    Png,
    /// Vectors.
    Svg,
}

impl Format {
    /// The format a path's extension names (`.png` or `.svg`, any case).
    pub fn of(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "png" => Some(Format::Png),
            "svg" => Some(Format::Svg),
            _ => None,
        }
    }
}

/// Why a figure could not be made.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The output's name is neither .png nor .svg.
    #[error("{0}: name the figure FILE.png or FILE.svg")]
    Format(PathBuf),
    /// The font is missing or unreadable.
    #[error("cannot load the figures' font {FONT_FILE}: {0}; install Debian's fonts-dejavu-core (scripts/setup does)")]
    Font(#[source] FontError),
    /// Drawing failed.
    #[error("drawing {path} failed: {source}")]
    Draw {
        /// The output.
        path: PathBuf,
        /// Why.
        source: DrawError,
    },
    /// The trace was written before skyframe kept the strategy's steps.
    #[error("the trace has no steps: it was written by an older skyframe; fly again with --trace")]
    NoSteps,
    /// The trace has no auto view finding to draw.
    #[error("the trace has no auto view finding; give a trace of `fly --headless --auto --trace`")]
    NoSearch,
    /// The file could not be written.
    #[error("cannot write {path}: {source}")]
    Write {
        /// The output.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
}

/// A drawing step that failed, in plotters' words: its error type is the backend's own
/// (a type parameter of every drawing call, not `'static`), so only its text is kept.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct DrawError(pub String);

/// Why the figures' font could not be registered (kept for the process, so shared).
#[derive(Debug, Clone, thiserror::Error)]
pub enum FontError {
    /// The file could not be read.
    #[error("{0}")]
    Unreadable(std::sync::Arc<std::io::Error>),
    /// The file is not a font plotters can use.
    #[error("not a TrueType font")]
    NotTrueType,
}

/// Something that draws itself on any plotters backend.
pub trait Figure {
    /// Width and height, px.
    fn size(&self) -> (u32, u32);
    /// Draws on `root` (already filled white).
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawError>;
}

/// Registers the font once for the whole process.
fn font() -> Result<(), PlotError> {
    static LOADED: OnceLock<Result<(), FontError>> = OnceLock::new();
    LOADED
        .get_or_init(|| {
            let bytes = std::fs::read(FONT_FILE)
                .map_err(|e| FontError::Unreadable(std::sync::Arc::new(e)))?;
            // plotters keeps fonts for the life of the process.
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            plotters::style::register_font(FAMILY, FontStyle::Normal, bytes)
                .map_err(|_| FontError::NotTrueType)
        })
        .clone()
        .map_err(PlotError::Font)
}

/// Writes `figure` to `path`, as the extension says.
pub fn render(figure: &impl Figure, path: &Path) -> Result<(), PlotError> {
    let format = Format::of(path).ok_or_else(|| PlotError::Format(path.to_path_buf()))?;
    font()?;
    let (w, h) = figure.size();
    let drawn = |source: DrawError| PlotError::Draw {
        path: path.to_path_buf(),
        source,
    };
    match format {
        Format::Svg => {
            let mut text = String::new();
            {
                let root = SVGBackend::with_string(&mut text, (w, h)).into_drawing_area();
                root.fill(&WHITE)
                    .map_err(|e| drawn(DrawError(e.to_string())))?;
                figure.draw(&root).map_err(drawn)?;
                root.present()
                    .map_err(|e| drawn(DrawError(e.to_string())))?;
            }
            std::fs::write(path, text).map_err(|source| PlotError::Write {
                path: path.to_path_buf(),
                source,
            })
        }
        Format::Png => {
            let mut pixels = vec![0u8; w as usize * h as usize * 3];
            {
                let root = BitMapBackend::with_buffer(&mut pixels, (w, h)).into_drawing_area();
                root.fill(&WHITE)
                    .map_err(|e| drawn(DrawError(e.to_string())))?;
                figure.draw(&root).map_err(drawn)?;
                root.present()
                    .map_err(|e| drawn(DrawError(e.to_string())))?;
            }
            image::save_buffer_with_format(
                path,
                &pixels,
                w,
                h,
                image::ColorType::Rgb8,
                image::ImageFormat::Png,
            )
            .map_err(|e| match e {
                image::ImageError::IoError(source) => PlotError::Write {
                    path: path.to_path_buf(),
                    source,
                },
                other => drawn(DrawError(other.to_string())),
            })
        }
    }
}
