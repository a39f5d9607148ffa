//! The designed trajectory of the generic crossing, a V with rounded outer corners, and
//! the vertical offsets of wing rail and nose that make the design wheel follow it.
//!
//! **The V** (heights relative to the wheel on a plain rail, m; [`VDesign::height`]). With
//! the dip angle α, the wing's share s of it, the transition x_t and the far corner x_e
//! (where the rise meets full height):
//!
//! - slopes a_w = s·α down on the wing rail and a_n = (1 − s)·α up on the nose, so the
//!   slope changes by exactly α at x_t;
//! - depth d = a_n (x_e − x_t) at x_t, and the near corner at x_s = x_t − d/a_w;
//! - the corners at x_s and x_e rounded by parabolic vertical curves of length L
//!   (`crossing.vertical_curve_m`), centred on them, tangent to both gradients, as track
//!   designers round changes of gradient: over a curve the slope changes linearly, by a_w
//!   (or a_n) over L, so within any 50 mm it changes by at most a·0.05/L;
//!
//! $$ v(x) = \begin{cases} 0 & x \le x_s - L/2 \\
//!   -a_w\,(x - x_s + L/2)^2/(2L) & |x - x_s| \le L/2 \\
//!   -a_w\,(x - x_s) & x_s + L/2 \le x \le x_t \\
//!   -d + a_n\,(x - x_t) & x_t \le x \le x_e - L/2 \\
//!   -a_n\,(x - x_e - L/2)^2/(2L) & |x - x_e| \le L/2 \\
//!   0 & x \ge x_e + L/2 \end{cases} $$
//!
//! The reference case (α = 12 mrad, s = ½, x_t = 0.25 m, x_e = 0.6 m, L = 0.4 m) has
//! d = 2.1 mm, x_s = −0.1 m; the depth is d = (1 − s)·α·(x_e − x_t), 0.175 mm per mrad:
//! 1.05 mm at 6 mrad, 4.2 mm at 24 mrad.
//!
//! **Offsets.** On the offset-free crossing the design wheel's rigid first touch on each
//! rail is Z_k⁰(x) (it already descends on the wing past the throat, where the wing turns
//! away under the coned tread, and rises on the nose as the nose widens). The wing rail's
//! offset makes its touch follow the V up to x_t and the V's descending line a little
//! beyond (so that the two-contact zone sees straight rails); the nose's makes its touch
//! follow the V from x_t and its rising line a little before:
//!
//! $$ \Delta z_w(x) = Z_\infty + W(x) - Z_w^0(x),\qquad
//!    \Delta z_n(x) = Z_\infty + N(x) - Z_n^0(x), $$
//!
//! W = v on x ≤ x_t, continued as −d − a_w(x − x_t) up to x_t + [`LINE_EXTENSION_M`], the
//! offset held constant beyond; N = v on x ≥ x_t, continued as −d + a_n(x − x_t) down to
//! x_t − [`LINE_EXTENSION_M`], held constant before. Z_∞ is the touch on the plain rail
//! (before the throat). The offsets are tabulated every [`OFFSET_STEP_M`] (1 mm, linear
//! between), fine enough that the sharp features of Z⁰ (the throat's kink, smeared over
//! the 10 mm station spacing) cancel: the rigid trajectory has one slope discontinuity, at
//! x_t. Because the wheel touches a sloping rail ahead of or behind its centre, adding the
//! offset changes the touch by a little more than the offset (≈ R·(s² − s₀²)/2, smooth, and
//! ξ·Δs where the slope changes); the table is corrected by a fixed-point pass,
//! Δz ← Δz + (target − Z_k) ([`MAX_DESIGN_PASSES`]), on touches averaged over the station
//! period ([`smooth_station_period`]).

use serde::Serialize;

use super::GenericCrossing;
use crate::cache::codec::Writer;
use crate::geometry::crossing::{NOSE, WING};
use crate::geometry::profile::Profile;
use crate::geometry::touch::crossing_1d_window;
use crate::{Error, Result};

/// Version of the design procedure, part of every generic crossing's cache key: bump it
/// when the offsets a design gives change.
pub const DESIGN_VERSION: u32 = 1;

/// How far the wing's descending line continues after x_t, and the nose's rising line
/// before it (m): beyond the two-contact zone (±δ0/α, 9 mm at 12 mrad, 26 mm at 4 mrad)
/// and the 50 mm lines the dip estimate fits next to it.
pub const LINE_EXTENSION_M: f64 = 0.06;
/// Spacing of the offset tables (m).
pub const OFFSET_STEP_M: f64 = 1e-3;
/// Mismatch (m) between the design wheel's rigid touch (averaged over a station period)
/// and the V at the table points below which no correction pass is made.
pub const DESIGN_TOLERANCE_M: f64 = 1e-6;
/// Most correction passes. The first offsets (target minus the offset-free touch) leave
/// the touch up to 8 µm off the V (the touching point moves along x when the rail's slope
/// changes) and its local slope up to 0.8 mrad off near the throat; one pass brings that to
/// 1.1 µm and 0.2 mrad (reference case, 12 mrad), a second to 0.5 µm, each pass one
/// rigid-touch computation of the whole table (about 1 s).
pub const MAX_DESIGN_PASSES: usize = 1;

/// The designed V of the wheel's rigid trajectory (SI; module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct VDesign {
    /// Dip angle α (rad).
    pub dip_angle_rad: f64,
    /// Transition x_t, the bottom of the V (m from the TCP).
    pub transition_x_m: f64,
    /// The far corner x_e, where the nose's rise meets full height (m from the TCP).
    pub full_height_x_m: f64,
    /// Share s of α taken by the wing rail's descent (0 < s < 1).
    pub wing_share: f64,
    /// Length L of the vertical curves rounding the two outer corners (m, ≥ 0).
    pub vertical_curve_m: f64,
}

impl VDesign {
    /// a_w = s·α (rad, descending).
    pub fn wing_slope(&self) -> f64 {
        self.wing_share * self.dip_angle_rad
    }
    /// a_n = (1 − s)·α (rad, rising).
    pub fn nose_slope(&self) -> f64 {
        (1.0 - self.wing_share) * self.dip_angle_rad
    }
    /// Depth d of the V at x_t (m).
    pub fn depth(&self) -> f64 {
        self.nose_slope() * (self.full_height_x_m - self.transition_x_m)
    }
    /// The near corner x_s, where the descent on the wing rail meets full height (m).
    pub fn descent_x(&self) -> f64 {
        self.transition_x_m - self.depth() / self.wing_slope()
    }
    /// Where the V departs from full height, x_s − L/2 (m).
    pub fn start_x(&self) -> f64 {
        self.descent_x() - 0.5 * self.vertical_curve_m
    }
    /// Where the V is back at full height, x_e + L/2 (m).
    pub fn end_x(&self) -> f64 {
        self.full_height_x_m + 0.5 * self.vertical_curve_m
    }

    /// Checks the parameters; errors name the study field.
    pub fn check(&self) -> Result<()> {
        let bad = |f: &str, r: String| Err(Error::input("crossing", f, r));
        let a = self.dip_angle_rad;
        if !(a.is_finite() && a > 0.0 && a < 0.2) {
            return bad(
                "crossing.dip_angle_mrad",
                format!(
                    "must be positive and below 200 mrad, found {} mrad",
                    a * 1e3
                ),
            );
        }
        let s = self.wing_share;
        if !(s > 0.0 && s < 1.0) {
            return bad(
                "crossing.wing_slope_share",
                format!("the V needs both rails sloped, 0 < share < 1, found {s}"),
            );
        }
        let (xt, xe, l) = (
            self.transition_x_m,
            self.full_height_x_m,
            self.vertical_curve_m,
        );
        if !(xt.is_finite() && xe.is_finite() && xe > xt) {
            return bad(
                "crossing.nose_full_height_x_m",
                format!("must lie after the transition x_t = {xt} m, found {xe} m"),
            );
        }
        if !(l.is_finite() && l >= 0.0) {
            return bad(
                "crossing.vertical_curve_m",
                format!("must be ≥ 0, found {l} m"),
            );
        }
        // The curves must leave straight stretches next to the dip for the two-contact
        // zone and the estimate's 50 mm lines.
        let room = (xe - xt).min(xt - self.descent_x()) - LINE_EXTENSION_M;
        if 0.5 * l > room {
            return bad(
                "crossing.vertical_curve_m",
                format!(
                    "{l} m is too long for this V: each curve reaches L/2 into a side of it, \
                     which must keep {LINE_EXTENSION_M} m straight next to the transition; at \
                     most {:.3} m here (sides of {:.3} m on the wing, {:.3} m on the nose)",
                    (2.0 * room).max(0.0),
                    xt - self.descent_x(),
                    xe - xt
                ),
            );
        }
        Ok(())
    }

    /// v(x): the V's height relative to full height (m, ≤ 0; module docs).
    pub fn height(&self, x: f64) -> f64 {
        let (xs, xt, xe, l) = (
            self.descent_x(),
            self.transition_x_m,
            self.full_height_x_m,
            self.vertical_curve_m,
        );
        let (aw, an, d) = (self.wing_slope(), self.nose_slope(), self.depth());
        if x <= xs - 0.5 * l || x >= xe + 0.5 * l {
            0.0
        } else if x < xs + 0.5 * l {
            -aw * (x - xs + 0.5 * l).powi(2) / (2.0 * l)
        } else if x <= xt {
            -aw * (x - xs)
        } else if x <= xe - 0.5 * l {
            -d + an * (x - xt)
        } else {
            -an * (x - xe - 0.5 * l).powi(2) / (2.0 * l)
        }
    }

    /// W(x): the V up to x_t, its descending line after it (m).
    pub fn wing_line(&self, x: f64) -> f64 {
        if x <= self.transition_x_m {
            self.height(x)
        } else {
            -self.depth() - self.wing_slope() * (x - self.transition_x_m)
        }
    }

    /// N(x): the V from x_t, its rising line before it (m).
    pub fn nose_line(&self, x: f64) -> f64 {
        if x >= self.transition_x_m {
            self.height(x)
        } else {
            -self.depth() + self.nose_slope() * (x - self.transition_x_m)
        }
    }

    /// Exactly the parameters, for cache keys.
    pub fn cache_inputs(&self) -> serde_json::Value {
        serde_json::to_value(self).expect("plain numbers")
    }
}

/// Vertical offsets of wing rail and nose (m, + up), tabulated at x₀ + i·Δx, linear between
/// and constant beyond the ends.
#[derive(Debug, Clone, PartialEq)]
pub struct Offsets {
    pub x0: f64,
    pub dx: f64,
    /// `[wing, nose]`, the same length.
    pub z: [Vec<f64>; 2],
}

impl Offsets {
    /// No offsets anywhere.
    pub fn zero() -> Self {
        Self {
            x0: 0.0,
            dx: 1.0,
            z: [vec![0.0], vec![0.0]],
        }
    }

    /// The offset of rail `rail` (wing 0, nose 1) at x (m).
    #[inline]
    pub fn at(&self, rail: usize, x: f64) -> f64 {
        let z = &self.z[rail];
        let u = (x - self.x0) / self.dx;
        if u <= 0.0 {
            return z[0];
        }
        let i = u.floor() as usize;
        if i + 1 >= z.len() {
            return z[z.len() - 1];
        }
        let t = u - i as f64;
        z[i] + t * (z[i + 1] - z[i])
    }

    /// Little-endian bytes: x₀, Δx, n, then the wing's and the nose's n values (f64).
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut w = Writer::with_capacity(8 * (3 + 2 * self.z[0].len()));
        w.f64s(&[self.x0, self.dx, self.z[0].len() as f64]);
        w.f64s(&self.z[0]);
        w.f64s(&self.z[1]);
        w.into_bytes()
    }

    /// The inverse of [`Self::to_bytes`] from f64 values; `None` if they do not fit.
    pub fn from_values(v: &[f64]) -> Option<(Self, usize)> {
        let (x0, dx, n) = (*v.first()?, *v.get(1)?, *v.get(2)? as usize);
        if !(dx > 0.0 && x0.is_finite() && n >= 1 && v.len() >= 3 + 2 * n) {
            return None;
        }
        let z = [v[3..3 + n].to_vec(), v[3 + n..3 + 2 * n].to_vec()];
        if z.iter().flatten().any(|x| !x.is_finite()) {
            return None;
        }
        Some((Self { x0, dx, z }, 3 + 2 * n))
    }

    /// blake3 of the bytes (hex), for cache keys.
    pub fn fingerprint(&self) -> String {
        blake3::hash(&self.to_bytes()).to_hex().to_string()
    }
}

/// The wheel a generic crossing is designed for.
#[derive(Debug, Clone, Copy)]
pub struct DesignWheel<'a> {
    pub profile: &'a Profile,
    /// Nominal rolling radius R0 (m).
    pub radius_m: f64,
    /// Lateral shift (m, + field side).
    pub lateral_shift_m: f64,
}

/// The design wheel's rigid first touch on the offset-free crossing, Z_k⁰ at the table
/// points x₀ + i·[`OFFSET_STEP_M`], and on each rail where it is plain, Z_∞: the wing
/// before the throat, the nose past the end of its stations (both the rail profile; they
/// differ by the nose's resampling, ~10 nm).
#[derive(Debug, Clone)]
pub struct BaseHeights {
    pub x: Vec<f64>,
    pub z: [Vec<Option<f64>>; 2],
    pub plain_m: [f64; 2],
}

impl BaseHeights {
    /// The table over the range the V's offsets need: from before both the throat and the
    /// V's start to where both the V and the offset-free nose are back at full height (the
    /// range is extended by 0.1 m steps until the nose's touch is within 10 nm of its plain
    /// height).
    pub fn of(base: &GenericCrossing, w: &DesignWheel) -> Result<Self> {
        let v = base.params.v_design(0.01);
        let lo = base.throat_x().min(v.start_x()) - 0.02;
        let (_, station_end) = base.station_range();
        let plain_base = base.offset_free();
        let rows = |a: f64, b: f64| {
            crossing_1d_window(
                &plain_base,
                w.profile,
                w.radius_m,
                w.lateral_shift_m,
                a,
                b,
                OFFSET_STEP_M,
            )
        };
        let mut h = rows(lo, v.end_x() + 0.05)?;
        let absent = |what: &str, x: f64| {
            Error::input(
                "crossing",
                "vehicle.lateral_shift_mm",
                format!("the design wheel does not meet the {what} at x = {x:.3} m"),
            )
        };
        let plain_wing = h.z[WING][0].ok_or_else(|| absent("wing rail before the throat", lo))?;
        let far = station_end + 1.0;
        let plain_nose = crate::geometry::touch::rigid_touch(
            &plain_base,
            w.profile,
            w.radius_m,
            w.lateral_shift_m,
            far,
        )[NOSE]
            .ok_or_else(|| absent("nose past its stations", far))?
            .height_m;
        let full = |h: &crate::geometry::crossing::Crossing1d| {
            h.z[NOSE]
                .last()
                .copied()
                .flatten()
                .is_some_and(|z| (z - plain_nose).abs() < 1e-8)
        };
        while !full(&h) {
            let end = *h.x.last().expect("rows");
            if end > station_end {
                return Err(Error::input(
                    "crossing",
                    "crossing.nose_full_height_x_m",
                    format!(
                        "the nose does not come back to its full height within the crossing \
                         (up to x = {end:.3} m)"
                    ),
                ));
            }
            let more = rows(end, end + 0.1)?;
            // Rows of the extension start at `end` again: skip it.
            h.x.extend(&more.x[1..]);
            for k in 0..2 {
                let z: Vec<Option<f64>> = more.z[k][1..].to_vec();
                h.z[k].extend(z);
            }
        }
        Ok(Self {
            x: h.x,
            z: h.z,
            plain_m: [plain_wing, plain_nose],
        })
    }

    /// The offsets that make the rigid touch of `w` on `base` (whose offset-free heights
    /// these are) follow `v` (module docs), after fixed-point correction passes.
    pub fn offsets_for(
        &self,
        base: &GenericCrossing,
        w: &DesignWheel,
        v: &VDesign,
    ) -> Result<Offsets> {
        v.check()?;
        let xt = v.transition_x_m;
        let n = self.x.len();
        // Per rail: the table points where the rail follows its line, and the target there.
        let active = |rail: usize, x: f64| match rail {
            WING => x <= xt + LINE_EXTENSION_M,
            _ => x >= xt - LINE_EXTENSION_M,
        };
        let target = |rail: usize, x: f64| {
            self.plain_m[rail]
                + match rail {
                    WING => v.wing_line(x),
                    _ => v.nose_line(x),
                }
        };
        let missing = |rail: usize, x: f64| {
            Error::input(
                "crossing",
                "crossing.transition_x_m",
                format!(
                    "the design wheel does not meet the {} at x = {x:.3} m, where the V needs it",
                    if rail == WING { "wing rail" } else { "nose" }
                ),
            )
        };
        // The nose's sections are exact at the 10 mm stations and linear between, so a
        // nose whose height curves along x is faceted: the touch carries a ripple of the
        // station period (≈ κ·(10 mm)²/8, 1–2 µm near the tip, where the nose rises
        // steeply). The nose's offsets follow the station-period average of its touch
        // ([`smooth_station_period`]), not its ripple, which they could not cancel: the
        // wheel touches ahead of its centre on a rising rail, so a correction of the ripple
        // would land a third of a period away. The wing's sections are translations of the
        // profile, without facets: its offsets follow the touch itself (which has the
        // throat's sharp corner to cancel).
        let follow = |rail: usize, h: &[Option<f64>]| match rail {
            WING => h.to_vec(),
            _ => smooth_station_period(h),
        };
        let mut z = [vec![0.0; n], vec![0.0; n]];
        for rail in [WING, NOSE] {
            let hs = follow(rail, &self.z[rail]);
            for (i, &x) in self.x.iter().enumerate() {
                if active(rail, x) {
                    let h = hs[i].ok_or_else(|| missing(rail, x))?;
                    z[rail][i] = target(rail, x) - h;
                }
            }
        }
        let hold = |z: &mut [Vec<f64>; 2]| {
            // Wing: constant after its last active point; nose: before its first.
            let last = self.x.iter().rposition(|&x| active(WING, x)).unwrap_or(0);
            let keep = z[WING][last];
            z[WING][last + 1..].iter_mut().for_each(|v| *v = keep);
            let first = self.x.iter().position(|&x| active(NOSE, x)).unwrap_or(0);
            let keep = z[NOSE][first];
            z[NOSE][..first].iter_mut().for_each(|v| *v = keep);
        };
        hold(&mut z);
        let make = |z: &[Vec<f64>; 2]| Offsets {
            x0: self.x[0],
            dx: OFFSET_STEP_M,
            z: z.clone(),
        };
        let (lo, hi) = (self.x[0], self.x[n - 1]);
        for _ in 0..MAX_DESIGN_PASSES {
            let c = base.with_offsets(*v, make(&z));
            let h = crossing_1d_window(
                &c,
                w.profile,
                w.radius_m,
                w.lateral_shift_m,
                lo,
                hi,
                OFFSET_STEP_M,
            )?;
            let mut worst = 0.0f64;
            for rail in [WING, NOSE] {
                let got = follow(rail, &h.z[rail]);
                for (i, &x) in self.x.iter().enumerate() {
                    if active(rail, x) {
                        let got = got[i].ok_or_else(|| missing(rail, x))?;
                        let r = target(rail, x) - got;
                        worst = worst.max(r.abs());
                        z[rail][i] += r;
                    }
                }
            }
            hold(&mut z);
            if worst <= DESIGN_TOLERANCE_M {
                break;
            }
        }
        Ok(make(&z))
    }
}

/// The centred moving average over one station period (10 mm: 11 rows at
/// [`OFFSET_STEP_M`]) of heights on the offset table's rows, over the rows present
/// (narrower at the ends of a run of present rows); `None` where absent. A ripple with the
/// station period averages out; a smooth height with curvature κ moves by κ·(10 mm)²/24
/// (≈ 0.05 µm for the nose near its tip), which the correction passes take up.
pub fn smooth_station_period(h: &[Option<f64>]) -> Vec<Option<f64>> {
    let half = (super::SECTION_SPACING_M / OFFSET_STEP_M / 2.0).round() as usize;
    (0..h.len())
        .map(|i| {
            h[i]?;
            let (mut sum, mut n) = (0.0, 0usize);
            let mut k = 1;
            // Symmetric window, shrunk where a neighbour is absent or past an end.
            let mut w = half;
            while k <= half {
                if i < k || i + k >= h.len() || h[i - k].is_none() || h[i + k].is_none() {
                    w = k - 1;
                    break;
                }
                k += 1;
            }
            for v in &h[i - w..=i + w] {
                sum += v.expect("present");
                n += 1;
            }
            Some(sum / n as f64)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reference() -> VDesign {
        VDesign {
            dip_angle_rad: 0.012,
            transition_x_m: 0.25,
            full_height_x_m: 0.6,
            wing_share: 0.5,
            vertical_curve_m: 0.4,
        }
    }

    #[test]
    fn the_v_is_continuous_with_one_slope_change_of_alpha() {
        let v = reference();
        v.check().unwrap();
        assert!((v.depth() - 2.1e-3).abs() < 1e-12);
        assert!((v.descent_x() + 0.1).abs() < 1e-12);
        let h = 1e-6;
        let slope = |x: f64| (v.height(x + h) - v.height(x - h)) / (2.0 * h);
        // Continuous everywhere, slope continuous except at x_t.
        let mut x = -0.6;
        while x < 1.0 {
            assert!((v.height(x + 1e-9) - v.height(x)).abs() < 1e-10, "{x}");
            if (x - 0.25).abs() > 2e-6 {
                assert!(
                    (slope(x + 1e-5) - slope(x)).abs() < 1e-5 * 0.012 / 0.4 * 2.0 + 1e-9,
                    "{x}"
                );
            }
            x += 1e-3;
        }
        let jump = slope(0.25 + 1e-4) - slope(0.25 - 1e-4);
        assert!((jump - 0.012).abs() < 1e-9, "{jump}");
        // Within any 50 mm of a curve the slope changes by a·0.05/L at most.
        assert!((slope(-0.1 + 0.025) - slope(-0.1 - 0.025) + 0.006 * 0.05 / 0.4).abs() < 1e-9);
        assert_eq!(v.height(-0.31), 0.0);
        assert_eq!(v.height(0.81), 0.0);
        // The lines continue the sides through x_t.
        assert!((v.wing_line(0.3) - (-2.1e-3 - 0.006 * 0.05)).abs() < 1e-12);
        assert!((v.nose_line(0.2) - (-2.1e-3 - 0.006 * 0.05)).abs() < 1e-12);
    }

    #[test]
    fn bad_designs_name_their_field() {
        let cases = [
            (
                VDesign {
                    dip_angle_rad: 0.0,
                    ..reference()
                },
                "crossing.dip_angle_mrad",
            ),
            (
                VDesign {
                    wing_share: 1.0,
                    ..reference()
                },
                "crossing.wing_slope_share",
            ),
            (
                VDesign {
                    full_height_x_m: 0.2,
                    ..reference()
                },
                "crossing.nose_full_height_x_m",
            ),
            (
                VDesign {
                    vertical_curve_m: 0.7,
                    ..reference()
                },
                "crossing.vertical_curve_m",
            ),
            (
                VDesign {
                    vertical_curve_m: -1.0,
                    ..reference()
                },
                "crossing.vertical_curve_m",
            ),
        ];
        for (v, field) in cases {
            match v.check().unwrap_err() {
                Error::Input { field: f, .. } => assert_eq!(f, field),
                e => panic!("{e}"),
            }
        }
    }

    #[test]
    fn offsets_interpolate_and_round_trip() {
        let o = Offsets {
            x0: -0.5,
            dx: 1e-3,
            z: [vec![0.0, 1e-3, 2e-3], vec![5e-4, 5e-4, 0.0]],
        };
        assert_eq!(o.at(0, -1.0), 0.0);
        assert!((o.at(0, -0.4995) - 5e-4).abs() < 1e-15);
        assert_eq!(o.at(1, 3.0), 0.0);
        let b = o.to_bytes();
        let v: Vec<f64> = b
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect();
        let (back, used) = Offsets::from_values(&v).unwrap();
        assert_eq!(back, o);
        assert_eq!(used, v.len());
        assert!(Offsets::from_values(&v[..4]).is_none());
    }
}
