//! The crossing geometry of a job, as its jobs ran over it, for the trajectory figure and
//! the pressure map (docs/model.md §6): the rails' rigid heights as seen by the wheel on 1 mm
//! rows over the crossing region, the quasi-static trajectory under the static load
//! ([`crate::trajectory::static_trajectory`], Hertz law C_H from F0 and k_H of
//! the study), the dip angle estimated from it
//! ([`crate::trajectory::estimate_dip`]) and its kinks
//! ([`crate::trajectory::kinks`]).
//!
//! The crossing is the jobs' own ([`JobCrossing::load_or_build`]: the generic crossing
//! designed for the study's dip angle with the study's Hertz law, or the measured one),
//! read from the cache where the run left it, built otherwise.
//!
//! - `crossing.kind = "profile-1d"`: the two height functions over the region where they
//!   slope, centred on the two-contact zone, ±[`PROFILE_1D_HALF_M`] at most.
//! - `"generic"`: the whole designed V and [`MARGIN_3D_M`] on each side.
//! - `"measured"`: the slices' whole range.

use crate::cache::Cache;
use crate::contact::HertzContact;
use crate::geometry::crossing::Crossing1d;
use crate::geometry::crossing::CrossingSurface;
use crate::geometry::crossing::RailHeights;
use crate::geometry::Profile;
use crate::pipeline::JobCrossing;
use crate::study::{CrossingKind, StudyFile};
use crate::trajectory::{estimate_dip, kinks, static_trajectory, DipEstimate, Kink, TrajectoryRow};
use std::path::Path;
use std::sync::Arc;

/// Row spacing of the trajectory (m).
pub const ROW_DX_M: f64 = 1e-3;
/// Level track shown before and after the designed V of a generic crossing (m).
pub const MARGIN_3D_M: f64 = 0.1;
/// Largest half-width (m) of the trajectory window of a profile-1d crossing.
pub const PROFILE_1D_HALF_M: f64 = 0.7;

/// The crossing of one job, as the figures need it.
pub struct CrossingGeometry {
    /// Rigid heights of both rails on the trajectory rows.
    pub heights: Crossing1d,
    /// The quasi-static trajectory on the rows of `heights`.
    pub rows: Vec<TrajectoryRow>,
    /// The dip angle estimated from `rows`, or why not.
    pub estimate: Result<DipEstimate, String>,
    /// The kinks of the trajectory (slope changes above 0.5 mrad within 50 mm).
    pub kinks: Vec<Kink>,
    /// The 3-D surface (generic, measured) and the wheel profile; None for profile-1d.
    pub surface: Option<(Arc<dyn CrossingSurface>, Profile)>,
    /// Static load F0 (N).
    pub static_load_n: f64,
}

/// Rows x0, x0 + dx, … up to x1.
fn rows_between(x0: f64, x1: f64, dx: f64) -> Vec<f64> {
    let n = ((x1 - x0) / dx).round().max(1.0) as usize;
    (0..=n).map(|i| x0 + i as f64 * dx).collect()
}

/// The window of a profile-1d crossing: its rows' span (plus 50 mm), within
/// ±[`PROFILE_1D_HALF_M`] of the middle of the two-contact zone (of `transition_x_m` when
/// no row has both rails).
fn profile_1d_window(h: &Crossing1d, transition_x_m: f64) -> (f64, f64) {
    let both: Vec<f64> =
        h.x.iter()
            .enumerate()
            .filter(|(i, _)| h.z[0][*i].is_some() && h.z[1][*i].is_some())
            .map(|(_, &x)| x)
            .collect();
    let centre = match (both.first(), both.last()) {
        (Some(a), Some(b)) => 0.5 * (a + b),
        _ => transition_x_m,
    };
    let (first, last) = (h.x[0] - 0.05, h.x[h.x.len() - 1] + 0.05);
    (
        first.max(centre - PROFILE_1D_HALF_M),
        last.min(centre + PROFILE_1D_HALF_M),
    )
}

/// Builds the geometry of the job study `f` (paths absolute or relative to `dir`);
/// `origin` names the study in errors; the crossing comes from `cache` when given.
/// Err: why it cannot be built.
pub fn build(
    f: &StudyFile,
    dir: &Path,
    origin: &str,
    cache: Option<&Cache>,
) -> Result<CrossingGeometry, String> {
    let text = |e: crate::Error| e.to_string();
    let contact = HertzContact::from_config(&f.vehicle, &f.contact, origin).map_err(text)?;
    let jc = match cache {
        Some(c) => {
            JobCrossing::load_or_build(c, f, dir, origin)
                .map_err(text)?
                .0
        }
        None => JobCrossing::from_study(f, dir, origin).map_err(text)?,
    };
    let h = &jc.heights;
    let (first, last) = (h.x[0], h.x[h.x.len() - 1]);
    let (a, b) = match (f.crossing.kind, &jc.design) {
        (CrossingKind::Profile1d, _) => profile_1d_window(h, f.crossing.transition_x_m),
        (CrossingKind::Generic, Some((v, _))) => {
            (v.start_x() - MARGIN_3D_M, v.end_x() + MARGIN_3D_M)
        }
        _ => jc.surface.as_ref().map_or((first, last), |s| s.x_range()),
    };
    let (a, b) = (a.max(first), b.min(last));
    let xs = rows_between(a, b, ROW_DX_M);
    let z = [0, 1].map(|k| xs.iter().map(|&x| h.heights(x)[k]).collect());
    let heights = Crossing1d { x: xs.clone(), z };
    let rows = static_trajectory(&heights, &contact, &xs);
    let estimate = estimate_dip(&rows).map_err(text);
    let kinks = kinks(&rows);
    let surface = match (jc.surface, jc.wheel_profile) {
        (Some(s), Some(w)) => Some((s, w)),
        _ => None,
    };
    Ok(CrossingGeometry {
        heights,
        rows,
        estimate,
        kinks,
        surface,
        static_load_n: contact.static_load,
    })
}

/// The key of the geometry of a job: the crossing table (its dip angle only where it
/// shapes the crossing: the generic pair and the generic 3-D crossing), the wheel profile,
/// radius and shift, and the Hertz law.
pub fn key(f: &StudyFile) -> String {
    let mut c = f.crossing.clone();
    let labels_only = c.table.is_some() || c.kind == CrossingKind::Measured;
    if labels_only {
        c.dip_angle_mrad = 0.0;
    }
    let v = &f.vehicle;
    serde_json::json!({
        "crossing": c,
        "wheel": [&v.wheel_profile, v.wheel_radius_mm, v.lateral_shift_mm],
        "hertz": [v.static_load_kn, f.contact.hertz_stiffness_kn_per_mm],
    })
    .to_string()
}

/// Whether the dip angle of the study shapes its crossing (else it only labels jobs).
pub fn dip_shapes(f: &StudyFile) -> bool {
    f.crossing.table.is_none() && f.crossing.kind != CrossingKind::Measured
}

/// Whether a swept field changes the geometry ([`key`]), the dip angle left out.
pub fn relevant_field(path: &str) -> bool {
    (path.starts_with("crossing.") && path != "crossing.dip_angle_mrad")
        || matches!(
            path,
            "vehicle.wheel_profile"
                | "vehicle.wheel_radius_mm"
                | "vehicle.lateral_shift_mm"
                | "vehicle.static_load_kn"
                | "contact.hertz_stiffness_kn_per_mm"
        )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::parse_study_str;

    fn study(text: &str) -> StudyFile {
        parse_study_str(text, "t.toml", Path::new("."))
            .unwrap()
            .file
    }

    #[test]
    fn the_generic_pair_gives_back_its_dip_angle() {
        // The pair's envelope changes slope by exactly α at x_t (interaction::crossing1d).
        for dip in [6.0, 12.0, 24.0] {
            let f = study(&format!(
                "[study]\nname = \"t\"\n[crossing]\nkind = \"profile-1d\"\ndip_angle_mrad = {dip}\n"
            ));
            let g = build(&f, Path::new("."), "t.toml", None).unwrap();
            let e = g.estimate.unwrap();
            assert!(
                (e.estimated_dip_angle_mrad - dip).abs() < 0.05 * dip,
                "{dip}: {e:?}"
            );
            assert!((e.transition_x_m - f.crossing.transition_x_m).abs() < 0.01);
            // Forces carry the static load at every row where a rail is present.
            for r in &g.rows {
                let total = r.wing_force_n + r.nose_force_n;
                assert!((total - g.static_load_n).abs() < 1e-6 * g.static_load_n);
            }
            assert!(g.surface.is_none());
            let (a, b) = (g.heights.x[0], g.heights.x[g.heights.x.len() - 1]);
            assert!(
                b - a <= 2.0 * PROFILE_1D_HALF_M + 1e-9 && b - a > 0.6,
                "{a} {b}"
            );
        }
    }

    #[test]
    fn keys_ignore_the_dip_angle_only_where_it_labels() {
        let a = study("[study]\nname = \"t\"\n[crossing]\ndip_angle_mrad = 6\n");
        let b = study("[study]\nname = \"t\"\n[crossing]\ndip_angle_mrad = 12\n");
        assert_ne!(key(&a), key(&b));
        let mut c = a.clone();
        let mut d = b.clone();
        c.crossing.table = Some("geo.csv".into());
        d.crossing.table = Some("geo.csv".into());
        assert_eq!(key(&c), key(&d));
        assert!(dip_shapes(&a) && !dip_shapes(&c));
        assert!(
            relevant_field("crossing.angle_1_in") && !relevant_field("crossing.dip_angle_mrad")
        );
    }
}
