//! The wheel's cross-section in the r–z half-plane (docs/model.md §4): a parameterised generic
//! freight wheel ([`WheelGeometry`], its parameters a study table) or a closed polygon read from a file ([`Outline`]).
//!
//! Coordinates: r from the axle axis, z along the axle, positive towards the field side
//! (docs/model.md §0: y positive towards the field side), **z = 0 on the tread centre line**,
//! where the nominal contact is (radius r₀ = D/2 = 0.46 m). The flange is on the gauge
//! side, z < 0.
//!
//! The generic wheel is four blocks: rim (r₀ − t_rim ≤ r ≤ r₀, z_b ≤ z ≤ z_b + w_rim with
//! z_b = −tread datum), a rectangular flange on the rim's back face, a web of constant
//! axial thickness whose centre line runs from (r_hub, z_c + offset) to (r₀ − t_rim, z_c)
//! (z_c the rim's centre plane; offset 0 is a straight web), and the hub (bore radius to
//! hub radius, length L centred on the web's hub end).
//!
//! **Mass.** The volume of a body of revolution is V = 2π ∫ r dA (Pappus); for a polygon
//! ∫ r dA = ⅙ Σ (r_i + r_{i+1})(r_i z_{i+1} − r_{i+1} z_i). The defaults are proportioned
//! so that the wheel (305.9 kg) plus its share of the axle weighs m_w = 350 kg. **Axle
//! share (A):** the wheel seat, the solid axle cylinder inside the bore (radius of the bore,
//! length of the hub, 44.1 kg), which moves rigidly with the hub. The rest of the unsprung
//! mass model (axle body, bearings) is not part of the wheel's mass budget.

pub use super::outline::Outline;
use crate::study::WheelGeometry;
use crate::{Error, Result};

/// Density of wheel steel (kg/m³), also used for the axle share.
pub const STEEL_DENSITY: f64 = 7850.0;

/// Key radii and axial positions of a [`WheelGeometry`] (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Layout {
    /// Tread (nominal rolling) radius r₀.
    pub r_tread: f64,
    /// Rim inner radius.
    pub r_rim: f64,
    /// Hub outer radius.
    pub r_hub: f64,
    /// Bore radius.
    pub r_bore: f64,
    /// Rim back (flange-side) and front faces.
    pub z_back: f64,
    pub z_front: f64,
    /// Web centre at the rim and at the hub.
    pub z_web_rim: f64,
    pub z_web_hub: f64,
    /// Hub ends.
    pub z_hub0: f64,
    pub z_hub1: f64,
}

impl WheelGeometry {
    /// Checks the proportions; `file` names the study file in errors (fields are
    /// `vehicle.wheel_geometry.*`).
    pub fn validate(&self, file: &str) -> Result<Layout> {
        let f = |name: &str| format!("vehicle.wheel_geometry.{name}");
        let fields = [
            ("nominal_diameter_m", self.nominal_diameter_m),
            ("rim_width_m", self.rim_width_m),
            ("rim_thickness_m", self.rim_thickness_m),
            ("tread_datum_m", self.tread_datum_m),
            ("web_thickness_m", self.web_thickness_m),
            ("hub_bore_diameter_m", self.hub_bore_diameter_m),
            ("hub_outer_diameter_m", self.hub_outer_diameter_m),
            ("hub_length_m", self.hub_length_m),
        ];
        for (name, v) in fields {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::input(
                    file,
                    f(name),
                    format!("must be a positive length, found {v}"),
                ));
            }
        }
        for (name, v) in [
            ("flange_height_m", self.flange_height_m),
            ("flange_width_m", self.flange_width_m),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::input(
                    file,
                    f(name),
                    format!("must be a non-negative length, found {v}"),
                ));
            }
        }
        if !self.web_offset_m.is_finite() {
            return Err(Error::input(file, f("web_offset_m"), "must be finite"));
        }
        let l = self.layout();
        let need = |ok: bool, name: &str, why: String| {
            if ok {
                Ok(())
            } else {
                Err(Error::input(file, f(name), why))
            }
        };
        need(
            l.r_rim > l.r_hub,
            "rim_thickness_m",
            format!(
                "the rim's inner radius {:.4} m must exceed the hub's outer radius {:.4} m",
                l.r_rim, l.r_hub
            ),
        )?;
        need(
            l.r_hub > l.r_bore,
            "hub_bore_diameter_m",
            "the bore must be smaller than the hub's outer diameter".into(),
        )?;
        need(
            self.tread_datum_m < self.rim_width_m,
            "tread_datum_m",
            format!(
                "the tread centre line must lie on the rim (datum < rim width {})",
                self.rim_width_m
            ),
        )?;
        need(
            self.web_thickness_m < self.rim_width_m,
            "web_thickness_m",
            "the web must be thinner than the rim is wide".into(),
        )?;
        need(
            self.web_thickness_m < self.hub_length_m,
            "web_thickness_m",
            "the web must be thinner than the hub is long".into(),
        )?;
        need(
            self.web_offset_m.abs() + 0.5 * self.web_thickness_m < 0.5 * self.hub_length_m,
            "web_offset_m",
            "the web's hub end must lie within the hub's length".into(),
        )?;
        if self.flange_height_m > 0.0 {
            need(
                self.flange_width_m > 0.0 && self.flange_width_m < self.tread_datum_m,
                "flange_width_m",
                "the flange must be wider than 0 and end before the tread centre line".into(),
            )?;
        }
        Ok(l)
    }

    /// The key radii and positions (no checks).
    pub fn layout(&self) -> Layout {
        let r_tread = 0.5 * self.nominal_diameter_m;
        let z_back = -self.tread_datum_m;
        let z_front = z_back + self.rim_width_m;
        let z_web_rim = 0.5 * (z_back + z_front);
        let z_web_hub = z_web_rim + self.web_offset_m;
        Layout {
            r_tread,
            r_rim: r_tread - self.rim_thickness_m,
            r_hub: 0.5 * self.hub_outer_diameter_m,
            r_bore: 0.5 * self.hub_bore_diameter_m,
            z_back,
            z_front,
            z_web_rim,
            z_web_hub,
            z_hub0: z_web_hub - 0.5 * self.hub_length_m,
            z_hub1: z_web_hub + 0.5 * self.hub_length_m,
        }
    }

    /// The section as a counter-clockwise polygon (r, z).
    pub fn outline(&self) -> Vec<[f64; 2]> {
        let l = self.layout();
        let t2 = 0.5 * self.web_thickness_m;
        let mut p = vec![
            [l.r_bore, l.z_hub0],
            [l.r_hub, l.z_hub0],
            [l.r_hub, l.z_web_hub - t2],
            [l.r_rim, l.z_web_rim - t2],
            [l.r_rim, l.z_back],
        ];
        if self.flange_height_m > 0.0 {
            let rf = l.r_tread + self.flange_height_m;
            let zf = l.z_back + self.flange_width_m;
            p.extend([[rf, l.z_back], [rf, zf], [l.r_tread, zf]]);
        } else {
            p.push([l.r_tread, l.z_back]);
        }
        p.extend([
            [l.r_tread, 0.0],
            [l.r_tread, l.z_front],
            [l.r_rim, l.z_front],
            [l.r_rim, l.z_web_rim + t2],
            [l.r_hub, l.z_web_hub + t2],
            [l.r_hub, l.z_hub1],
            [l.r_bore, l.z_hub1],
        ]);
        if signed_area(&p) < 0.0 {
            p.reverse();
        }
        p
    }
}

/// Signed area of a polygon (positive when counter-clockwise in the r–z plane).
pub fn signed_area(p: &[[f64; 2]]) -> f64 {
    let n = p.len();
    (0..n)
        .map(|i| {
            let (a, b) = (p[i], p[(i + 1) % n]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum::<f64>()
        * 0.5
}

/// Volume of the body of revolution of a polygon, 2π ∫ r dA (m³).
pub fn revolved_volume(p: &[[f64; 2]]) -> f64 {
    let n = p.len();
    let s: f64 = (0..n)
        .map(|i| {
            let (a, b) = (p[i], p[(i + 1) % n]);
            (a[0] + b[0]) * (a[0] * b[1] - b[0] * a[1])
        })
        .sum();
    2.0 * std::f64::consts::PI * (s / 6.0).abs()
}

/// Mass of the axle share (A): the solid wheel seat of radius `r_bore` and length
/// `seat_length` (kg).
pub fn axle_share_kg(r_bore: f64, seat_length: f64) -> f64 {
    STEEL_DENSITY * std::f64::consts::PI * r_bore * r_bore * seat_length
}

/// The cross-section of the flexible wheel: generic or read from a file.
#[derive(Debug, Clone, PartialEq)]
pub enum WheelSection {
    Generic(WheelGeometry),
    Outline(Outline),
}

impl Default for WheelSection {
    fn default() -> Self {
        WheelSection::Generic(WheelGeometry::default())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_wheel_with_seat_weighs_350_kg() {
        let g = WheelGeometry::default();
        let l = g.validate("t").unwrap();
        let wheel = STEEL_DENSITY * revolved_volume(&g.outline());
        let seat = axle_share_kg(l.r_bore, g.hub_length_m);
        // Closed form by parts: rim, flange, web (parallelogram: ∫ r dA = t (r_rim² − r_hub²)/2), hub.
        let pi = std::f64::consts::PI;
        let parts = pi
            * STEEL_DENSITY
            * ((l.r_tread.powi(2) - l.r_rim.powi(2)) * g.rim_width_m
                + ((l.r_tread + g.flange_height_m).powi(2) - l.r_tread.powi(2)) * g.flange_width_m
                + g.web_thickness_m * (l.r_rim.powi(2) - l.r_hub.powi(2))
                + (l.r_hub.powi(2) - l.r_bore.powi(2)) * g.hub_length_m);
        assert!((wheel / parts - 1.0).abs() < 1e-12, "{wheel} vs {parts}");
        assert!(
            (wheel + seat - 350.0).abs() < 0.5,
            "wheel {wheel} + seat {seat}"
        );
    }
}
