//! The generic crossing designed for a dip angle (docs/model.md §6): the vertical offsets of
//! wing and nose that make the design wheel's rigid trajectory the V
//! ([`crate::geometry::crossing::generic`]), checked by the dip angle estimated from the
//! quasi-static trajectory under the study's Hertz law, and redesigned once if it misses.

use super::dip::{dip_of, DipEstimate};
use crate::contact::HertzContact;
use crate::geometry::crossing::generic::design::{BaseHeights, DesignWheel};
use crate::geometry::crossing::{GenericCrossing, GenericCrossingParams};
use crate::geometry::profile::Profile;
use crate::{Error, Result};

fn bad(field: &str, reason: String) -> Error {
    Error::input("crossing", field, reason)
}

/// The crossing designed for dip angle `target_dip_rad` (module docs, [`crate::geometry::crossing::generic::design`]): the
/// offsets that make the rigid first touch of `wheel` (radius `wheel_radius_m`,
/// lateral shift `lateral_shift_m`) follow the V of `params`, and the dip angle
/// estimated from its static trajectory under `contact` (its static load and
/// stiffness; [`dip_of`]).
///
/// The V has exactly the slope change α at x_t and straight sides next to it, so the
/// estimate (lines fitted next to the two-contact zone) returns α to within the design
/// tolerance; if it differs by more than [`DIP_TOLERANCE_RAD`], the V is redesigned
/// once for α + (α − estimate).
///
/// Errors (`crossing.<field>`): a target that is not positive and finite or not below
/// 200 mrad, a V that does not fit ([`VDesign::check`]), a wheel that does not meet
/// the rails where the V needs them.
pub fn design_generic(
    params: GenericCrossingParams,
    wheel: &Profile,
    wheel_radius_m: f64,
    lateral_shift_m: f64,
    target_dip_rad: f64,
    contact: &HertzContact,
) -> Result<(GenericCrossing, DipEstimate)> {
    const FIELD: &str = "crossing.dip_angle_mrad";
    if !(target_dip_rad.is_finite() && target_dip_rad > 0.0 && target_dip_rad < 0.2) {
        return Err(bad(
            FIELD,
            format!(
                "must be positive and below 200 mrad, found {} mrad",
                target_dip_rad * 1e3
            ),
        ));
    }
    if !(wheel_radius_m.is_finite() && wheel_radius_m > 0.1) {
        return Err(bad(
            "vehicle.wheel_radius_mm",
            format!("must exceed 100 mm, found {} m", wheel_radius_m),
        ));
    }
    if !lateral_shift_m.is_finite() || lateral_shift_m.abs() > 0.03 {
        return Err(bad(
            "vehicle.lateral_shift_mm",
            format!("must lie within ±30 mm, found {} m", lateral_shift_m),
        ));
    }
    let base = GenericCrossing::new(params)?;
    let w = DesignWheel {
        profile: wheel,
        radius_m: wheel_radius_m,
        lateral_shift_m,
    };
    let heights0 = BaseHeights::of(&base, &w)?;
    let build = |alpha: f64| -> Result<(GenericCrossing, DipEstimate)> {
        let v = base.params().v_design(alpha);
        let offsets = heights0.offsets_for(&base, &w, &v)?;
        let c = base.with_offsets(v, offsets);
        let est = dip_of(&c, wheel, wheel_radius_m, lateral_shift_m, contact).map_err(|e| {
            bad(
                FIELD,
                format!(
                    "{} mrad: the designed crossing's trajectory has no usable \
                             wing-to-nose transition ({e})",
                    target_dip_rad * 1e3
                ),
            )
        })?;
        Ok((c, est))
    };
    let first = build(target_dip_rad)?;
    let err = first.1.estimated_dip_angle_mrad * 1e-3 - target_dip_rad;
    if err.abs() <= DIP_TOLERANCE_RAD {
        return Ok(first);
    }
    let second = build(target_dip_rad - err)?;
    let err2 = second.1.estimated_dip_angle_mrad * 1e-3 - target_dip_rad;
    Ok(if err2.abs() < err.abs() {
        second
    } else {
        first
    })
}

/// Tolerance of [`design_generic`] on the estimated dip angle (rad) before it
/// redesigns once.
pub const DIP_TOLERANCE_RAD: f64 = 0.05e-3;
