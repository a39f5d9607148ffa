//! Figures of the spread over sampled axes (docs/field_spread.md), drawn only for studies
//! with a sampled axis (a `<column>_sample` column in runs.parquet):
//!
//! - `spread_ecdf`: empirical cumulative distributions of the peak force and of the impact
//!   noise dB(A), one staircase per group of the non-sampled parameters (speed, wear
//!   state, …: the groups of `summary.parquet`, [`crate::store::summary`]); the share of
//!   runs at or below a value is read off directly, p5/p50/p95 where the curve crosses
//!   0.05/0.5/0.95;
//! - `dip_shift`: the effective dip angle of each run's wheel against its lateral shift
//!   (`vehicle_lateral_shift_mm`), one line per group without the speed (the trajectory is
//!   quasi-static: speed does not change it).

use super::axis::Axis;
use super::group::extra_text;
use super::lines::{Layout, Line, LineFigure, Marker, Panel};
use super::series::{extent, padded};
use super::style;
use crate::store::summary::{group_columns, SAMPLE_SUFFIX};
use crate::store::{ExtraValue, RunRow};

/// File stems.
pub const ECDF_STEM: &str = "spread_ecdf";
pub const DIP_STEM: &str = "dip_shift";
/// Names in the list of figures not drawn.
pub const ECDF_FIGURE: &str = "distributions of peak force and impact noise";
pub const DIP_FIGURE: &str = "effective dip angle against lateral shift";
pub const ECDF_TITLE: &str = "Spread over the sampled wheels";
pub const DIP_TITLE: &str = "Effective dip angle against lateral shift";
pub const ECDF_CAPTION: &str = "Empirical cumulative distribution of the peak contact force \
and of the impact noise over the sampled runs, one staircase per combination of the other \
parameters (speed, wear, …): the share of runs at or below a value.";
pub const DIP_CAPTION: &str = "Dip angle of each wheel's quasi-static trajectory over the one \
designed crossing against its lateral shift, one line per combination of the other \
parameters but speed.";

/// The lateral shift column of a sampled study.
const SHIFT: &str = "vehicle_lateral_shift_mm";

/// True when `r` is draw 0 of every sampled axis (or the study has none).
pub fn first_draw(r: &RunRow) -> bool {
    r.extra
        .iter()
        .all(|(n, v)| !n.ends_with(SAMPLE_SUFFIX) || *v == ExtraValue::Int64(0))
}

/// True when the runs have a sampled axis.
pub fn sampled(rows: &[&RunRow]) -> bool {
    rows.iter()
        .any(|r| r.extra.iter().any(|(n, _)| n.ends_with(SAMPLE_SUFFIX)))
}

/// A run's value of a group column, as text.
fn value(r: &RunRow, c: &str) -> String {
    match c {
        "speed_kmh" => format!("{} km/h", r.speed_kmh),
        "dip_angle_mrad" => format!("{} mrad", r.dip_angle_mrad),
        "move" => r.r#move.clone(),
        "wheel" => format!("{} wheel", r.wheel),
        "contact" => r.contact.clone(),
        _ => r
            .extra
            .iter()
            .find(|(n, _)| n == c)
            .map_or(String::from("—"), |(n, v)| {
                format!("{n} = {}", extra_text(v))
            }),
    }
}

/// Groups of `rows` by the `columns` that vary among them: (label, members), first-seen order.
fn groups<'a>(rows: &[&'a RunRow], columns: &[String]) -> Vec<(String, Vec<&'a RunRow>)> {
    let varying: Vec<&String> = columns
        .iter()
        .filter(|c| {
            let first = rows.first().map(|r| value(r, c));
            rows.iter().any(|r| Some(value(r, c)) != first)
        })
        .collect();
    let mut out: Vec<(String, Vec<&RunRow>)> = Vec::new();
    for r in rows {
        let label = varying
            .iter()
            .map(|c| value(r, c))
            .collect::<Vec<_>>()
            .join(", ");
        match out.iter_mut().find(|(l, _)| *l == label) {
            Some((_, m)) => m.push(r),
            None => out.push((label, vec![r])),
        }
    }
    out
}

/// The staircase of the empirical distribution of `values`: at each sorted value the share
/// rises from i/n to (i + 1)/n.
pub fn ecdf(values: &[f64]) -> Vec<(f64, f64)> {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    let n = v.len() as f64;
    v.iter()
        .enumerate()
        .flat_map(|(i, &x)| [(x, i as f64 / n), (x, (i + 1) as f64 / n)])
        .collect()
}

/// The ECDF figure; Err: why it cannot be drawn.
pub fn build_ecdf(ok: &[&RunRow]) -> Result<LineFigure, String> {
    let columns = group_columns(ok.iter().copied());
    let gs = groups(ok, &columns);
    let mut panels = Vec::new();
    type Get = fn(&RunRow) -> Option<f64>;
    let quantities: [(&str, &str, Get); 2] = [
        ("Peak contact force", "Peak force (kN)", |r| {
            r.peak_force_n.map(|f| f * 1e-3)
        }),
        ("Impact noise", "Impact noise (dB(A) re 20 µPa)", |r| {
            r.impact_noise_dba
        }),
    ];
    for (caption, desc, get) in quantities {
        let lines: Vec<Line> = gs
            .iter()
            .enumerate()
            .filter_map(|(i, (label, members))| {
                let v: Vec<f64> = members.iter().filter_map(|r| get(r)).collect();
                (v.len() >= 2).then(|| {
                    let label = if label.is_empty() { "all runs" } else { label };
                    Line::new(label, style::series_color(i), ecdf(&v))
                })
            })
            .collect();
        if lines.is_empty() {
            continue;
        }
        let (lo, hi) = extent(lines.iter().flat_map(|l| l.points.iter().map(|p| p.0)))
            .ok_or("no finite value")?;
        panels.push(Panel {
            caption: caption.into(),
            x: Axis::linear(desc, padded(lo, hi, 0.05), style::Y_TICKS),
            y: Axis::linear("Share of runs at or below", (0.0, 1.0), 5),
            lines,
        });
    }
    if panels.is_empty() {
        return Err("no group has two runs with a peak force or an impact noise level".into());
    }
    Ok(LineFigure {
        title: ECDF_TITLE.into(),
        size: style::SWEEP_SIZE,
        layout: Layout::Row,
        panels,
    })
}

/// The dip-shift figure; Err: why it cannot be drawn.
pub fn build_dip(ok: &[&RunRow]) -> Result<LineFigure, String> {
    let shift = |r: &RunRow| match r.extra.iter().find(|(n, _)| n == SHIFT) {
        Some((_, ExtraValue::Float64(x))) => Some(*x),
        Some((_, ExtraValue::Int64(i))) => Some(*i as f64),
        _ => None,
    };
    let with: Vec<&RunRow> = ok
        .iter()
        .copied()
        .filter(|r| shift(r).is_some() && r.effective_dip_angle_mrad.is_some())
        .collect();
    if with.is_empty() {
        return Err(format!(
            "no run with both {SHIFT} (swept) and an effective dip angle (3-D crossing)"
        ));
    }
    let columns: Vec<String> = group_columns(with.iter().copied())
        .into_iter()
        .filter(|c| c != "speed_kmh")
        .collect();
    let lines: Vec<Line> = groups(&with, &columns)
        .into_iter()
        .enumerate()
        .map(|(i, (label, members))| {
            let mut p: Vec<(f64, f64)> = members
                .iter()
                .filter_map(|r| Some((shift(r)?, r.effective_dip_angle_mrad?)))
                .collect();
            p.sort_by(|a, b| a.0.total_cmp(&b.0));
            p.dedup_by(|a, b| a.0 == b.0);
            let label = if label.is_empty() {
                "all runs".into()
            } else {
                label
            };
            Line::new(label, style::series_color(i), p).marker(Marker::Circle(style::MARKER_PX - 2))
        })
        .collect();
    let pts = || lines.iter().flat_map(|l| l.points.iter().copied());
    let (x0, x1) = extent(pts().map(|p| p.0)).ok_or("no finite shift")?;
    let (y0, y1) = extent(pts().map(|p| p.1)).ok_or("no finite dip")?;
    Ok(LineFigure {
        title: DIP_TITLE.into(),
        size: style::SWEEP_SIZE,
        layout: Layout::Row,
        panels: vec![Panel {
            caption: "effective dip angle".into(),
            x: Axis::linear(
                "Lateral shift (mm, + field side)",
                padded(x0, x1, 0.05),
                style::Y_TICKS,
            ),
            y: Axis::linear("Dip angle (mrad)", padded(y0, y1, 0.08), style::Y_TICKS),
            lines,
        }],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ecdf_is_a_staircase_to_one() {
        let s = ecdf(&[3.0, 1.0, 2.0]);
        assert_eq!(
            s,
            [
                (1.0, 0.0),
                (1.0, 1.0 / 3.0),
                (2.0, 1.0 / 3.0),
                (2.0, 2.0 / 3.0),
                (3.0, 2.0 / 3.0),
                (3.0, 1.0)
            ]
        );
    }
}
