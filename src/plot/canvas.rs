//! Rendering one figure to both files: `<stem>.png` (8-bit RGB, drawn by plotters'
//! bitmap backend into memory and encoded with the `png` crate) and `<stem>.svg` (plotters'
//! SVG backend), each written to a temporary name, fsynced and renamed, so a reader never
//! sees half a figure. A plot stages the files of all its figures ([`render_staged`]) and
//! commits them together ([`commit`]: the fsyncs from several threads, then one fsync of
//! the folder). A figure is a [`Draw`] value: the same drawing
//! code runs on both backends.

use std::fmt::Display;
use std::fs::{self, File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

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

/// Draws `fig` into `<dir>/<stem>.png` and `<dir>/<stem>.svg` ([`render_staged`], then
/// [`commit`] and an fsync of `dir`).
pub fn render(fig: &impl Draw, dir: &Path, stem: &str) -> std::result::Result<(), RenderError> {
    let staged = render_staged(fig, dir, stem)?;
    commit(staged).map_err(RenderError::Io)?;
    crate::io::atomic::sync_dir(dir);
    Ok(())
}

/// Files written under temporary names beside their final paths: (temporary, final).
pub type Staged = Vec<(PathBuf, PathBuf)>;

/// Draws `fig` and writes its PNG and SVG under temporary names beside
/// `<dir>/<stem>.png` and `.svg` (not yet fsynced: [`commit`] does that and renames).
pub fn render_staged(
    fig: &impl Draw,
    dir: &Path,
    stem: &str,
) -> std::result::Result<Staged, RenderError> {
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
    let mut staged = Vec::new();
    let files = [
        (png_path, png.as_slice()),
        (dir.join(format!("{stem}.svg")), svg.as_bytes()),
    ];
    for (path, bytes) in files {
        match write_temp(&path, bytes) {
            Ok(tmp) => staged.push((tmp, path)),
            Err(e) => {
                discard(&staged);
                return Err(RenderError::Io(e));
            }
        }
    }
    Ok(staged)
}

/// Threads that fsync and rename staged files: an fsync waits on the disk (milliseconds
/// each here), not on the CPU, and concurrent ones share the journal's commits.
const COMMITTERS: usize = 8;

/// Fsyncs each staged file and renames it over its final path (from up to [`COMMITTERS`]
/// threads), so every final name holds a complete, durable file, the old one or the new
/// one; the caller fsyncs the folder once after. On an error the files not yet renamed are
/// removed and the first error is returned.
pub fn commit(staged: Staged) -> Result<()> {
    if staged.is_empty() {
        return Ok(());
    }
    let chunk = staged.len().div_ceil(COMMITTERS);
    let results: Vec<Result<()>> = std::thread::scope(|s| {
        let handles: Vec<_> = staged
            .chunks(chunk)
            .map(|c| {
                s.spawn(move || {
                    for (k, (tmp, path)) in c.iter().enumerate() {
                        let done = File::open(tmp)
                            .and_then(|f| f.sync_all())
                            .and_then(|()| fs::rename(tmp, path));
                        if let Err(e) = done {
                            discard(&c[k..]);
                            return Err(Error::io(path, e));
                        }
                    }
                    Ok(())
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
            .collect()
    });
    results.into_iter().collect()
}

/// Removes staged files (best effort).
pub fn discard(staged: &[(PathBuf, PathBuf)]) {
    for (tmp, _) in staged {
        let _ = fs::remove_file(tmp);
    }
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

/// Writes `bytes` to a fresh temporary name beside `path`; returns that name.
fn write_temp(path: &Path, bytes: &[u8]) -> Result<PathBuf> {
    let tmp = temp_path(path);
    let done = OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&tmp)
        .and_then(|mut f| f.write_all(bytes));
    match done {
        Ok(()) => Ok(tmp),
        Err(e) => {
            let _ = fs::remove_file(&tmp);
            Err(Error::io(path, e))
        }
    }
}
