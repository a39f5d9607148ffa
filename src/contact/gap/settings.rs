//! Where the wheel is and how the potential contact area is discretised
//! ([`GeometrySettings`]).

use crate::{Error, Result};
use serde::{Deserialize, Serialize};

/// Where the wheel is and how the potential contact area is discretised (SI).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeometrySettings {
    /// Nominal rolling radius R0 (m) at the wheel profile's datum. Default 0.46.
    pub wheel_radius_m: f64,
    /// Lateral shift u of the wheel (m, + towards the field side). Default 0.
    pub lateral_shift_m: f64,
    /// Cell length Δx along the track (m). Default 0.5 mm.
    pub cell_x_m: f64,
    /// Cell width Δy (m). Default 0.5 mm.
    pub cell_y_m: f64,
    /// Regions of potential contact whose boxes are closer than this (m) share one grid
    /// (elastic interaction kept). Default 10 mm ([`super`] docs).
    pub merge_distance_m: f64,
}

impl Default for GeometrySettings {
    fn default() -> Self {
        Self {
            wheel_radius_m: 0.46,
            lateral_shift_m: 0.0,
            cell_x_m: 0.5e-3,
            cell_y_m: 0.5e-3,
            merge_distance_m: 0.01,
        }
    }
}

impl GeometrySettings {
    /// Checks ranges; errors name `file` and the field.
    pub fn validate(&self, file: &str) -> Result<()> {
        let positive = |v: f64, field: &str, limit: f64| {
            if v.is_finite() && v > 0.0 && v <= limit {
                Ok(())
            } else {
                Err(Error::input(
                    file,
                    field,
                    format!("must be positive and at most {limit} m, found {v} m"),
                ))
            }
        };
        positive(self.wheel_radius_m, "wheel_radius_m", 5.0)?;
        positive(self.cell_x_m, "cell_x_m", 0.01)?;
        positive(self.cell_y_m, "cell_y_m", 0.01)?;
        if !self.lateral_shift_m.is_finite() || self.lateral_shift_m.abs() > 0.1 {
            return Err(Error::input(
                file,
                "lateral_shift_m",
                format!("must be within ±0.1 m, found {} m", self.lateral_shift_m),
            ));
        }
        if !(self.merge_distance_m.is_finite() && self.merge_distance_m >= 0.0) {
            return Err(Error::input(
                file,
                "merge_distance_m",
                format!("must be ≥ 0, found {} m", self.merge_distance_m),
            ));
        }
        Ok(())
    }
}
