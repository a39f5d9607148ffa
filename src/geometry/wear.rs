//! Parametric hollow wear of a wheel profile (`vehicle.wheel_hollow_depth_mm`,
//! `vehicle.wheel_hollow_width_mm`; docs/field_spread.md, "Hollow wear").
//!
//! Hollow wear removes tread material over the running band; the tread outside it keeps
//! its new shape, so that on the field side of the band the unworn tread stands up as a
//! *false flange* (K. Sawley, H. Wu, "The formation of hollow-worn wheels and their effect
//! on wheel/rail interaction", Wear 258, 2005). A worn wheel meets a crossing's wing rail,
//! which runs away to the field side, with that false flange, which holds it up on the wing
//! and drops it further onto the nose: a larger dip (checked in `tests/field_spread.rs`).
//!
//! **Shape.** In the wheel profile's convention (z from the tread datum, up into the wheel;
//! the rolling radius at η is R0 − z(η)), the worn profile is
//!
//! $$ z_{worn}(\eta) = z(\eta) + d\,\cos^2\!\Big(\frac{\pi\,(\eta - \eta_c)}{W}\Big)
//!    \quad\text{for } |\eta - \eta_c| < W/2, \qquad z(\eta) \text{ elsewhere}, $$
//!
//! with depth d, width W and centre η_c = 0, the tread datum (the running band of a wheel
//! centred on its track: 70 mm from the flange back for S1002). The depth at the band's
//! centre is exactly d; the bump and its slope vanish at ±W/2, so the worn profile is as
//! smooth as the new one (C¹ where the new one is). The rolling radius at the datum is
//! R0 − d: `vehicle.wheel_radius_mm` stays the new wheel's radius, as it is measured on the
//! new profile. The false flange is the new tread beyond η_c + W/2, its height above the
//! band's bottom d − (z(W/2) − z(0)) (≈ d − 0.5 mm for S1002's 1:40 tread and W = 40 mm).
//!
//! Inside the band the worn profile is sampled every [`STEP_M`] (0.25 mm) besides the
//! profile's own points, so the bump is resolved whatever the file's spacing.

use super::profile::{Profile, ProfileKind};
use crate::{Error, Result};

/// Spacing of the points added inside the worn band (m).
pub const STEP_M: f64 = 0.25e-3;
/// The largest depth accepted (m): deeper hollows are condemned wheels, and the shape
/// would cut into the flange root.
pub const MAX_DEPTH_M: f64 = 5e-3;

/// The hollow-worn profile of `profile` (a wheel): depth `depth_m` (0 = new: the profile
/// itself, unchanged), band width `width_m` (module docs). Errors name the
/// `vehicle.wheel_hollow_*` field: a depth outside [0, [`MAX_DEPTH_M`]], a width outside
/// (0, 100 mm], a rail profile, or a tread that is not a graph over the band (points
/// going back in y there).
pub fn hollow_worn(
    profile: &Profile,
    depth_m: f64,
    width_m: f64,
    centre_m: f64,
) -> Result<Profile> {
    let bad = |field: &str, reason: String| {
        Error::input(
            &profile.source,
            format!("vehicle.wheel_hollow_{field}"),
            reason,
        )
    };
    if !(depth_m.is_finite() && (0.0..=MAX_DEPTH_M).contains(&depth_m)) {
        return Err(bad(
            "depth_mm",
            format!(
                "must lie in 0–{} mm, found {} mm",
                MAX_DEPTH_M * 1e3,
                depth_m * 1e3
            ),
        ));
    }
    if !(width_m.is_finite() && width_m > 0.0 && width_m <= 0.1) {
        return Err(bad(
            "width_mm",
            format!("must lie in (0, 100] mm, found {} mm", width_m * 1e3),
        ));
    }
    if !(centre_m.is_finite() && centre_m.abs() <= 0.03) {
        return Err(bad(
            "centre_mm",
            format!("must lie within ±30 mm, found {} mm", centre_m * 1e3),
        ));
    }
    if depth_m == 0.0 {
        return Ok(profile.clone());
    }
    if profile.kind != ProfileKind::Wheel {
        return Err(bad(
            "depth_mm",
            "hollow wear applies to a wheel profile".into(),
        ));
    }
    let half = 0.5 * width_m;
    let p = &profile.points;
    // The run of points from the last one before the band to the first one after it.
    let (lo, hi) = (centre_m - half, centre_m + half);
    let first_in = p.iter().position(|q| q.0 > lo);
    let last_in = p.iter().rposition(|q| q.0 < hi);
    let (Some(a), Some(b)) = (first_in, last_in) else {
        return Err(bad(
            "width_mm",
            "the profile does not cover the worn band around the tread datum".into(),
        ));
    };
    if a == 0 || b + 1 >= p.len() || a > b + 1 {
        return Err(bad(
            "width_mm",
            format!(
                "the profile must extend beyond the worn band ±{:.1} mm around the tread datum",
                half * 1e3
            ),
        ));
    }
    let run = &p[a - 1..=b + 1];
    if run.windows(2).any(|w| w[1].0 <= w[0].0) {
        return Err(bad(
            "width_mm",
            format!(
                "the tread is not a graph over the worn band ±{:.1} mm (points go back in y)",
                half * 1e3
            ),
        ));
    }
    let bump = |eta: f64| depth_m * shape((eta - centre_m).abs() / width_m);
    // New profile's z on the run (linear between its points, as `Profile::z_at`).
    let z_new = |eta: f64| {
        let i = run.partition_point(|q| q.0 <= eta).clamp(1, run.len() - 1);
        let ((y0, z0), (y1, z1)) = (run[i - 1], run[i]);
        z0 + (z1 - z0) * (eta - y0) / (y1 - y0)
    };
    // The band's own points, a grid of STEP_M including its ends (where the wear is 0,
    // so the new profile's segments through them keep their shape).
    let mut band: Vec<f64> = p[a..=b].iter().map(|q| q.0).collect();
    let steps = (width_m / STEP_M).ceil() as usize;
    band.extend((0..=steps).map(|k| lo + k as f64 * width_m / steps as f64));
    band.sort_by(f64::total_cmp);
    band.dedup_by(|x, y| (*x - *y).abs() < 1e-9);
    let mut points: Vec<(f64, f64)> = Vec::with_capacity(p.len() + band.len());
    points.extend_from_slice(&p[..a]);
    points.extend(band.into_iter().map(|eta| (eta, z_new(eta) + bump(eta))));
    points.extend_from_slice(&p[b + 1..]);
    Profile::new(
        points,
        ProfileKind::Wheel,
        &format!(
            "{} (hollow-worn {} mm deep, {} mm wide)",
            profile.source,
            depth_m * 1e3,
            width_m * 1e3
        ),
    )
}

/// The wear's share of the depth at |η − η_c| = u·W (module docs): 1 on the flat band
/// u ≤ 1/4, a cos² ramp to 0 at u = 1/2, 0 beyond.
fn shape(u: f64) -> f64 {
    if u <= 0.25 {
        1.0
    } else if u < 0.5 {
        let c = (std::f64::consts::FRAC_PI_2 * (u - 0.25) / 0.25).cos();
        c * c
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::builtin;

    fn s1002() -> Profile {
        builtin("S1002").unwrap()
    }

    #[test]
    fn depth_zero_gives_the_profile_back() {
        let p = s1002();
        assert_eq!(hollow_worn(&p, 0.0, 0.04, 0.0).unwrap(), p);
    }

    #[test]
    fn depth_at_the_running_band_is_the_parameter_and_the_rest_is_new() {
        let p = s1002();
        for (d, w) in [(1e-3, 0.04), (2.5e-3, 0.03), (0.3e-3, 0.06)] {
            let worn = hollow_worn(&p, d, w, 0.0).unwrap();
            let z0 = p.z_at(0.0).unwrap();
            assert!(
                (worn.z_at(0.0).unwrap() - z0 - d).abs() < 1e-12,
                "depth {d}"
            );
            // Outside the band: the new profile, point for point.
            for &(y, z) in p.points.iter().filter(|q| q.0.abs() >= 0.5 * w) {
                assert!(worn.points.contains(&(y, z)), "point ({y}, {z}) kept");
            }
            // Inside: material only removed (z up = smaller radius), by at most d.
            for y in (-40..=40).map(|k| k as f64 * 0.5e-3) {
                let gap = worn.z_at(y).unwrap() - p.z_at(y).unwrap();
                assert!((-1e-12..=d + 1e-12).contains(&gap), "y {y}: {gap}");
                if y.abs() >= 0.5 * w {
                    assert!(gap.abs() < 1e-12, "y {y}: {gap}");
                }
            }
        }
    }

    #[test]
    fn the_field_side_stands_up_as_a_false_flange() {
        // Rolling radius r = R0 − z: the band's bottom is deeper than the tread just
        // beyond it on the field side by about d less the tread's fall over W/2.
        let p = s1002();
        let (d, w) = (2e-3, 0.04);
        let worn = hollow_worn(&p, d, w, 0.0).unwrap();
        let r = |prof: &Profile, y: f64| -prof.z_at(y).unwrap();
        let step = r(&worn, 0.5 * w + 1e-3) - r(&worn, 0.0);
        let fall = p.z_at(0.5 * w + 1e-3).unwrap() - p.z_at(0.0).unwrap();
        assert!((step - (d - fall)).abs() < 1e-9, "{step} vs {}", d - fall);
        assert!(step > 0.5 * d, "false flange {step}");
    }

    #[test]
    fn bad_parameters_name_their_field() {
        let p = s1002();
        let field = |d: f64, w: f64| match hollow_worn(&p, d, w, 0.0) {
            Err(Error::Input { field, .. }) => field,
            other => panic!("{other:?}"),
        };
        assert_eq!(field(-1e-3, 0.04), "vehicle.wheel_hollow_depth_mm");
        assert_eq!(field(6e-3, 0.04), "vehicle.wheel_hollow_depth_mm");
        assert_eq!(field(1e-3, 0.0), "vehicle.wheel_hollow_width_mm");
        assert_eq!(field(1e-3, 0.2), "vehicle.wheel_hollow_width_mm");
        let rail = builtin("60E1").unwrap();
        assert!(hollow_worn(&rail, 1e-3, 0.04, 0.0).is_err());
    }
}
