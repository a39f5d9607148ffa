//! Figure `noise_speed`: overall A-weighted impact noise (`impact_noise_dba`, runs.parquet,
//! averaged over `noise.window_s`) against train speed on a logarithmic speed axis (a
//! level growing as N·10 lg V is a straight line), one line per sweep series (dip angle,
//! and wheel / contact / swept fields when they vary), facing and trailing moves as
//! panels; with the rolling noise of the same speeds (`rolling_noise_dba`: near-black,
//! square markers, one line per wheel / contact / swept-field combination that changes it).
//! Colours as in the other figures against speed; flexible wheels dashed.

use super::axis::Axis;
use super::group::{extras_key, moves, series_key, series_label, Varies};
use super::lines::{panels_on, Layout, Line, LineFigure, Marker, Stroke};
use super::series::{extent, padded};
use super::style;
use crate::store::RunRow;

/// File stem of the figure.
pub const STEM: &str = "noise_speed";
/// Name in the list of figures not drawn.
pub const FIGURE: &str = "overall impact noise dB(A) against speed";
/// Figure title.
pub const TITLE: &str = "Impact and rolling noise against speed";
/// Caption in the report.
pub const CAPTION: &str = "Overall A-weighted impact noise at the receiver (averaged over \
noise.window_s) against train speed on a logarithmic axis, one line per dip angle, facing \
and trailing moves as panels; near-black with squares: the rolling noise of the same train \
on plain track at the same speeds.";

/// Speeds labelled on the axis when inside its range (km/h).
const SPEED_TICKS: [f64; 17] = [
    10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 80.0, 100.0, 120.0, 140.0, 160.0, 200.0, 250.0, 300.0,
    350.0, 400.0, 500.0,
];

/// A line being collected: key, the job that names it, (speed, level) points.
type Collected<'a> = (String, &'a RunRow, Vec<(f64, f64)>);

/// Sorted (speed, value) points.
fn sorted(mut p: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    p.sort_by(|a, b| a.0.total_cmp(&b.0));
    p.dedup_by(|a, b| a.0 == b.0);
    p
}

/// Builds the figure over the ok jobs `ok`; `color` is a job's palette index.
/// Err: why it cannot be drawn.
pub fn build(ok: &[&RunRow], color: &dyn Fn(&RunRow) -> usize) -> Result<LineFigure, String> {
    let with: Vec<&RunRow> = ok
        .iter()
        .copied()
        .filter(|r| r.impact_noise_dba.is_some_and(f64::is_finite))
        .collect();
    if with.is_empty() {
        return Err("runs.parquet has no impact_noise_dba values: no noise results".into());
    }
    let varies = Varies::of(with.iter().copied());
    // Rolling noise depends on the speed, the wheel, the contact and the swept fields,
    // not on the crossing: one line per (wheel, contact, extras).
    let mut rolling: Vec<Collected> = Vec::new();
    for r in ok {
        let Some(l) = r.rolling_noise_dba.filter(|l| l.is_finite()) else {
            continue;
        };
        let k = format!("{}|{}|{}", r.wheel, r.contact, extras_key(r));
        match rolling.iter_mut().find(|e| e.0 == k) {
            Some(e) => e.2.push((r.speed_kmh, l)),
            None => rolling.push((k, r, vec![(r.speed_kmh, l)])),
        }
    }
    let rolling_lines: Vec<Line> = rolling
        .into_iter()
        .map(|(_, r, pts)| {
            let mut label = "rolling noise".to_string();
            if varies.wheel {
                label.push_str(&format!(", {} wheel", r.wheel));
            }
            if varies.contact {
                label.push_str(&format!(", {}", r.contact));
            }
            if varies.extras {
                label.push_str(&format!(", {}", extras_key(r)));
            }
            let line = Line::new(label, style::INK, sorted(pts))
                .marker(Marker::Square(style::MARKER_PX - 1));
            if r.wheel == "flexible" {
                line.stroke(Stroke::Dashed)
            } else {
                line
            }
        })
        .collect();
    let mut panels = Vec::new();
    for m in moves(with.iter().copied()) {
        let mut series: Vec<Collected> = Vec::new();
        for r in with.iter().filter(|r| r.r#move == m) {
            let k = series_key(r);
            let p = (r.speed_kmh, r.impact_noise_dba.unwrap_or(f64::NAN));
            match series.iter_mut().find(|s| s.0 == k) {
                Some(s) => s.2.push(p),
                None => series.push((k, r, vec![p])),
            }
        }
        series.sort_by_key(|s| color(s.1));
        let mut lines = rolling_lines.clone();
        for (_, r, pts) in series {
            let c = color(r);
            let line = Line::new(series_label(r, varies), style::series_color(c), sorted(pts))
                .marker(Marker::Circle(style::MARKER_PX));
            lines.push(if r.wheel == "flexible" {
                line.stroke(Stroke::Dashed)
            } else {
                line
            });
        }
        panels.push((format!("{m} move"), lines));
    }
    let all = || {
        panels
            .iter()
            .flat_map(|(_, ls)| ls.iter().flat_map(|l| l.points.iter().copied()))
            .filter(|q| q.0 > 0.0 && q.0.is_finite() && q.1.is_finite())
    };
    let (v0, v1) = extent(all().map(|q| q.0)).ok_or("no finite speed")?;
    let (l0, l1) = extent(all().map(|q| q.1)).ok_or("no finite level")?;
    let speeds: Vec<f64> = all().map(|q| q.0).collect();
    let x = Axis::log_ticks(
        "Train speed (km/h, logarithmic)",
        (v0 / 1.08, v1 * 1.08),
        &SPEED_TICKS,
        &speeds,
    );
    let y = Axis::linear(
        "Overall level (dB(A) re 20 µPa)",
        padded(l0, l1, 0.08),
        style::Y_TICKS,
    );
    Ok(LineFigure {
        title: TITLE.into(),
        size: style::SPECTRUM_SIZE,
        layout: Layout::Row,
        panels: panels_on(panels, &x, &y),
    })
}
