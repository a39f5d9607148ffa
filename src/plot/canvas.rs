//! Rendering one figure to both files: `<stem>.png` (8-bit RGB, drawn by plotters'
//! bitmap backend into memory and encoded with the `png` crate) and `<stem>.svg` (plotters'
//! SVG backend), each written to a temporary name, fsynced and renamed, so a reader never
//! sees half a figure. A figure is a [`Draw`] value: the same drawing
//! code runs on both backends.

use std::fmt::Display;
use std::fs::{self, OpenOptions};
use std::io::Write;
use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::{BitMapBackend, DrawingArea, DrawingBackend, IntoDrawingArea, SVGBackend};

use super::style;
use crate::io::atomic::temp_path;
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

/// Draws `fig` into `<dir>/<stem>.png` and `<dir>/<stem>.svg`. Each file is written to
/// a temporary name, fsynced and renamed ([`write_file`]); the caller fsyncs `dir` once
/// after its last figure.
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
    let png_path = dir.join(format!("{stem}.png"));
    let png = encode_png(&png_path, (w, h), &rgb).map_err(RenderError::Io)?;
    write_file(&png_path, &png).map_err(RenderError::Io)?;
    write_file(&dir.join(format!("{stem}.svg")), svg.as_bytes()).map_err(RenderError::Io)
}

/// Encodes an RGB buffer as PNG bytes (8-bit RGB, adaptive filters, deflate level 1:
/// about a quarter of the time of the default level 6 for 1.3 times the bytes, on
/// figures that are mostly background; `path` names errors).
pub fn encode_png(path: &Path, (w, h): (u32, u32), rgb: &[u8]) -> Result<Vec<u8>> {
    let encode_err = |e: png::EncodingError| Error::Store(format!("{}: {e}", path.display()));
    let mut out = Vec::with_capacity(rgb.len() / 8);
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_deflate_compression(png::DeflateCompression::Level(1));
        let mut writer = enc.write_header().map_err(encode_err)?;
        writer.write_image_data(rgb).map_err(encode_err)?;
        writer.finish().map_err(encode_err)?;
    }
    Ok(out)
}

/// Writes `bytes` to a temporary name beside `path`, fsyncs it and renames it over `path`,
/// so a reader sees the old file or the new one, whole; unlike [`crate::io::atomic::write_atomic`]
/// the folder is not fsynced (the plot does that once, after its last figure).
fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = temp_path(path);
    let done = (|| {
        let mut file = OpenOptions::new().write(true).create_new(true).open(&tmp)?;
        file.write_all(bytes)?;
        file.sync_all()?;
        drop(file);
        fs::rename(&tmp, path)
    })();
    if done.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    done.map_err(|e| Error::io(path, e))
}
