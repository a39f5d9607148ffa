//! The dip angle of a crossing: estimated from a quasi-static trajectory by lines fitted
//! next to the two-contact zone (docs/model.md §6), and for a crossing surface and a wheel
//! from its rigid-touch heights ([`dip_of`]).

use serde::Serialize;

use super::quasi_static::{static_trajectory, TrajectoryRow};
use crate::contact::HertzContact;
use crate::geometry::crossing::CrossingSurface;
use crate::geometry::crossing::{NOSE, WING};
use crate::geometry::line_fit::fit_line;
use crate::geometry::profile::Profile;
use crate::geometry::touch::{crossing_1d_window, XI_SCAN_STEP_M, XI_WINDOW_PER_RADIUS};
use crate::{Error, Result};

/// The dip angle estimated from a quasi-static trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DipEstimate {
    /// Change of slope of the trajectory across the wing-to-nose transition (mrad),
    /// positive for a dip.
    pub estimated_dip_angle_mrad: f64,
    /// Where the nose starts to carry more than the wing (m from the TCP).
    pub transition_x_m: f64,
    /// Length of the zone where both rails carry load (m).
    pub two_contact_length_m: f64,
}

/// Length (m) of the lines fitted to the trajectory on each side of the two-contact zone.
///
/// The wheel's vertical velocity changes at the transition by V·α, so α is the slope
/// change right there; further away the trajectory bends (the contact walks over the
/// curved tread, the nose rises with its head shape) over 0.1–0.3 m. Lines over 50 mm
/// next to the zone measure the local slopes and still average the sub-micrometre ripple
/// of the interpolated sections over at least 25 rows at 2 mm.
pub const DIP_FIT_WINDOW_M: f64 = 0.05;

/// Least-squares slope of (x, z) pairs; `None` for fewer than three points.
fn fit_slope(pts: &[(f64, f64)]) -> Option<f64> {
    fit_line(pts).map(|l| l.slope)
}

/// The dip angle of a quasi-static trajectory (rows sorted by x, facing direction):
///
/// - transition x_t: the first x where the nose's force overtakes the wing's (the sign
///   change of F_nose − F_wing from − to +, linear between rows);
/// - two-contact zone [x_a, x_b]: the run of rows around x_t where both forces are
///   positive, its ends where the lighter force vanishes (the approach, ∝ F^{2/3},
///   extrapolated linearly to zero from the two loaded rows next to the end, kept between
///   the last unloaded and the first loaded row); empty (x_a = x_b = x_t) when no row has
///   both;
/// - lines fitted by least squares to the wheel height on [x_a − W, x_a] (wing only) and
///   [x_b, x_b + W] (nose only), W = [`DIP_FIT_WINDOW_M`]; the dip angle is the right slope
///   minus the left one.
///
/// Errors (numerical): no transition, or fewer than three rows in a window.
pub fn estimate_dip(rows: &[TrajectoryRow]) -> Result<DipEstimate> {
    let num = |m: String| Error::Numerical(format!("dip angle estimate: {m}"));
    let d: Vec<f64> = rows
        .iter()
        .map(|r| r.nose_force_n - r.wing_force_n)
        .collect();
    let k = (1..rows.len())
        .find(|&i| d[i - 1] < 0.0 && d[i] >= 0.0 && rows[i].wheel_z_m.is_finite())
        .ok_or_else(|| num("the nose never takes over from the wing rail".into()))?;
    let (r0, r1) = (&rows[k - 1], &rows[k]);
    let xt = r0.x_m + (r1.x_m - r0.x_m) * (-d[k - 1]) / (d[k] - d[k - 1]);
    let both = |r: &TrajectoryRow| r.wing_force_n > 0.0 && r.nose_force_n > 0.0;
    // Onset of a force between row i (unloaded) and row j (loaded), j + dir the next row
    // into the zone: the approach, ∝ F^{2/3}, extrapolated linearly from rows j and
    // j + dir to zero, kept within [x_i, x_j].
    let onset = |i: usize, j: usize, f: &dyn Fn(&TrajectoryRow) -> f64| -> f64 {
        let k = if j > i { j + 1 } else { j.wrapping_sub(1) };
        let (xi, xj) = (rows[i].x_m, rows[j].x_m);
        let aj = f(&rows[j]).powf(2.0 / 3.0);
        let Some(rk) = rows.get(k).filter(|r| f(r) > 0.0) else {
            return 0.5 * (xi + xj);
        };
        let ak = f(rk).powf(2.0 / 3.0);
        if ak <= aj {
            return 0.5 * (xi + xj);
        }
        let x0 = xj - aj * (rk.x_m - xj) / (ak - aj);
        x0.clamp(xi.min(xj), xi.max(xj))
    };
    let (xa, xb) = if both(r0) || both(r1) {
        let mut a = if both(r0) { k - 1 } else { k };
        while a > 0 && both(&rows[a - 1]) {
            a -= 1;
        }
        let mut b = if both(r1) { k } else { k - 1 };
        while b + 1 < rows.len() && both(&rows[b + 1]) {
            b += 1;
        }
        let xa = if a > 0 {
            onset(a - 1, a, &|r| r.nose_force_n)
        } else {
            rows[a].x_m
        };
        let xb = if b + 1 < rows.len() {
            onset(b + 1, b, &|r| r.wing_force_n)
        } else {
            rows[b].x_m
        };
        (xa, xb)
    } else {
        (xt, xt)
    };
    let window = |lo: f64, hi: f64| -> Vec<(f64, f64)> {
        rows.iter()
            .filter(|r| r.x_m >= lo - 1e-12 && r.x_m <= hi + 1e-12 && r.wheel_z_m.is_finite())
            .map(|r| (r.x_m, r.wheel_z_m))
            .collect()
    };
    let left = fit_slope(&window(xa - DIP_FIT_WINDOW_M, xa)).ok_or_else(|| {
        num(format!(
            "fewer than three rows in [{:.4}, {xa:.4}] m",
            xa - DIP_FIT_WINDOW_M
        ))
    })?;
    let right = fit_slope(&window(xb, xb + DIP_FIT_WINDOW_M)).ok_or_else(|| {
        num(format!(
            "fewer than three rows in [{xb:.4}, {:.4}] m",
            xb + DIP_FIT_WINDOW_M
        ))
    })?;
    Ok(DipEstimate {
        estimated_dip_angle_mrad: (right - left) * 1e3,
        transition_x_m: xt,
        two_contact_length_m: xb - xa,
    })
}

/// Row spacing (m) of the fine trajectory [`dip_of`] fits the dip angle on.
pub const DIP_ROW_DX_M: f64 = 1e-3;

/// The estimated dip angle of a crossing surface for a wheel, under `contact`: rigid
/// heights every 10 mm where both rails may touch (the stations where the nose is present,
/// extended by Ξ, to those where the wing is) to locate the transition, then every
/// [`DIP_ROW_DX_M`] within ±0.15 m of it (more if the two-contact zone needs it), the
/// static trajectory on those rows and [`estimate_dip`].
pub fn dip_of(
    surface: &dyn CrossingSurface,
    wheel: &Profile,
    wheel_radius_m: f64,
    lateral_shift_m: f64,
    contact: &HertzContact,
) -> Result<DipEstimate> {
    let (a, b) = surface.x_range();
    let half = XI_WINDOW_PER_RADIUS * wheel_radius_m;
    let step = XI_SCAN_STEP_M;
    let ja = (a / step).floor() as i64;
    let jb = (b / step).ceil() as i64;
    let present = |j: i64, rail: usize| surface.sections(j as f64 * step).rails[rail].is_some();
    let first_nose = (ja..=jb).find(|&j| present(j, NOSE));
    let last_wing = (ja..=jb).rev().find(|&j| present(j, WING));
    let (lo, hi) = match (first_nose, last_wing) {
        (Some(n), Some(w)) => (n as f64 * step - half, w as f64 * step + half),
        _ => {
            return Err(Error::Numerical(format!(
                "{}: no position has both wing rail and nose",
                surface.describe()
            )))
        }
    };
    if hi <= lo {
        return Err(Error::Numerical(format!(
            "{}: the wing rail ends before the nose starts",
            surface.describe()
        )));
    }
    let coarse = crossing_1d_window(
        surface,
        wheel,
        wheel_radius_m,
        lateral_shift_m,
        lo,
        hi,
        step,
    )?;
    let cx: Vec<f64> = coarse.x.clone();
    let rows = static_trajectory(&coarse, contact, &cx);
    let xt = estimate_transition(&rows).ok_or_else(|| {
        Error::Numerical(format!(
            "{}: the nose never takes over from the wing rail",
            surface.describe()
        ))
    })?;
    let mut span = 0.15;
    for _ in 0..4 {
        let fine = crossing_1d_window(
            surface,
            wheel,
            wheel_radius_m,
            lateral_shift_m,
            xt - span,
            xt + span,
            DIP_ROW_DX_M,
        )?;
        let fx = fine.x.clone();
        let rows = static_trajectory(&fine, contact, &fx);
        let est = estimate_dip(&rows)?;
        let need = 0.5 * est.two_contact_length_m + DIP_FIT_WINDOW_M + 0.02;
        if (est.transition_x_m - xt).abs() + need <= span {
            return Ok(est);
        }
        span = 2.0 * ((est.transition_x_m - xt).abs() + need);
    }
    Err(Error::Numerical(format!(
        "{}: the two-contact zone does not fit the trajectory window",
        surface.describe()
    )))
}

/// The transition of a trajectory (see [`estimate_dip`]), `None` without one.
fn estimate_transition(rows: &[TrajectoryRow]) -> Option<f64> {
    (1..rows.len()).find_map(|i| {
        let (a, b) = (&rows[i - 1], &rows[i]);
        let (da, db) = (
            a.nose_force_n - a.wing_force_n,
            b.nose_force_n - b.wing_force_n,
        );
        (da < 0.0 && db >= 0.0).then(|| a.x_m + (b.x_m - a.x_m) * (-da) / (db - da))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slope_fit_and_dip_errors() {
        let pts: Vec<(f64, f64)> = (0..10).map(|k| (k as f64, 3.0 - 0.5 * k as f64)).collect();
        assert!((fit_slope(&pts).unwrap() + 0.5).abs() < 1e-12);
        assert!(fit_slope(&pts[..2]).is_none());
        // The wing carries everywhere: no transition.
        let rows: Vec<TrajectoryRow> = (0..50)
            .map(|k| TrajectoryRow {
                x_m: k as f64 * 1e-3,
                wheel_z_m: 0.0,
                wing_force_n: 1e5,
                nose_force_n: 0.0,
            })
            .collect();
        assert!(matches!(estimate_dip(&rows), Err(Error::Numerical(_))));
    }
}
