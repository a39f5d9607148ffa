//! Tier-1 wheel–rail contact: the non-linear Hertz spring with loss of contact
//! (docs/model.md §5).
//!
//! $$ F(\delta) = C_H\,\max(\delta, 0)^{3/2} $$
//!
//! with the approach δ (m, > 0 in compression) and the force F (N, > 0 in compression).
//! The constant C_H (N/m^{3/2}) is set from the linearised stiffness k_H at the static
//! load F0: dF/dδ = (3/2)·C_H·δ^{1/2} = (3/2)·F/δ, so at F0
//!
//! $$ \delta_0 = \frac{3}{2}\frac{F_0}{k_H}, \qquad C_H = \frac{F_0}{\delta_0^{3/2}}. $$
//!
//! Reference case: F0 = 100 kN, k_H = 1440 kN/mm → δ0 = 104.2 µm,
//! C_H = 9.41·10¹⁰ N/m^{3/2}.

use crate::study::{ContactConfig, VehicleConfig};
use crate::{Error, Result};

/// A Hertz spring `F = C_H·max(δ, 0)^{3/2}`, remembering the static load it was tuned at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HertzContact {
    /// C_H (N/m^{3/2}).
    pub c_h: f64,
    /// The static load F0 (N) at which the linearised stiffness was given.
    pub static_load: f64,
}

impl HertzContact {
    /// The spring whose tangent stiffness at `static_load` (N) is `linear_stiffness` (N/m).
    pub fn from_linear_stiffness(static_load: f64, linear_stiffness: f64) -> Result<Self> {
        if !(static_load.is_finite() && static_load > 0.0) {
            return Err(Error::input(
                "contact",
                "vehicle.static_load_kn",
                format!("must be positive, found {} N", static_load),
            ));
        }
        if !(linear_stiffness.is_finite() && linear_stiffness > 0.0) {
            return Err(Error::input(
                "contact",
                "contact.hertz_stiffness_kn_per_mm",
                format!("must be positive, found {} N/m", linear_stiffness),
            ));
        }
        let delta0 = 1.5 * static_load / linear_stiffness;
        Ok(Self {
            c_h: static_load / delta0.powf(1.5),
            static_load,
        })
    }

    /// The Hertz law of a study: F0 = `vehicle.static_load_kn` and k_H =
    /// `contact.hertz_stiffness_kn_per_mm` in SI, errors naming `file` and the field.
    pub fn from_config(v: &VehicleConfig, c: &ContactConfig, file: &str) -> Result<Self> {
        Self::from_linear_stiffness(v.static_load_kn * 1e3, c.hertz_stiffness_kn_per_mm * 1e6)
            .map_err(|e| e.in_file(file))
    }

    /// Contact force F(δ) (N).
    #[inline]
    pub fn force(&self, delta: f64) -> f64 {
        if delta > 0.0 {
            self.c_h * delta * delta.sqrt()
        } else {
            0.0
        }
    }

    /// Tangent stiffness dF/dδ = (3/2)·C_H·δ^{1/2} (N/m), zero out of contact.
    #[inline]
    pub fn stiffness(&self, delta: f64) -> f64 {
        if delta > 0.0 {
            1.5 * self.c_h * delta.sqrt()
        } else {
            0.0
        }
    }

    /// The approach that carries `force` (N): δ = (F / C_H)^{2/3}, zero for F ≤ 0.
    pub fn approach(&self, force: f64) -> f64 {
        if force > 0.0 {
            (force / self.c_h).powf(2.0 / 3.0)
        } else {
            0.0
        }
    }

    /// Static approach δ0 = (F0 / C_H)^{2/3} = 1.5·F0/k_H (m).
    pub fn static_approach(&self) -> f64 {
        self.approach(self.static_load)
    }

    /// Linearised stiffness at F0, k_H = 1.5·F0/δ0 (N/m).
    pub fn linear_stiffness(&self) -> f64 {
        self.stiffness(self.static_approach())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_case_constants() {
        let h = HertzContact::from_linear_stiffness(100e3, 1440e6).unwrap();
        // δ0 = 1.5·1e5/1.44e9 = 104.1667 µm; C_H = 1e5 / δ0^1.5.
        let d0 = 1.5e5 / 1.44e9;
        assert!((h.static_approach() - d0).abs() < 1e-12 * d0);
        assert!((h.c_h - 1e5 / d0.powf(1.5)).abs() < 1e-9 * h.c_h);
        assert!((h.c_h / 9.41e10 - 1.0).abs() < 2e-3);
        assert!((h.linear_stiffness() / 1440e6 - 1.0).abs() < 1e-12);
        assert!((h.force(d0) / 1e5 - 1.0).abs() < 1e-12);
    }

    #[test]
    fn stiffness_is_the_derivative_and_no_tension() {
        let h = HertzContact::from_linear_stiffness(100e3, 1440e6).unwrap();
        for &d in &[1e-6, 5e-5, 1e-4, 3e-4] {
            let e = 1e-6 * d;
            let fd = (h.force(d + e) - h.force(d - e)) / (2.0 * e);
            assert!((fd / h.stiffness(d) - 1.0).abs() < 1e-6, "δ = {d}");
            assert!((h.approach(h.force(d)) / d - 1.0).abs() < 1e-12);
        }
        assert_eq!(h.force(-1e-5), 0.0);
        assert_eq!(h.force(0.0), 0.0);
        assert_eq!(h.stiffness(-1e-5), 0.0);
    }

    #[test]
    fn bad_parameters_are_input_errors() {
        assert!(HertzContact::from_linear_stiffness(0.0, 1e9)
            .unwrap_err()
            .is_input());
        assert!(HertzContact::from_linear_stiffness(1e5, -1.0)
            .unwrap_err()
            .is_input());
    }
}
