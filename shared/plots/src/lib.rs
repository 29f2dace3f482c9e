//! HINT's figures, each drawn once for PNG and once for SVG through the same
//! code: the experiments' charts (`hint-experiment`) and the scene
//! (`hint-experiment`'s Experiment 2 figure, `hint-monitor --snapshot`).

mod bars;
mod heatmap;
mod scene;

pub use bars::{ticks_integer, ticks_percent, ticks_plain, ticks_probability, BarChart};
pub use heatmap::HeatMap;
pub use scene::SceneFigure;

use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Where the plot font is looked for; `HINT_PLOT_FONT` overrides.
/// `tools/setup.sh` installs Debian's fonts-dejavu-core, which provides the first.
const FONT_CANDIDATES: [&str; 2] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
];

pub const FONT: &str = "sans-serif";

/// What can go wrong making a figure.
#[derive(Debug, Clone, thiserror::Error)]
pub enum PlotError {
    #[error("{0}")]
    Font(String),
    /// A backend failed (its error types differ per backend: their text is kept).
    #[error("drawing: {0}")]
    Draw(String),
    #[error("{path}: a figure is written as .png or .svg, by the file's extension")]
    Extension { path: String },
    #[error("{path} was not written")]
    NotWritten { path: String },
}

pub type Result<T, E = PlotError> = std::result::Result<T, E>;

/// Series colours, colour-blind safe (Okabe–Ito).
pub const PALETTE: [RGBColor; 6] = [
    RGBColor(0, 114, 178),
    RGBColor(230, 159, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(86, 180, 233),
    RGBColor(213, 94, 0),
];

/// Register the font with plotters' pure-Rust text renderer, once per process.
pub fn register_font() -> Result<()> {
    static DONE: OnceLock<Result<(), String>> = OnceLock::new();
    DONE.get_or_init(|| {
        let path = font_path().ok_or_else(|| {
            format!(
                "no plot font found (looked for $HINT_PLOT_FONT and {}); run tools/setup.sh, \
                 which installs fonts-dejavu-core (hint-experiment: or pass --no-plots)",
                FONT_CANDIDATES.join(", ")
            )
        })?;
        let bytes = std::fs::read(&path).map_err(|e| format!("reading {}: {e}", path.display()))?;
        // plotters keeps fonts for the life of the process.
        let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
        plotters::style::register_font(FONT, FontStyle::Normal, bytes)
            .map_err(|_| format!("{} is not a font plotters can read", path.display()))
    })
    .clone()
    .map_err(PlotError::Font)
}

fn font_path() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("HINT_PLOT_FONT") {
        return Some(PathBuf::from(p));
    }
    FONT_CANDIDATES
        .iter()
        .map(PathBuf::from)
        .find(|p| p.exists())
}

/// A figure that draws itself on any plotters backend.
pub trait Figure {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>;
}

/// Drawing errors carry the backend's error type; keep their text.
pub fn de<E: std::fmt::Debug>(e: E) -> PlotError {
    PlotError::Draw(format!("{e:?}"))
}

/// The legend every figure draws: the series' labels in a white box at
/// `position`, `font_size` px.
pub fn draw_legend<'a, DB: DrawingBackend + 'a, CT: plotters::coord::CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
    font_size: u32,
) -> Result<()> {
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .label_font((FONT, font_size))
        .draw()
        .map_err(de)
}

/// Write `stem`.png and `stem`.svg.
pub fn save(fig: &impl Figure, stem: &Path, size: (u32, u32)) -> Result<()> {
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    save_as(fig, &png, size)?;
    save_as(fig, &svg, size)?;
    tracing::info!(png = %png.display(), svg = %svg.display(), "plotted");
    Ok(())
}

/// Write one file, PNG or SVG by its extension.
pub fn save_as(fig: &impl Figure, path: &Path, size: (u32, u32)) -> Result<()> {
    register_font()?;
    match path.extension().and_then(|e| e.to_str()) {
        Some("png") => {
            let root = BitMapBackend::new(path, size).into_drawing_area();
            root.fill(&WHITE).map_err(de)?;
            fig.draw(&root)?;
            root.present().map_err(de)?;
        }
        Some("svg") => {
            let root = SVGBackend::new(path, size).into_drawing_area();
            root.fill(&WHITE).map_err(de)?;
            fig.draw(&root)?;
            root.present().map_err(de)?;
        }
        _ => {
            return Err(PlotError::Extension {
                path: path.display().to_string(),
            })
        }
    }
    if !path.exists() {
        return Err(PlotError::NotWritten {
            path: path.display().to_string(),
        });
    }
    Ok(())
}

/// Integer tick positions of a categorical f64 axis, named; "" elsewhere.
pub fn category_label(names: &[String], x: f64) -> String {
    let i = x.round();
    if (x - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < names.len() {
        names[i as usize].clone()
    } else {
        String::new()
    }
}
