//! The wheel as the noise model sees it: rigid-body motion on the primary suspension plus an
//! optional list of elastic modes, each given as plain data (natural frequency, modal
//! damping ratio, modal mass at the contact, direction and number of nodal diameters), so
//! the flexible wheel's modal synthesis (src/wheel/) can hand its modes over and tests can use
//! synthetic sets.
//!
//! Receptance at the contact, vertical (displacement along the contact force on the wheel):
//! $$ \alpha_W(\omega) = \frac{1}{k_{ps} + j\omega c_{ps} - \omega^2 m_w} +
//!    \sum_n \frac{1}{M_n(\omega_n^2 - \omega^2 + 2j\zeta_n\omega_n\omega)}, $$
//! $M_n$ the modal mass at the contact (mass-normalised mode shape φ_n: $M_n = 1/\varphi_n(c)^2$).
//!
//! Radiated power per mean-square contact force, modes summed incoherently (TWINS-type):
//! $$ \frac{W_W}{\overline{F^2}} = \rho_0 c_0\,\omega^2\Big[\sigma_{r,1} S_r |\alpha_{rb}|^2 +
//!    \sum_n \sigma_n S_n \mu_n |\alpha_n|^2\Big], $$
//! $\alpha_{rb}$ the rigid-body term (radial n = 1, tread band $S_r = 2\pi a b$),
//! $\mu_n = \langle \overline{v^2}\rangle_S / \overline{v_c^2}$ the ratio of the mode's surface
//! mean-square velocity to that at the contact: by default the kinetic-energy estimate
//! $\mu_n = M_n/M_w$ (the mass-weighted mean square of a mode normalised to unit contact
//! velocity is $M_n/M_w$; taken equal to the surface mean square, (A)), or given per mode.
//! Axial modes radiate from both faces, $S_n = 2\pi(a^2 - a_h^2)$; radial modes from the tread
//! band $2\pi a b$; σ_n from [`super::radiation::wheel_mode_efficiency`].
//!
//! **From the flexible wheel's modal model** ([`WheelDynamics::from_modes`]): mode k of
//! [`crate::wheel::WheelModes`] has the radial point-receptance gain $g_k$ at the contact, so
//! $M_k = 1/g_k$, $f_k = \omega_k/2\pi$, ζ the given modal damping ratio; modes that do not
//! move the contact are left out by the rule of [`crate::wheel::FlexibleWheel::new`]
//! ($g_k \le 10^{-12}\max g$), so $\alpha_W$ here equals the time loop's flexible receptance.
//! Axial and radial modes keep their family and n; a *circumferential* mode (tangential
//! motion dominant) radiates only through the radial motion of its tread band, taken as the
//! $\cos n\theta$ pattern of its contact displacement, uniform across the rim width (A):
//! $\mu = 1$ for n = 0 and $\mu = 1/2$ (the mean of $\cos^2 n\theta$) for n ≥ 1, radiating as
//! a radial mode (tangential surface motion radiates nothing).

use super::radiation::{wheel_mode_efficiency, RadiationFamily};
use crate::wheel::ModeFamily;
use crate::wheel::RigidWheel;
use crate::Result;
use num_complex::Complex64 as C64;
use std::f64::consts::PI;

/// One elastic wheel mode.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WheelMode {
    /// Natural frequency (Hz).
    pub frequency_hz: f64,
    /// Modal damping ratio ζ.
    pub damping_ratio: f64,
    /// Modal mass at the contact, vertical (kg).
    pub modal_mass_kg: f64,
    pub kind: RadiationFamily,
    /// Number of nodal diameters.
    pub n: u32,
    /// Surface mean-square velocity per contact mean-square velocity; `None`: M_n/M_w.
    pub surface_velocity_ratio: Option<f64>,
}

impl WheelMode {
    /// Modal receptance at the contact (m/N).
    pub fn receptance(&self, omega: f64) -> C64 {
        let wn = 2.0 * PI * self.frequency_hz;
        1.0 / (self.modal_mass_kg
            * C64::new(
                wn * wn - omega * omega,
                2.0 * self.damping_ratio * wn * omega,
            ))
    }
}

/// Geometry of the radiating wheel (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RadiatingWheel {
    /// Wheel (tread) radius a (m).
    pub radius: f64,
    /// Rim (tread band) width b (m).
    pub rim_width: f64,
    /// Hub radius a_h (m): the faces radiate between a_h and a.
    pub hub_radius: f64,
    /// Wheel mass M_w for the kinetic-energy estimate of μ_n (kg).
    pub mass: f64,
}

impl Default for RadiatingWheel {
    /// 920 mm freight wheel (docs/model.md §4), rim 135 mm, hub 0.1 m, 350 kg (A).
    fn default() -> Self {
        Self {
            radius: 0.46,
            rim_width: 0.135,
            hub_radius: 0.1,
            mass: 350.0,
        }
    }
}

/// Rigid-body wheel plus elastic modes.
#[derive(Debug, Clone, PartialEq)]
pub struct WheelDynamics {
    pub rigid: RigidWheel,
    pub modes: Vec<WheelMode>,
    pub geometry: RadiatingWheel,
}

impl WheelDynamics {
    /// The rigid wheel alone (rigid-body radiation only).
    pub fn rigid(rigid: RigidWheel, geometry: RadiatingWheel) -> Self {
        Self {
            rigid,
            modes: Vec::new(),
            geometry,
        }
    }

    /// The flexible wheel: `rigid` plus every mode of `modes` that moves the contact, each
    /// with the modal damping ratio ζ = `damping_ratio` (see the module doc).
    pub fn from_modes(
        rigid: RigidWheel,
        modes: &crate::wheel::WheelModes,
        damping_ratio: f64,
        geometry: RadiatingWheel,
    ) -> Result<Self> {
        crate::wheel::receptance::check_damping_ratio(damping_ratio)?;
        let modes = crate::wheel::receptance::contact_modes(modes)
            .map(|m| {
                let (kind, ratio) = match m.kind {
                    ModeFamily::Axial => (RadiationFamily::Axial, None),
                    ModeFamily::Radial => (RadiationFamily::Radial, None),
                    ModeFamily::Circumferential => (
                        RadiationFamily::Radial,
                        Some(if m.n == 0 { 1.0 } else { 0.5 }),
                    ),
                };
                WheelMode {
                    frequency_hz: m.omega / (2.0 * PI),
                    damping_ratio,
                    modal_mass_kg: 1.0 / m.gain,
                    kind,
                    n: m.n,
                    surface_velocity_ratio: ratio,
                }
            })
            .collect();
        Ok(Self {
            rigid,
            modes,
            geometry,
        })
    }

    /// $\alpha_W$ at the contact (m/N).
    pub fn receptance(&self, omega: f64) -> C64 {
        self.rigid.receptance(omega) + self.modes.iter().map(|m| m.receptance(omega)).sum::<C64>()
    }

    /// Radiating area (m²) of a mode of the given kind.
    pub fn area(&self, kind: RadiationFamily) -> f64 {
        let g = &self.geometry;
        match kind {
            RadiationFamily::Axial => 2.0 * PI * (g.radius.powi(2) - g.hub_radius.powi(2)),
            RadiationFamily::Radial => 2.0 * PI * g.radius * g.rim_width,
        }
    }

    /// $W_W/\overline{F^2}$ (W/N²) at ω for air of density ρ₀ and sound speed c₀.
    pub fn power_per_force2(&self, omega: f64, rho: f64, c: f64) -> f64 {
        let g = &self.geometry;
        let ka = omega / c * g.radius;
        let sigma = |kind, n| wheel_mode_efficiency(kind, n, ka, g.radius, g.rim_width);
        let rigid = sigma(RadiationFamily::Radial, 1)
            * self.area(RadiationFamily::Radial)
            * self.rigid.receptance(omega).norm_sqr();
        let modal: f64 = self
            .modes
            .iter()
            .map(|m| {
                let mu = m.surface_velocity_ratio.unwrap_or(m.modal_mass_kg / g.mass);
                sigma(m.kind, m.n) * self.area(m.kind) * mu * m.receptance(omega).norm_sqr()
            })
            .sum();
        rho * c * omega * omega * (rigid + modal)
    }
}
