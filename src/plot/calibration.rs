//! Figure of a track calibration (`railimpact track calibrate --figure`): measured and
//! fitted responses, level 20 lg(|H| / 1 SI unit) in dB above and phase in degrees below,
//! against frequency; one colour per response, the measurement as dots, the fit solid and
//! the start values dotted. Each response is in its own quantity (receptance, mobility or
//! accelerance), named in the legend.

use std::path::Path;

use num_complex::Complex64 as C64;

use super::axis::Axis;
use super::canvas::{render, RenderError};
use super::lines::{Layout, Line, LineFigure, Marker, Panel, Stroke};
use super::style;
use crate::track::calibrate::Fit;
use crate::{Error, Result};

/// Figure size (px).
pub const SIZE: (u32, u32) = (1100, 900);

fn level(f: &[f64], h: &[C64]) -> Vec<(f64, f64)> {
    f.iter()
        .zip(h)
        .map(|(&f, h)| (f, 20.0 * h.norm().log10()))
        .collect()
}

/// (f, phase in degrees), the line broken (a NaN point) where the phase wraps past ±180°.
fn phase(f: &[f64], h: &[C64]) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(f.len());
    for (&f, h) in f.iter().zip(h) {
        let p = h.arg().to_degrees();
        if out.last().is_some_and(|&(_, q)| (p - q).abs() > 180.0) {
            out.push((f, f64::NAN));
        }
        out.push((f, p));
    }
    out
}

/// The figure of `fit`.
pub fn figure(fit: &Fit) -> LineFigure {
    let mut mags = Vec::new();
    let mut phases = Vec::new();
    let (mut flo, mut fhi) = (f64::INFINITY, 0.0f64);
    for (i, r) in fit.responses.iter().enumerate() {
        let m = &r.measured;
        let f = &m.freq_hz;
        flo = flo.min(f[0]);
        fhi = fhi.max(f[f.len() - 1]);
        let color = style::series_color(i);
        let what = format!(
            "{} {:.3}→{:.3} m",
            m.quantity.name(),
            r.at.x_excitation,
            r.at.x_response
        );
        let measured: Vec<C64> = match &m.phase {
            Some(ph) => m
                .magnitude
                .iter()
                .zip(ph)
                .map(|(&a, &p)| C64::from_polar(a, p))
                .collect(),
            None => m.magnitude.iter().map(|&a| C64::new(a, 0.0)).collect(),
        };
        mags.push(
            Line::new(format!("measured, {what}"), color, level(f, &measured))
                .width(1)
                .marker(Marker::Circle(2)),
        );
        mags.push(Line::new(format!("fitted, {what}"), color, level(f, &r.fitted)).width(3));
        mags.push(
            Line::new(
                if i == 0 { "start values" } else { "" },
                color,
                level(f, &r.start),
            )
            .stroke(Stroke::Dotted),
        );
        if m.phase.is_some() {
            phases.push(
                Line::new("", color, phase(f, &measured))
                    .width(1)
                    .marker(Marker::Circle(2)),
            );
        }
        phases.push(Line::new("", color, phase(f, &r.fitted)).width(3));
        phases.push(Line::new("", color, phase(f, &r.start)).stroke(Stroke::Dotted));
    }
    let values: Vec<f64> = mags
        .iter()
        .flat_map(|l| l.points.iter().map(|p| p.1))
        .filter(|v| v.is_finite())
        .collect();
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let x = Axis::frequency("Frequency (Hz)", (flo, fhi));
    LineFigure {
        title: "Track calibration: measured and fitted responses".into(),
        size: SIZE,
        layout: Layout::Column(vec![3, 2]),
        panels: vec![
            Panel {
                caption: String::new(),
                x: x.clone(),
                y: Axis::linear("Level (dB re 1 SI unit)", (lo - 3.0, hi + 3.0), 8),
                lines: mags,
            },
            Panel {
                caption: String::new(),
                x,
                y: Axis::linear("Phase (°)", (-180.0, 180.0), 8),
                lines: phases,
            },
        ],
    }
}

/// Draws the figure of `fit` to `<dir>/<stem>.png` and `.svg`.
pub fn write(fit: &Fit, dir: &Path, stem: &str) -> Result<()> {
    match render(&figure(fit), dir, stem) {
        Ok(()) => Ok(()),
        Err(RenderError::Io(e)) => Err(e),
        Err(RenderError::Draw(why)) => Err(Error::Store(format!("calibration figure: {why}"))),
    }
}
