//! Figures: one-third octave spectra of `spectra.parquet` (quantities and references as in
//! docs/architecture.md), one figure per train speed, facing and trailing moves as panels:
//!
//! - `force_spectrum_<speed>kmh`: `contact_force`, dB re 1 N;
//! - `roughness_<speed>kmh`: `equivalent_roughness`, dB re 1 µm, with the ISO 3095:2013 rail
//!   roughness limit ([`crate::noise::RoughnessSpectrum::iso3095_limit`]) converted to
//!   frequency at the figure's speed V, f = V/λ (all lines of a figure share V, so one
//!   limit curve holds for all of them; the x axis stays frequency like the other spectra);
//! - `noise_spectrum_<speed>kmh`: `impact_pressure_a`, dB(A) re 20 µPa, with the rolling
//!   noise of the same speed (`rolling_pressure_a`, near-black, square markers; one line
//!   per distinct rolling spectrum, usually one).
//!
//! Lines: one per sweep series (dip angle, and wheel / contact / swept fields when they
//! vary; [`super::group::series_key`]), coloured as in the figures against speed,
//! flexible wheels dashed. Readability rules with many jobs:
//! - at most [`style::MAX_FIGURES_PER_KIND`] speeds get a figure, evenly spread with the
//!   slowest and fastest included ([`pick_even`]); the others are named in a note;
//! - at most [`style::MAX_LINES`] series per figure: beyond it, the series of an evenly
//!   spread subset of the dip angles (smallest and largest kept) are drawn, the largest
//!   subset that fits; the caption names the dip angles drawn;
//! - levels more than `floor_db` below the highest drawn level are cut off (A-weighting
//!   takes the lowest bands far down); one y range for all speeds of a kind, so the
//!   figures compare at a glance.

use super::axis::Axis;
use super::group::{moves, num, series_key, series_label, Varies};
use super::lines::{panels_on, Layout, Line, LineFigure, Marker, Stroke};
use super::series::{extent, padded, pick_even, speeds_to_draw};
use super::style;
use crate::noise::rows::{
    CONTACT_FORCE, EQUIVALENT_ROUGHNESS, IMPACT_PRESSURE_A, ROLLING_PRESSURE_A,
};
use crate::noise::RoughnessSpectrum;
use crate::plot::data::SpectraTable;
use crate::store::RunRow;

/// A reference curve drawn over the series.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Overlay {
    None,
    /// The ISO 3095 limit at the figure's speed.
    Iso3095,
    /// The rolling noise of the figure's speed.
    Rolling,
}

/// What one kind of spectrum figure draws.
#[derive(Debug, Clone, Copy)]
pub struct Kind {
    /// Name in the list of figures not drawn.
    pub figure: &'static str,
    /// `spectra.parquet` quantity of the lines.
    pub quantity: &'static str,
    /// File stem prefix (`<stem>_<speed>kmh`).
    pub stem: &'static str,
    pub title: &'static str,
    pub y_desc: &'static str,
    /// Caption text before the speed-specific part.
    pub caption: &'static str,
    pub overlay: Overlay,
    /// Levels this far below the highest drawn level are not drawn (dB).
    pub floor_db: f64,
}

/// Description of every frequency axis of the spectra.
pub const X_DESC: &str = "One-third octave band centre frequency (Hz)";

/// Contact-force spectra.
pub const FORCE: Kind = Kind {
    figure: "contact-force spectra (one-third octaves)",
    quantity: CONTACT_FORCE,
    stem: "force_spectrum",
    title: "Contact force spectrum",
    y_desc: "Contact force level (dB re 1 N)",
    caption: "Dynamic contact force in one-third octave bands over the impact window, one \
              line per dip angle, facing and trailing moves as panels (flexible wheels dashed).",
    overlay: Overlay::None,
    floor_db: 80.0,
};

/// Equivalent roughness with the ISO 3095 limit.
pub const ROUGHNESS: Kind = Kind {
    figure: "equivalent roughness with the ISO 3095 limit",
    quantity: EQUIVALENT_ROUGHNESS,
    stem: "roughness",
    title: "Equivalent roughness",
    y_desc: "Equivalent roughness level (dB re 1 µm)",
    caption: "Equivalent roughness: the roughness that would excite the computed contact \
              force through the rail, wheel and contact receptances, one line per dip angle. \
              Dotted grey: the ISO 3095:2013 rail roughness limit, its wavelengths λ heard at \
              f = V/λ at this speed V.",
    overlay: Overlay::Iso3095,
    floor_db: 80.0,
};

/// Impact noise with rolling noise.
pub const NOISE: Kind = Kind {
    figure: "impact and rolling noise spectra",
    quantity: IMPACT_PRESSURE_A,
    stem: "noise_spectrum",
    title: "Impact and rolling noise",
    y_desc: "Sound pressure level (dB(A) re 20 µPa)",
    caption: "A-weighted sound pressure at the receiver of the impact (averaged over \
              noise.window_s), one line per dip angle; near-black with squares: the rolling \
              noise of the same train on plain track at this speed.",
    overlay: Overlay::Rolling,
    floor_db: 60.0,
};

/// One figure planned.
pub struct SpectrumPlot {
    pub stem: String,
    pub title: String,
    pub caption: String,
    pub figure: LineFigure,
}

/// Finite (band, level) pairs of a job's quantity.
fn finite(table: &SpectraTable, job: &str, quantity: &str) -> Vec<(f64, f64)> {
    table
        .levels(job, quantity)
        .into_iter()
        .filter(|(f, l)| f.is_finite() && *f > 0.0 && l.is_finite())
        .collect()
}

/// The ISO 3095 limit at speed `v_kmh` as (f Hz, level dB), by frequency.
pub fn iso3095_at(v_kmh: f64) -> Vec<(f64, f64)> {
    let lim = RoughnessSpectrum::iso3095_limit();
    let v = v_kmh / 3.6;
    let mut pts: Vec<(f64, f64)> = lim
        .wavelengths_m()
        .iter()
        .zip(lim.levels_db())
        .map(|(w, l)| (v / w, *l))
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    pts
}

/// The dip angles whose series are drawn (all, or the subset of the module docs) and the
/// series kept, given the series keys with their dip angles in colour order.
fn keep_series(series: &[(String, f64)]) -> (Vec<f64>, Vec<String>) {
    let mut dips: Vec<f64> = series.iter().map(|s| s.1).collect();
    dips.sort_by(f64::total_cmp);
    dips.dedup();
    for k in (1..=dips.len()).rev() {
        let chosen: Vec<f64> = pick_even(dips.len(), k).iter().map(|&i| dips[i]).collect();
        let kept: Vec<String> = series
            .iter()
            .filter(|s| chosen.contains(&s.1))
            .map(|s| s.0.clone())
            .collect();
        if kept.len() <= style::MAX_LINES || k == 1 {
            let kept = kept.into_iter().take(style::MAX_LINES).collect();
            return (chosen, kept);
        }
    }
    (Vec::new(), Vec::new())
}

/// Plans the figures of `kind` over the ok jobs `ok`; `color` is a job's palette index.
/// Err: why none can be drawn. The note names speeds left out.
pub fn plan(
    kind: &Kind,
    ok: &[&RunRow],
    table: &SpectraTable,
    color: &dyn Fn(&RunRow) -> usize,
) -> Result<(Vec<SpectrumPlot>, Option<String>), String> {
    let with: Vec<&RunRow> = ok
        .iter()
        .copied()
        .filter(|r| !finite(table, &r.job_id, kind.quantity).is_empty())
        .collect();
    if with.is_empty() {
        return Err(format!(
            "spectra.parquet has no {} rows for the ok jobs",
            kind.quantity
        ));
    }
    let varies = Varies::of(with.iter().copied());
    let (speeds, picked) = speeds_to_draw(&with, style::MAX_FIGURES_PER_KIND);
    let note = (picked.len() < speeds.len()).then(|| {
        let left: Vec<String> = speeds
            .iter()
            .filter(|s| !picked.contains(s))
            .map(|s| num(*s))
            .collect();
        format!(
            "{}: drawn for {} of {} speeds (evenly spread); not drawn for {} km/h",
            kind.figure,
            picked.len(),
            speeds.len(),
            left.join(", ")
        )
    });

    // Lines of every figure first, then one y range for all of them.
    struct Planned {
        speed: f64,
        panels: Vec<(String, Vec<Line>)>,
        dips_note: Option<String>,
    }
    let mut planned = Vec::new();
    for &v in &picked {
        let at: Vec<&RunRow> = with.iter().copied().filter(|r| r.speed_kmh == v).collect();
        let mut series: Vec<(String, f64, usize)> = Vec::new();
        for r in &at {
            let k = series_key(r);
            if !series.iter().any(|s| s.0 == k) {
                series.push((k, r.dip_angle_mrad, color(r)));
            }
        }
        series.sort_by_key(|s| s.2);
        let keys: Vec<(String, f64)> = series.iter().map(|s| (s.0.clone(), s.1)).collect();
        let (dips, kept) = keep_series(&keys);
        let all_dips = {
            let mut d: Vec<f64> = keys.iter().map(|s| s.1).collect();
            d.sort_by(f64::total_cmp);
            d.dedup();
            d
        };
        let dips_note = (kept.len() < keys.len()).then(|| {
            let d: Vec<String> = dips.iter().map(|d| num(*d)).collect();
            let a: Vec<String> = all_dips.iter().map(|d| num(*d)).collect();
            format!(
                "Lines for dip angles {} of {} mrad (at most {} lines).",
                d.join(", "),
                a.join(", "),
                style::MAX_LINES
            )
        });
        let overlay = overlay_lines(kind, v, &at, table, varies);
        let mut panels = Vec::new();
        for m in moves(at.iter().copied()) {
            let mut lines = overlay.clone();
            let mut jobs: Vec<&RunRow> = at
                .iter()
                .copied()
                .filter(|r| r.r#move == m && kept.contains(&series_key(r)))
                .collect();
            jobs.sort_by_key(|r| color(r));
            for r in jobs {
                let line = Line::new(
                    series_label(r, varies),
                    style::series_color(color(r)),
                    finite(table, &r.job_id, kind.quantity),
                )
                .marker(Marker::Circle(style::SMALL_MARKER_PX));
                lines.push(if r.wheel == "flexible" {
                    line.stroke(Stroke::Dashed)
                } else {
                    line
                });
            }
            panels.push((format!("{m} move"), lines));
        }
        planned.push(Planned {
            speed: v,
            panels,
            dips_note,
        });
    }
    let series_points = || {
        planned.iter().flat_map(|p| {
            p.panels
                .iter()
                .flat_map(|(_, ls)| ls.iter().flat_map(|l| l.points.iter().copied()))
        })
    };
    let is_limit = |l: &Line| l.label.starts_with("ISO 3095");
    let (f0, f1) = extent(planned.iter().flat_map(|p| {
        p.panels.iter().flat_map(|(_, ls)| {
            ls.iter()
                .filter(|l| !is_limit(l))
                .flat_map(|l| l.points.iter().map(|q| q.0))
        })
    }))
    .ok_or("no finite levels")?;
    let x = Axis::frequency(X_DESC, (f0, f1));
    let (_, top) = extent(series_points().filter(|q| x.contains(q.0)).map(|q| q.1))
        .ok_or("no finite levels")?;
    let (low, _) = extent(
        series_points()
            .filter(|q| x.contains(q.0) && q.1 >= top - kind.floor_db)
            .map(|q| q.1),
    )
    .ok_or("no finite levels")?;
    let y = Axis::linear(kind.y_desc, padded(low, top, 0.06), style::Y_TICKS);
    let plots = planned
        .into_iter()
        .map(|p| {
            let title = format!("{} at {} km/h", kind.title, num(p.speed));
            let mut caption = format!("{} Train speed {} km/h.", kind.caption, num(p.speed));
            if let Some(n) = &p.dips_note {
                caption.push(' ');
                caption.push_str(n);
            }
            SpectrumPlot {
                stem: format!("{}_{}kmh", kind.stem, num(p.speed)),
                figure: LineFigure {
                    title: title.clone(),
                    size: style::SPECTRUM_SIZE,
                    layout: Layout::Row,
                    panels: panels_on(p.panels, &x, &y),
                },
                title,
                caption,
            }
        })
        .collect();
    Ok((plots, note))
}

/// The reference lines of `kind` at speed `v` (drawn first, under the series).
fn overlay_lines(
    kind: &Kind,
    v: f64,
    at: &[&RunRow],
    table: &SpectraTable,
    varies: Varies,
) -> Vec<Line> {
    match kind.overlay {
        Overlay::None => Vec::new(),
        Overlay::Iso3095 => {
            vec![
                Line::new("ISO 3095 limit (f = V/λ)", style::REFERENCE, iso3095_at(v))
                    .stroke(Stroke::Dotted),
            ]
        }
        Overlay::Rolling => {
            let mut seen: Vec<Vec<(f64, f64)>> = Vec::new();
            let mut lines = Vec::new();
            for r in at {
                let pts = finite(table, &r.job_id, ROLLING_PRESSURE_A);
                if pts.is_empty() || seen.contains(&pts) {
                    continue;
                }
                seen.push(pts.clone());
                let mut label = "rolling noise".to_string();
                if varies.wheel {
                    label.push_str(&format!(", {} wheel", r.wheel));
                }
                if varies.contact || varies.extras {
                    let mut s = series_label(r, varies);
                    if let Some(i) = s.find(", ") {
                        s = s[i + 2..].to_string();
                        label.push_str(&format!(" ({s})"));
                    }
                }
                let line = Line::new(label, style::INK, pts).marker(Marker::Square(3));
                lines.push(if r.wheel == "flexible" {
                    line.stroke(Stroke::Dashed)
                } else {
                    line
                });
            }
            lines
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_iso_limit_moves_with_speed_as_f_equals_v_over_lambda() {
        let a = iso3095_at(36.0); // 10 m/s
        let b = iso3095_at(72.0);
        assert_eq!(a.len(), 22);
        // λ = 10 cm (4.9 dB) is heard at 100 Hz at 10 m/s and at 200 Hz at 20 m/s.
        let at =
            |p: &[(f64, f64)], f: f64| p.iter().find(|q| (q.0 - f).abs() < 1e-9 * f).map(|q| q.1);
        assert_eq!(at(&a, 100.0), Some(4.9));
        assert_eq!(at(&b, 200.0), Some(4.9));
        assert!(a.windows(2).all(|w| w[0].0 < w[1].0));
        // Long wavelengths (low frequencies) carry the highest limit.
        assert_eq!(a[0].1, 17.1);
    }

    #[test]
    fn too_many_series_keep_an_even_subset_of_dip_angles() {
        let s: Vec<(String, f64)> = (0..12)
            .map(|i| (format!("k{i}"), (i % 6) as f64 * 6.0 + 6.0))
            .collect(); // 6 dips × 2 wheels
        let (dips, kept) = keep_series(&s);
        assert_eq!(dips, vec![6.0, 18.0, 24.0, 36.0]);
        assert_eq!(kept.len(), 8);
        let few: Vec<(String, f64)> = (0..3).map(|i| (format!("k{i}"), i as f64)).collect();
        assert_eq!(keep_series(&few).1.len(), 3);
    }
}
