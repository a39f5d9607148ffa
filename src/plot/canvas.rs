//! Rendering one figure to both files: `<stem>.png` (8-bit RGB, drawn by plotters'
//! bitmap backend into memory and encoded with the `png` crate) and `<stem>.svg` (plotters'
//! SVG backend), each written to a temporary name and renamed ([`crate::store::atomic`]),
//! so a reader never sees half a figure. A figure is a [`Draw`] value: the same drawing
//! code runs on both backends.

use std::fmt::Display;
use std::io::Write;
use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::{BitMapBackend, DrawingArea, DrawingBackend, IntoDrawingArea, SVGBackend};

use super::style;
use crate::io::atomic::{write_atomic, write_text_atomic};
use crate::{Error, Result};

/// Outcome of drawing: the reason as text when plotters fails (bad layout, font).
pub type DrawResult = std::result::Result<(), String>;

/// Turns any plotters error into the text of a [`DrawResult`].
pub fn fail(e: impl Display) -> String {
    e.to_string()
}

/// A figure that can draw itself on any plotters backend.
pub trait Draw {
    /// Canvas size in pixels (width, height).
    fn size(&self) -> (u32, u32);
    /// Draws the whole figure on `root` (already filled with the background).
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult;
}

/// Why a render did not produce its files: a drawing failure (reported as a missing
/// figure) or an I/O failure (fatal: the plots folder cannot be written).
#[derive(Debug)]
pub enum RenderError {
    Draw(String),
    Io(Error),
}

fn on<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, fig: &impl Draw) -> DrawResult {
    root.fill(&style::BACKGROUND).map_err(fail)?;
    fig.draw(&root)?;
    root.present().map_err(fail)
}

/// Draws `fig` into `<dir>/<stem>.png` and `<dir>/<stem>.svg`.
pub fn render(fig: &impl Draw, dir: &Path, stem: &str) -> std::result::Result<(), RenderError> {
    if !style::ensure_fonts() {
        return Err(RenderError::Draw(
            "the shipped font could not be loaded".into(),
        ));
    }
    let (w, h) = fig.size();
    let mut rgb = vec![0u8; w as usize * h as usize * 3];
    on(
        BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area(),
        fig,
    )
    .map_err(RenderError::Draw)?;
    let mut svg = String::new();
    on(
        SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area(),
        fig,
    )
    .map_err(RenderError::Draw)?;
    write_png(&dir.join(format!("{stem}.png")), (w, h), &rgb).map_err(RenderError::Io)?;
    write_text_atomic(&dir.join(format!("{stem}.svg")), &svg).map_err(RenderError::Io)
}

/// Encodes an RGB buffer as a PNG file, atomically.
pub fn write_png(path: &Path, (w, h): (u32, u32), rgb: &[u8]) -> Result<()> {
    let encode_err = |e: png::EncodingError| Error::Store(format!("{}: {e}", path.display()));
    write_atomic(path, |file| {
        let mut buf = std::io::BufWriter::new(file);
        {
            let mut enc = png::Encoder::new(&mut buf, w, h);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            enc.set_compression(png::Compression::Balanced);
            let mut writer = enc.write_header().map_err(encode_err)?;
            writer.write_image_data(rgb).map_err(encode_err)?;
            writer.finish().map_err(encode_err)?;
        }
        buf.flush().map_err(|e| Error::io(path, e))?;
        buf.into_inner()
            .map_err(|e| Error::io(path, e.into_error()))
    })
}
