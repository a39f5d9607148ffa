//! What determines a contact table besides the surface and the wheel profile
//! ([`TableSettings`]), and the first guess of an approach.

use crate::contact::gap::GeometrySettings;
use crate::contact::halfspace::ElasticPair;
use crate::contact::hertz_ref::hertz_ellipse;
use crate::contact::norm::NormParams;
use crate::{Error, Result};
use serde::{Deserialize, Serialize};

/// Everything that determines a contact table besides the surface and the wheel profile
/// (SI units). Part of the cache key.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableSettings {
    /// Young's modulus of wheel and rail (Pa). Default 210 GPa.
    pub youngs_modulus_pa: f64,
    /// Poisson's ratio of wheel and rail. Default 0.3.
    pub poisson_ratio: f64,
    /// Static wheel load F0 (N). Default 100 kN.
    pub static_load_n: f64,
    /// The approaches reach the one carrying this multiple of F0. Default 5.
    pub max_load_factor: f64,
    /// Spacing of the table positions (m). Default 10 mm (the profile spacing).
    pub spacing_m: f64,
    /// Approach intervals N per position (N + 1 nodes). Default 16.
    pub approaches: usize,
    /// NORM tolerance ([`NormParams::tol`]). Default 1e-6.
    pub norm_tol: f64,
    /// NORM iteration limit. Default 2000.
    pub norm_max_iter: usize,
    /// Wheel radius, lateral shift, cells, merge distance.
    pub geometry: GeometrySettings,
}

impl Default for TableSettings {
    fn default() -> Self {
        let n = NormParams::default();
        Self {
            youngs_modulus_pa: 210e9,
            poisson_ratio: 0.3,
            static_load_n: 100e3,
            max_load_factor: 5.0,
            spacing_m: 0.01,
            approaches: 16,
            norm_tol: n.tol,
            norm_max_iter: n.max_iter,
            geometry: GeometrySettings::default(),
        }
    }
}

impl TableSettings {
    /// Wheel and rail of the same steel.
    pub fn pair(&self) -> ElasticPair {
        ElasticPair::same(self.youngs_modulus_pa, self.poisson_ratio)
    }

    pub fn params(&self) -> NormParams {
        NormParams {
            tol: self.norm_tol,
            max_iter: self.norm_max_iter,
        }
    }

    /// Checks ranges; errors name `file` and the field.
    pub fn validate(&self, file: &str) -> Result<()> {
        let bad = |field: &str, reason: String| Err(Error::input(file, field, reason));
        if !(self.youngs_modulus_pa.is_finite() && self.youngs_modulus_pa > 0.0) {
            return bad(
                "youngs_modulus_pa",
                format!("must be positive, found {}", self.youngs_modulus_pa),
            );
        }
        if !(self.poisson_ratio > -1.0 && self.poisson_ratio < 0.5) {
            return bad(
                "poisson_ratio",
                format!("must lie in (−1, 0.5), found {}", self.poisson_ratio),
            );
        }
        if !(self.static_load_n.is_finite() && self.static_load_n > 0.0) {
            return bad(
                "static_load_n",
                format!("must be positive, found {} N", self.static_load_n),
            );
        }
        if !(self.max_load_factor.is_finite() && self.max_load_factor >= 1.0) {
            return bad(
                "max_load_factor",
                format!("must be ≥ 1, found {}", self.max_load_factor),
            );
        }
        if !(self.spacing_m.is_finite() && self.spacing_m > 0.0) {
            return bad(
                "spacing_m",
                format!("must be positive, found {} m", self.spacing_m),
            );
        }
        if !(2..=1000).contains(&self.approaches) {
            return bad(
                "approaches",
                format!("must be 2 … 1000, found {}", self.approaches),
            );
        }
        if !(self.norm_tol > 0.0 && self.norm_tol < 0.1 && self.norm_max_iter > 0) {
            return bad(
                "norm_tol",
                format!(
                    "tolerance {} must lie in (0, 0.1) and the iteration limit {} be positive",
                    self.norm_tol, self.norm_max_iter
                ),
            );
        }
        self.geometry.validate(file)
    }
}

/// A first guess of the approach (m) carrying `force` (N): 1.5 × Hertz for a 460 mm wheel
/// on a 300 mm crown. Only sizes the first potential contact area (grown if too small).
pub fn approach_guess(force: f64, pair: &ElasticPair) -> f64 {
    hertz_ellipse(0.5 / 0.46, 0.5 / 0.3, force.max(1.0), pair.e_star())
        .map(|h| 1.5 * h.approach)
        .unwrap_or(3e-4)
}
