//! The wheel's rigid first touch on each rail of a crossing and the 1-D crossing derived
//! from it (docs/model.md §6, "Quasi-static wheel trajectory"); the quasi-static
//! trajectory under the static load and the dip angle are the next stage,
//! [`crate::trajectory`].
//!
//! **Wheel.** A body of revolution about an axis parallel to y at longitudinal position x
//! (the wheel centre) and height Z + R0, where R0 is the nominal rolling radius and Z the
//! **tread-datum height**: the height of the lowest point of the nominal rolling circle
//! (radius R0, the circle of the profile's datum z_w = 0, at y = u). The wheel profile
//! z_w(η) is in the internal convention (wheel z from the tread datum, up; η lateral in the
//! wheel's frame); the wheel is shifted laterally by u (`lateral_shift_m`, positive towards
//! the field side), so the profile point at track-frame y is η = y − u and the rolling
//! radius there is
//!
//! $$ r(y) = R_0 - z_w(y - u). $$
//!
//! At a longitudinal offset ξ from the wheel centre the lowest point of the wheel's
//! circle of radius r(y) is at
//!
//! $$ z_{wheel}(\xi, y) = Z + R_0 - \sqrt{r(y)^2 - \xi^2}, $$
//!
//! (ξ = 0: z = Z + z_w(y − u)). See [`wheel_surface_z`].
//!
//! **Rigid first touch** on rail k with running surface h_k(x', y) (the section
//! `surface.sections(x').rails[k]`, z by [`Profile::z_at`], the visible envelope, linear
//! between the profile's points): the largest datum height at which wheel and rail touch,
//!
//! $$ Z_k(x) = \max_{y,\ |\xi| \le \Xi} \Big[ h_k(x + \xi, y) - R_0 + \sqrt{r(y)^2 - \xi^2}
//!    \Big], $$
//!
//! over the y where both profiles are defined. The vertical (not normal) gap is used, as in
//! the contact tables: the approach of rail k at datum height Z is δ_k = Z_k − Z (> 0 in
//! compression), and the undeformed gap at (ξ, y) is z_wheel(ξ, y) − h_k(x + ξ, y) ≥ 0 at
//! Z = Z_k with equality at the touching point ([`RigidTouch::y_m`],
//! [`RigidTouch::xi_m`]). On a rail sloping longitudinally by s the touching point lies at
//! ξ* = r·s/√(1 + s²) (about 14 mm for s = 0.03), and Z grows by r(√(1 + s²) − 1) ≈ r·s²/2
//! (0.2 mm for s = 0.03) over the ξ = 0 value: the longitudinal search matters.
//!
//! **Search.** The window is Ξ = [`XI_WINDOW_PER_RADIUS`]·R0 (slopes up to 0.1). For a given
//! ξ the maximum over y of a piecewise-linear rail minus a piecewise-linear wheel lies at a
//! vertex of one of them (the square root bends it by less than ξ²Δr²/(8r³) ≈ 10⁻¹⁵ m between
//! vertices), so it is taken exactly by walking both point lists (`max_over_y`). Over ξ:
//! a scan at the stations ([`XI_SCAN_STEP_M`]), the surface's knots (the slices of a
//! measured crossing, [`CrossingSurface::knots`]) and the window's ends; then Brent's
//! maximisation in the bracket around every scanned local maximum within
//! [`BASIN_TOLERANCE_M`] of the best, to a bracket of [`XI_TOLERANCE_M`] (height error
//! ≪ 0.1 µm: the height is flat to second order at its maximum), keeping the best value
//! evaluated. Refining every near-best basin keeps the height continuous when the touching
//! point jumps from one basin to another; scanning the knots keeps a maximum on a ridge
//! between slices from hiding between two scan points. The result is a deterministic
//! function of its inputs, continuous in x.
//!
//! **Costs** (dev profile, 2 cores): [`rigid_touch`] ≈ 0.9 ms on the generic crossing,
//! ≈ 1.1 ms on the UK crossing; [`crossing_1d`] over 10 m at 1 mm ≈ 1.8 s for either;
//! [`crate::geometry::crossing::GenericCrossing::for_dip_angle`] ≈ 0.5–1 s.

use serde::Serialize;

use super::crossing::{Crossing1d, CrossingSurface, NOSE, SECTION_SPACING_M, WING};
use super::profile::{Profile, ProfileKind};
use crate::{Error, Result};

/// Half-width of the longitudinal search window per unit wheel radius: Ξ = 0.1·R0 covers
/// rail slopes up to ξ*/√(r² − ξ*²) = 0.1 (ten times the steepest wing or nose slopes of
/// interest, ≈ 0.01–0.03).
pub const XI_WINDOW_PER_RADIUS: f64 = 0.1;
/// Step (m) of the initial scan over ξ: the scan visits the stations x' = j·10 mm
/// ([`SECTION_SPACING_M`]) inside the window, the surface's knots and the window's ends. Along ξ the wheel surface
/// curves by 1/R0 (27 µm over ±5 mm), so neighbouring scan points bracket each local
/// maximum of a surface smooth on this scale.
pub const XI_SCAN_STEP_M: f64 = SECTION_SPACING_M;
/// Final bracket (m) of the refinement in ξ.
pub const XI_TOLERANCE_M: f64 = 1e-7;
/// Scanned local maxima within this distance (m) below the best are all refined.
pub const BASIN_TOLERANCE_M: f64 = 100e-6;

/// Where and at which height the rigid wheel first touches one rail.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RigidTouch {
    /// Tread-datum height Z_k (m, up) at first touch: the rail's running-surface height as
    /// seen by the wheel.
    pub height_m: f64,
    /// Lateral position of the touching point (m, track frame: y = u is the wheel's datum).
    pub y_m: f64,
    /// Longitudinal offset of the touching point from the wheel centre (m, + ahead in x).
    pub xi_m: f64,
}

/// Height (m) of the wheel's surface below its axis at track-frame y and longitudinal
/// offset ξ, for tread-datum height `datum_height_m`: Z + R0 − √(r(y)² − ξ²),
/// r(y) = R0 − z_w(y − u). `None` outside the wheel profile or where |ξ| ≥ r.
pub fn wheel_surface_z(
    wheel: &Profile,
    wheel_radius_m: f64,
    lateral_shift_m: f64,
    datum_height_m: f64,
    y: f64,
    xi: f64,
) -> Option<f64> {
    let r = wheel_radius_m - wheel.z_at(y - lateral_shift_m)?;
    let q = r * r - xi * xi;
    (q > 0.0).then(|| datum_height_m + wheel_radius_m - q.sqrt())
}

/// A profile as a y-sorted polyline (its visible envelope): the points themselves when
/// they are y-sorted, else the envelope evaluated at every point's y.
fn as_graph(p: &Profile) -> Vec<(f64, f64)> {
    if p.is_y_sorted() {
        return p.points.clone();
    }
    let mut ys: Vec<f64> = p.points.iter().map(|q| q.0).collect();
    ys.sort_by(f64::total_cmp);
    ys.dedup();
    ys.into_iter()
        .filter_map(|y| p.z_at(y).map(|z| (y, z)))
        .collect()
}

/// The wheel prepared for the search: y-sorted points (η, z_w) and R0.
struct Wheel {
    pts: Vec<(f64, f64)>,
    r0: f64,
    u: f64,
}

impl Wheel {
    fn new(wheel: &Profile, r0: f64, u: f64) -> Self {
        let w = if wheel.kind == ProfileKind::Wheel {
            as_graph(wheel)
        } else {
            as_graph(&wheel.clone().with_kind(ProfileKind::Wheel))
        };
        Wheel { pts: w, r0, u }
    }
}

/// Linear interpolation on a y-sorted polyline, with a moving cursor `i` (the index of the
/// segment's right end); `ys` must be visited in increasing order. At a vertical step the
/// value of the segment the cursor is on.
#[inline]
fn interp(p: &[(f64, f64)], i: &mut usize, y: f64) -> f64 {
    while *i + 1 < p.len() && p[*i].0 < y {
        *i += 1;
    }
    let (y1, z1) = p[*i];
    if *i == 0 {
        return z1;
    }
    let (y0, z0) = p[*i - 1];
    if y1 > y0 {
        z0 + (y - y0) / (y1 - y0) * (z1 - z0)
    } else {
        z0.max(z1)
    }
}

/// max over y of f(y) = h(y) − R0 + √(r(y)² − ξ²) for a y-sorted rail polyline `rail` and
/// the prepared wheel: the value and its y, evaluated at every vertex of either polyline in
/// their common y range (the exact maximum of the piecewise-linear difference). `None`
/// when the ranges do not overlap.
fn max_over_y_graph(rail: &[(f64, f64)], w: &Wheel, xi: f64) -> Option<(f64, f64)> {
    let wp = &w.pts;
    if rail.len() < 2 || wp.len() < 2 {
        return None;
    }
    let (ylo, yhi) = (
        rail[0].0.max(wp[0].0 + w.u),
        rail[rail.len() - 1].0.min(wp[wp.len() - 1].0 + w.u),
    );
    if ylo > yhi {
        return None;
    }
    let xi2 = xi * xi;
    let r0 = w.r0;
    let val = |h: f64, zw: f64| {
        let r = r0 - zw;
        let q = r * r - xi2;
        if q > 0.0 {
            h - r0 + q.sqrt()
        } else {
            f64::NEG_INFINITY
        }
    };
    let mut best = (f64::NEG_INFINITY, ylo);
    // Rail vertices (and the overlap's ends), wheel z by cursor.
    let mut iw = 0usize;
    let mut ir = 0usize;
    let consider = |f: f64, y: f64, best: &mut (f64, f64)| {
        if f > best.0 {
            *best = (f, y);
        }
    };
    let zl = interp(rail, &mut ir, ylo);
    consider(val(zl, interp(wp, &mut iw, ylo - w.u)), ylo, &mut best);
    // Walk the rail's vertices.
    let mut cw = 0usize;
    for &(y, h) in rail {
        if y < ylo || y > yhi {
            continue;
        }
        let zw = interp(wp, &mut cw, y - w.u);
        consider(val(h, zw), y, &mut best);
    }
    // Walk the wheel's vertices.
    let mut cr = 0usize;
    for &(eta, zw) in wp {
        let y = eta + w.u;
        if y < ylo || y > yhi {
            continue;
        }
        let h = interp(rail, &mut cr, y);
        consider(val(h, zw), y, &mut best);
    }
    let mut ir2 = 0usize;
    let mut iw2 = 0usize;
    let zh = interp(rail, &mut ir2, yhi);
    consider(val(zh, interp(wp, &mut iw2, yhi - w.u)), yhi, &mut best);
    best.0.is_finite().then_some(best)
}

/// [`max_over_y_graph`] for a rail profile (made y-sorted first when it is not).
fn max_over_y(rail: &Profile, w: &Wheel, xi: f64) -> Option<(f64, f64)> {
    if rail.is_y_sorted() {
        max_over_y_graph(&rail.points, w, xi)
    } else {
        max_over_y_graph(&as_graph(rail), w, xi)
    }
}

/// F_k(ξ) = max over y at section x + ξ, for both rails.
fn scan_point(
    surface: &dyn CrossingSurface,
    w: &Wheel,
    x: f64,
    xi: f64,
) -> [Option<(f64, f64)>; 2] {
    let s = surface.sections(x + xi);
    [
        s.rails[WING].as_ref().and_then(|p| max_over_y(p, w, xi)),
        s.rails[NOSE].as_ref().and_then(|p| max_over_y(p, w, xi)),
    ]
}

/// Brent's maximisation of `f` on [a, b] from the point x0 (value fx0), to a bracket of
/// [`XI_TOLERANCE_M`] (parabolic steps where the three best values are finite, golden
/// sections otherwise; Brent, "Algorithms for Minimization without Derivatives", 1973,
/// ch. 5). Returns the best point evaluated (x, f(x)).
fn brent_max(f: &mut dyn FnMut(f64) -> f64, a: f64, b: f64, x0: f64, fx0: f64) -> (f64, f64) {
    const CGOLD: f64 = 0.381_966_011_250_105;
    let tol1 = 0.5 * XI_TOLERANCE_M;
    let tol2 = 2.0 * tol1;
    let (mut a, mut b) = (a.min(b), a.max(b));
    // Minimise g = −f.
    let (mut x, mut w, mut v) = (x0, x0, x0);
    let (mut gx, mut gw, mut gv) = (-fx0, -fx0, -fx0);
    let (mut d, mut e) = (0.0f64, 0.0f64);
    for _ in 0..200 {
        let xm = 0.5 * (a + b);
        if (x - xm).abs() <= tol2 - 0.5 * (b - a) {
            break;
        }
        let mut golden = true;
        if e.abs() > tol1 && gx.is_finite() && gw.is_finite() && gv.is_finite() {
            let r = (x - w) * (gx - gv);
            let mut q = (x - v) * (gx - gw);
            let mut p = (x - v) * q - (x - w) * r;
            q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            } else {
                q = -q;
            }
            if p.abs() < (0.5 * q * e).abs() && p > q * (a - x) && p < q * (b - x) {
                e = d;
                d = p / q;
                let u = x + d;
                if u - a < tol2 || b - u < tol2 {
                    d = tol1.copysign(xm - x);
                }
                golden = false;
            }
        }
        if golden {
            e = if x >= xm { a - x } else { b - x };
            d = CGOLD * e;
        }
        let u = if d.abs() >= tol1 {
            x + d
        } else {
            x + tol1.copysign(d)
        };
        let gu = -f(u);
        if gu <= gx {
            if u >= x {
                a = x;
            } else {
                b = x;
            }
            (v, gv) = (w, gw);
            (w, gw) = (x, gx);
            (x, gx) = (u, gu);
        } else {
            if u < x {
                a = u;
            } else {
                b = u;
            }
            if gu <= gw || w == x {
                (v, gv) = (w, gw);
                (w, gw) = (u, gu);
            } else if gu <= gv || v == x || v == w {
                (v, gv) = (u, gu);
            }
        }
    }
    (x, -gx)
}

/// The rigid first touch of the wheel on each rail (`[wing, nose]`) with its centre at x
/// (m from the TCP): the module doc's Z_k(x), with the touching point; `None` for a rail
/// absent over the whole search window (or not overlapping the wheel laterally).
///
/// `wheel_radius_m` is R0 (nominal rolling radius, at the profile's datum z_w = 0);
/// `lateral_shift_m` is u, positive towards the field side. Deterministic and continuous
/// in x; accurate to ≪ 0.1 µm on the piecewise-linear profiles given.
pub fn rigid_touch(
    surface: &dyn CrossingSurface,
    wheel: &Profile,
    wheel_radius_m: f64,
    lateral_shift_m: f64,
    x: f64,
) -> [Option<RigidTouch>; 2] {
    let w = Wheel::new(wheel, wheel_radius_m, lateral_shift_m);
    rigid_touch_prepared(surface, &w, x)
}

/// The ξ of the scan at x: the window's ends, every station x_j = j·Δ inside it and the
/// surface's knots ([`CrossingSurface::knots`]).
fn scan_offsets(surface: &dyn CrossingSurface, x: f64, half: f64) -> Vec<f64> {
    let mut xis = vec![-half];
    let j0 = ((x - half) / XI_SCAN_STEP_M).floor() as i64 + 1;
    let j1 = ((x + half) / XI_SCAN_STEP_M).ceil() as i64 - 1;
    for j in j0..=j1 {
        let xi = j as f64 * XI_SCAN_STEP_M - x;
        if xi > -half && xi < half {
            xis.push(xi);
        }
    }
    xis.extend(
        surface
            .knots(x - half, x + half)
            .into_iter()
            .map(|k| k - x)
            .filter(|xi| *xi > -half && *xi < half),
    );
    xis.push(half);
    xis.sort_by(f64::total_cmp);
    xis.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    xis
}

fn rigid_touch_prepared(
    surface: &dyn CrossingSurface,
    w: &Wheel,
    x: f64,
) -> [Option<RigidTouch>; 2] {
    let half = XI_WINDOW_PER_RADIUS * w.r0;
    let xis = scan_offsets(surface, x, half);
    let scans: Vec<[Option<(f64, f64)>; 2]> = xis
        .iter()
        .map(|&xi| scan_point(surface, w, x, xi))
        .collect();
    let mut out = [None, None];
    for (rail, slot) in out.iter_mut().enumerate() {
        let v: Vec<f64> = scans
            .iter()
            .map(|s| s[rail].map_or(f64::NEG_INFINITY, |p| p.0))
            .collect();
        let Some(top) = v.iter().cloned().filter(|h| h.is_finite()).reduce(f64::max) else {
            continue;
        };
        let mut best: Option<RigidTouch> = None;
        for k in 0..v.len() {
            let left = if k == 0 { f64::NEG_INFINITY } else { v[k - 1] };
            let right = v.get(k + 1).copied().unwrap_or(f64::NEG_INFINITY);
            // A scanned local maximum (of a plateau, its first point), close to the best.
            if !(v[k].is_finite()
                && v[k] > left
                && v[k] >= right
                && v[k] >= top - BASIN_TOLERANCE_M)
            {
                continue;
            }
            let (h, y) = scans[k][rail].unwrap();
            let mut t = RigidTouch {
                height_m: h,
                y_m: y,
                xi_m: xis[k],
            };
            let a = xis[k.saturating_sub(1)];
            let b = xis[(k + 1).min(xis.len() - 1)];
            let mut f = |xi: f64| -> f64 {
                let s = surface.rail_section(x + xi, rail);
                match s.as_ref().and_then(|p| max_over_y(p, w, xi)) {
                    Some((h, y)) => {
                        if h > t.height_m {
                            t = RigidTouch {
                                height_m: h,
                                y_m: y,
                                xi_m: xi,
                            };
                        }
                        h
                    }
                    None => f64::NEG_INFINITY,
                }
            };
            brent_max(&mut f, a, b, xis[k], h);
            if best.is_none_or(|bb| t.height_m > bb.height_m) {
                best = Some(t);
            }
        }
        *slot = best;
    }
    out
}

/// Default row spacing of [`crossing_1d`] (m).
pub const CROSSING_1D_DX_M: f64 = 1e-3;

/// Largest number of rows [`crossing_1d`] computes.
pub const MAX_CROSSING_1D_ROWS: usize = 2_000_000;

/// The rigid heights of both rails ([`rigid_touch`]) on rows x_i = x0 + i·dx over
/// [x0, x1] (rayon-parallel over the rows), as the 1-D crossing the time loop reads: the
/// heights of each rail's running surface as seen by the wheel, `None` where absent.
pub fn crossing_1d_window(
    surface: &dyn CrossingSurface,
    wheel: &Profile,
    wheel_radius_m: f64,
    lateral_shift_m: f64,
    x0: f64,
    x1: f64,
    dx_m: f64,
) -> Result<Crossing1d> {
    use rayon::prelude::*;
    if !(dx_m.is_finite() && dx_m > 0.0) {
        return Err(Error::input(
            surface.describe(),
            "crossing.dx_mm",
            format!("the row spacing must be positive, found {dx_m} m"),
        ));
    }
    if !(wheel_radius_m.is_finite() && wheel_radius_m > 0.0) {
        return Err(Error::input(
            surface.describe(),
            "vehicle.wheel_radius_mm",
            format!("must be positive, found {wheel_radius_m} m"),
        ));
    }
    if !lateral_shift_m.is_finite() {
        return Err(Error::input(
            surface.describe(),
            "vehicle.lateral_shift_mm",
            "must be finite",
        ));
    }
    let n = ((x1 - x0) / dx_m).ceil();
    if !(n.is_finite() && n >= 1.0 && (n as usize) < MAX_CROSSING_1D_ROWS) {
        return Err(Error::input(
            surface.describe(),
            "crossing.dx_mm",
            format!("[{x0}, {x1}] m at {dx_m} m spacing is not 2 to {MAX_CROSSING_1D_ROWS} rows"),
        ));
    }
    let n = n as usize + 1;
    let w = Wheel::new(wheel, wheel_radius_m, lateral_shift_m);
    let xs: Vec<f64> = (0..n).map(|i| x0 + i as f64 * dx_m).collect();
    // Where the whole search window lies outside the surface's x range the sections are
    // constant: one computation serves all those rows on each side.
    let (ra, rb) = surface.x_range();
    let half = XI_WINDOW_PER_RADIUS * wheel_radius_m;
    let before = xs.iter().position(|&x| x + half < ra);
    let after = xs.iter().rposition(|&x| x - half > rb);
    let ends = [before, after].map(|i| i.map(|i| rigid_touch_prepared(surface, &w, xs[i])));
    let rows: Vec<[Option<RigidTouch>; 2]> = xs
        .par_iter()
        .map(|&x| match ends {
            [Some(e), _] if x + half < ra => e,
            [_, Some(e)] if x - half > rb => e,
            _ => rigid_touch_prepared(surface, &w, x),
        })
        .collect();
    let z = [
        rows.iter().map(|r| r[WING].map(|t| t.height_m)).collect(),
        rows.iter().map(|r| r[NOSE].map(|t| t.height_m)).collect(),
    ];
    Ok(Crossing1d { x: xs, z })
}

/// [`crossing_1d_window`] over the surface's x range extended on both sides by the
/// longitudinal search window Ξ and one row, beyond which the heights are constant (as
/// [`Crossing1d`] extends them). Cost: one [`rigid_touch`] per row inside the range
/// extended by Ξ (rows whose whole window lies outside it share one computation per side),
/// parallel over the rows.
pub fn crossing_1d(
    surface: &dyn CrossingSurface,
    wheel: &Profile,
    wheel_radius_m: f64,
    lateral_shift_m: f64,
    dx_m: f64,
) -> Result<Crossing1d> {
    let (a, b) = surface.x_range();
    let margin = XI_WINDOW_PER_RADIUS * wheel_radius_m.abs() + dx_m.abs();
    crossing_1d_window(
        surface,
        wheel,
        wheel_radius_m,
        lateral_shift_m,
        a - margin,
        b + margin,
        dx_m,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn brent_finds_smooth_and_kinked_maxima() {
        let mut f = |x: f64| -(x - 0.0031).powi(2);
        let f0 = f(0.0);
        let (x, v) = brent_max(&mut f, -0.01, 0.01, 0.0, f0);
        assert!((x - 0.0031).abs() < 1e-7 && v.abs() < 1e-13, "{x} {v}");
        // A kink (|x| cone) and a rail absent on one side (−∞).
        let mut g = |x: f64| {
            if x < 0.002 {
                f64::NEG_INFINITY
            } else {
                -(x - 0.002)
            }
        };
        let g0 = g(0.005);
        let (x, _) = brent_max(&mut g, -0.01, 0.01, 0.005, g0);
        assert!((x - 0.002).abs() < 2e-7, "{x}");
    }

    #[test]
    fn wheel_surface_at_the_datum_and_ahead() {
        let w = crate::geometry::builtin("S1002").unwrap();
        let z = wheel_surface_z(&w, 0.46, 0.002, 0.01, 0.002, 0.0).unwrap();
        assert!((z - 0.01).abs() < 1e-8, "{z}");
        let z = wheel_surface_z(&w, 0.46, 0.0, 0.0, 0.0, 0.03).unwrap();
        assert!((z - (0.46 - (0.46f64.powi(2) - 0.03f64.powi(2)).sqrt())).abs() < 1e-8);
        assert!(wheel_surface_z(&w, 0.46, 0.0, 0.0, 0.2, 0.0).is_none());
    }
}
