//! `vehicle.wheel_geometry`: the parameters of the generic freight-wheel cross-section of
//! the flexible wheel (docs/model.md §4). The wheel stage turns them into the section's
//! outline and mesh (`crate::wheel::section`).

use serde::{Deserialize, Serialize};

/// Parameters of the generic freight-wheel cross-section (SI: metres). Dimensions are
/// generic (A), chosen for a 920 mm freight wheel whose mass with the wheel seat is 350 kg.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct WheelGeometry {
    /// Nominal (tread) diameter at the tread centre line, 2 r₀.
    pub nominal_diameter_m: f64,
    /// Axial width of the rim.
    pub rim_width_m: f64,
    /// Radial thickness of the rim below the tread.
    pub rim_thickness_m: f64,
    /// Axial distance from the rim's back (flange-side) face to the tread centre line.
    pub tread_datum_m: f64,
    /// Flange height above the tread (0: no flange).
    pub flange_height_m: f64,
    /// Axial width of the flange, measured from the rim's back face.
    pub flange_width_m: f64,
    /// Axial thickness of the web.
    pub web_thickness_m: f64,
    /// Axial offset of the web's centre at the hub from its centre at the rim (0: straight
    /// web; negative: hub towards the flange side).
    pub web_offset_m: f64,
    /// Diameter of the hub bore (the axle's wheel seat).
    pub hub_bore_diameter_m: f64,
    /// Outer diameter of the hub.
    pub hub_outer_diameter_m: f64,
    /// Axial length of the hub (and of the wheel seat).
    pub hub_length_m: f64,
}

impl Default for WheelGeometry {
    fn default() -> Self {
        Self {
            nominal_diameter_m: 0.92,
            rim_width_m: 0.135,
            rim_thickness_m: 0.050,
            tread_datum_m: 0.070,
            flange_height_m: 0.028,
            flange_width_m: 0.032,
            web_thickness_m: 0.022,
            web_offset_m: -0.030,
            hub_bore_diameter_m: 0.200,
            hub_outer_diameter_m: 0.310,
            hub_length_m: 0.179,
        }
    }
}
