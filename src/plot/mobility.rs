//! Figure `mobility`: the point mobilities that meet at the wheel–rail contact, magnitude
//! |Y| in m/(N·s) on logarithmic axes against frequency, Y = jω·α (α the receptance, m/N):
//!
//! - the rail at the transition x_t = `crossing.transition_x_m` (where the noise stage puts
//!   the impact): [`TrackModel::from_config`] + [`TrackModel::receptance_sweep`] on a coarse
//!   grid of [`TRACK_POINTS_PER_DECADE`] points per decade (FE track: one banded solve per
//!   frequency, a few ms each; the lumped track in closed form);
//! - the rigid wheel on its primary suspension, α = 1/(k − ω²m + jωc)
//!   ([`crate::wheel::RigidWheel::from_config`]);
//! - the flexible wheel (rigid body plus the axisymmetric FE modes,
//!   [`crate::wheel::flexible_from_study`], [`crate::wheel::mobility_table`]), drawn only when
//!   its modal model is already in the cache (a run with `wheel = "flexible"` or
//!   `railimpact wheel modes` puts it there; computing it takes tens of seconds, too long
//!   for a plot): else the figure says so. Its grid is fine ([`WHEEL_POINTS_PER_DECADE`])
//!   plus every natural frequency and its half-power points, so that the lightly damped
//!   peaks are drawn at their height;
//! - the contact spring, Y_C = jω/k_H (`contact.hertz_stiffness_kn_per_mm`), for scale.
//!
//! One line per distinct track (swept `track.*` fields, or x_t) and per distinct wheel
//! (swept `vehicle.*` fields), at most [`style::MAX_LINES`] of each; flexible dashed.

use std::path::{Path, PathBuf};

use num_complex::Complex64 as C64;

use super::axis::Axis;
use super::lines::{Layout, Line, LineFigure, Panel, Stroke};
use super::resolved::{distinct, labels, Resolved};
use super::style;
use crate::cache::{Cache, CacheKey};
use crate::study::StudyFile;
use crate::track::TrackModel;
use crate::wheel::{
    cache_inputs, flexible_from_study, mobility_table, section_from_study, RigidWheel, CACHE_KIND,
    WHEEL_FORMAT_VERSION,
};

/// Name in the list of figures not drawn.
pub const FIGURE: &str = "track and wheel mobilities";
/// File stem.
pub const STEM: &str = "mobility";
/// Figure title.
pub const TITLE: &str = "Point mobilities at the wheel–rail contact";
/// Frequency range of the figure (Hz).
pub const F_MIN_HZ: f64 = 10.0;
pub const F_MAX_HZ: f64 = 5000.0;
/// Track receptances per decade (coarse: the track's response is smooth).
pub const TRACK_POINTS_PER_DECADE: usize = 100;
/// Wheel mobilities per decade (cheap closed forms).
pub const WHEEL_POINTS_PER_DECADE: usize = 400;

/// `per_decade` log-spaced frequencies over [`F_MIN_HZ`, `F_MAX_HZ`].
pub fn log_grid(per_decade: usize) -> Vec<f64> {
    let decades = (F_MAX_HZ / F_MIN_HZ).log10();
    let n = (decades * per_decade as f64).ceil() as usize;
    (0..=n)
        .map(|i| F_MIN_HZ * 10f64.powf(decades * i as f64 / n as f64))
        .collect()
}

/// Rail point mobility jω·α(x_t, x_t) of the job study `f` at `freqs_hz` (m/(N·s)).
pub fn track_mobility(
    f: &StudyFile,
    dir: &Path,
    origin: &str,
    freqs_hz: &[f64],
) -> crate::Result<Vec<C64>> {
    let track = TrackModel::from_config(&f.track, dir, origin)?;
    let x = f.crossing.transition_x_m;
    let alpha = track.receptance_sweep(freqs_hz, x, x)?;
    Ok(freqs_hz
        .iter()
        .zip(alpha)
        .map(|(&fr, a)| C64::new(0.0, 2.0 * std::f64::consts::PI * fr) * a)
        .collect())
}

/// Rigid-wheel mobility jω/(k − ω²m + jωc) of `f` at `freqs_hz` (m/(N·s)).
pub fn rigid_wheel_mobility(f: &StudyFile, freqs_hz: &[f64]) -> Vec<C64> {
    let w = RigidWheel::from_config(&f.vehicle);
    freqs_hz
        .iter()
        .map(|&fr| {
            let om = 2.0 * std::f64::consts::PI * fr;
            C64::new(0.0, om) * w.receptance(om)
        })
        .collect()
}

/// Where the cache keeps the flexible wheel's modal model of `f`.
pub fn wheel_entry(f: &StudyFile, dir: &Path, origin: &str, root: &Path) -> crate::Result<PathBuf> {
    let (section, settings) = section_from_study(&f.vehicle, dir, origin)?;
    let key = CacheKey::new(
        CACHE_KIND,
        WHEEL_FORMAT_VERSION,
        cache_inputs(&section, &settings),
    );
    Ok(root.join(&key.kind).join(&key.hash))
}

/// The flexible wheel's (frequency, mobility) pairs when its modal model is in the cache at
/// `root`; Err: why not drawn.
pub fn flexible_wheel_mobility(
    f: &StudyFile,
    dir: &Path,
    origin: &str,
    root: &Path,
) -> Result<Vec<(f64, C64)>, String> {
    let entry = wheel_entry(f, dir, origin, root).map_err(|e| e.to_string())?;
    if !entry.is_dir() {
        return Err(format!(
            "its modal model is not in the cache {} (a run with wheel = \"flexible\" or \
             `railimpact wheel modes` computes it)",
            root.display()
        ));
    }
    let cache = Cache::open(root).map_err(|e| format!("the cache cannot be opened: {e}"))?;
    let (wheel, _, _) =
        flexible_from_study(&cache, &f.vehicle, dir, origin).map_err(|e| e.to_string())?;
    let mut freqs = log_grid(WHEEL_POINTS_PER_DECADE);
    for m in &wheel.modes {
        let fk = m.omega / (2.0 * std::f64::consts::PI);
        for g in [1.0 - m.zeta, 1.0, 1.0 + m.zeta] {
            freqs.push(fk * g);
        }
    }
    freqs.retain(|f| (F_MIN_HZ..=F_MAX_HZ).contains(f));
    freqs.sort_by(f64::total_cmp);
    freqs.dedup();
    Ok(mobility_table(&wheel, &freqs)
        .into_iter()
        .map(|r| (r.frequency_hz, r.flexible))
        .collect())
}

/// (frequency, |Y|) points.
fn magnitudes(freqs: &[f64], y: &[C64]) -> Vec<(f64, f64)> {
    freqs.iter().zip(y).map(|(&f, y)| (f, y.norm())).collect()
}

/// " (label)" or "".
fn suffix(label: &str) -> String {
    if label.is_empty() {
        String::new()
    } else {
        format!(" ({label})")
    }
}

/// Builds the figure from the resolved study; `cache_root` is where the flexible wheel's
/// modal model is looked for. Returns the figure and notes (what was left out and why);
/// Err: why nothing can be drawn.
pub fn build(res: &Resolved, cache_root: &Path) -> Result<(LineFigure, Vec<String>), String> {
    let (dir, origin) = (res.dir(), res.origin());
    if res.jobs.is_empty() {
        return Err("the resolved study has no jobs".into());
    }
    let mut notes = Vec::new();
    let mut lines = Vec::new();
    let track_grid = log_grid(TRACK_POINTS_PER_DECADE);
    let tracks = distinct(&res.jobs, |j| {
        serde_json::json!({"track": j.file.track, "x": j.file.crossing.transition_x_m}).to_string()
    });
    let track_labels = labels(&tracks, |p| {
        p.starts_with("track.") || p == "crossing.transition_x_m"
    });
    for (i, ((_, jobs), label)) in tracks.iter().zip(&track_labels).enumerate() {
        if i == style::MAX_LINES {
            notes.push(format!(
                "mobilities: {} of {} tracks drawn",
                style::MAX_LINES,
                tracks.len()
            ));
            break;
        }
        let f = &jobs[0].file;
        let kind = match f.track.kind {
            crate::study::TrackKind::Fe => "FE",
            crate::study::TrackKind::Lumped => "lumped",
        };
        match track_mobility(f, dir, &origin, &track_grid) {
            Ok(y) => lines.push(
                Line::new(
                    format!(
                        "rail at x_t = {} m, {kind} track{}",
                        super::group::num(f.crossing.transition_x_m),
                        suffix(label)
                    ),
                    style::series_color(i),
                    magnitudes(&track_grid, &y),
                )
                .width(3),
            ),
            Err(e) => notes.push(format!("track mobility not drawn: {e}")),
        }
    }
    let wheel_grid = log_grid(WHEEL_POINTS_PER_DECADE);
    let wheels = distinct(&res.jobs, |j| {
        let v = &j.file.vehicle;
        serde_json::json!({
            "rigid": [v.unsprung_mass_kg, v.primary_stiffness_mn_per_m, v.primary_damping_kns_per_m],
            "flexible": [&v.wheel_geometry, &v.wheel_outline, v.wheel_modes_max_hz,
                         v.wheel_mesh_size_m, v.wheel_damping_ratio],
        })
        .to_string()
    });
    let wheel_labels = labels(&wheels, |p| {
        p.starts_with("vehicle.") && p != "vehicle.speed_kmh" && p != "vehicle.move"
    });
    let any_flexible = res
        .jobs
        .iter()
        .any(|j| j.file.vehicle.wheel == crate::study::WheelModel::Flexible);
    let offset = tracks.len().min(style::MAX_LINES);
    let mut rigid_seen: Vec<String> = Vec::new();
    for (i, ((_, jobs), label)) in wheels.iter().zip(&wheel_labels).enumerate() {
        if i == style::MAX_LINES {
            notes.push(format!(
                "mobilities: {} of {} wheels drawn",
                style::MAX_LINES,
                wheels.len()
            ));
            break;
        }
        let f = &jobs[0].file;
        let color = style::series_color(offset + i);
        let v = &f.vehicle;
        let rigid_key = format!(
            "{}|{}|{}",
            v.unsprung_mass_kg, v.primary_stiffness_mn_per_m, v.primary_damping_kns_per_m
        );
        if !rigid_seen.contains(&rigid_key) {
            rigid_seen.push(rigid_key);
            lines.push(Line::new(
                format!("rigid wheel{}", suffix(label)),
                color,
                magnitudes(&wheel_grid, &rigid_wheel_mobility(f, &wheel_grid)),
            ));
        }
        match flexible_wheel_mobility(f, dir, &origin, cache_root) {
            Ok(pts) => lines.push(
                Line::new(
                    format!("flexible wheel{}", suffix(label)),
                    color,
                    pts.into_iter().map(|(f, y)| (f, y.norm())).collect(),
                )
                .stroke(Stroke::Dashed),
            ),
            Err(why) => {
                let used = if any_flexible {
                    ""
                } else {
                    " (no job used wheel = \"flexible\")"
                };
                notes.push(format!(
                    "flexible wheel mobility not drawn{}{used}: {why}; the rigid wheel is drawn",
                    suffix(label)
                ));
            }
        }
    }
    let mut k_seen: Vec<f64> = Vec::new();
    for j in &res.jobs {
        let k = j.file.contact.hertz_stiffness_kn_per_mm;
        if k_seen.contains(&k) || k_seen.len() == 2 || !k.is_finite() || k <= 0.0 {
            continue;
        }
        k_seen.push(k);
        let kh = k * 1e6;
        lines.push(
            Line::new(
                format!("contact spring, k_H = {} kN/mm", super::group::num(k)),
                style::REFERENCE,
                wheel_grid
                    .iter()
                    .map(|&f| (f, 2.0 * std::f64::consts::PI * f / kh))
                    .collect(),
            )
            .stroke(Stroke::Dotted),
        );
    }
    let values: Vec<f64> = lines
        .iter()
        .flat_map(|l| l.points.iter().map(|p| p.1))
        .filter(|v| v.is_finite() && *v > 0.0)
        .collect();
    let hi = values.iter().copied().fold(f64::NAN, f64::max);
    if !hi.is_finite() {
        return Err(format!(
            "no mobility could be computed: {}",
            notes.join("; ")
        ));
    }
    let lo = values
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min)
        .max(hi * 1e-7);
    let x = Axis::frequency("Frequency (Hz)", (F_MIN_HZ, F_MAX_HZ));
    let y = Axis::log("Mobility magnitude |Y| (m/(N·s))", (lo / 1.5, hi * 1.5));
    Ok((
        LineFigure {
            title: TITLE.into(),
            size: style::MOBILITY_SIZE,
            layout: Layout::Row,
            panels: vec![Panel {
                caption: String::new(),
                x,
                y,
                lines,
            }],
        },
        notes,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grid_spans_the_range_log_evenly() {
        let g = log_grid(10);
        assert!((g[0] - F_MIN_HZ).abs() < 1e-9);
        assert!((g[g.len() - 1] - F_MAX_HZ).abs() < 1e-6);
        let r: Vec<f64> = g.windows(2).map(|w| w[1] / w[0]).collect();
        assert!(r.iter().all(|q| (q - r[0]).abs() < 1e-9));
    }
}
