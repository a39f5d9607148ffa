//! The flexible wheel at the contact: rigid body on the primary suspension plus the wheel's
//! modes (docs/model.md §4), as a receptance and as an exact discrete system for the time loop.
//!
//! **Receptance** (vertical = radial at the contact, upward displacement per upward force):
//!
//! $$ \alpha_W(\omega) = \frac{1}{k_{ps} + j\omega c_{ps} - \omega^2 m_w}
//!    + \sum_k \frac{g_k}{\omega_k^2 - \omega^2 + 2j\zeta\omega_k\omega}, $$
//!
//! the first term the rigid wheel of [`crate::wheel::rigid`] (same m_w, k_ps, c_ps),
//! the sum the elastic modes of [`super::modal`] (gains g_k, ζ = 0.001). The contact force
//! pushes the wheel's lowest point radially inwards, i.e. upwards, so the radial point
//! receptance adds with the same sign.
//!
//! This is the modal expansion of the wheel on its hub, not a series connection of a rigid
//! body and a clamped wheel. In harmonic 1 the modes are those of the free wheel whose hub
//! translates with the axle share m_w − m_FE: its rigid mode, gain exactly 1/m_w, is the
//! mass term above, and its elastic modes are mass-orthogonal to it, so the sum is exact
//! apart from the suspension, which the elastic modes do not see. That neglects the spring
//! k_ps acting on the hub during the elastic modes, a relative change of a mode's frequency of
//! k_ps y_k²/(2c_1ω_k²) ≤ k_ps/(2m_hω_k²) (y_k the hub's translation in the M̃-normalised
//! mode, y_k² ≤ c_1/m_h), 3·10⁻⁵ for the 44 kg axle share, k_ps = 1 MN/m and ω_k = 2π·100 Hz
//! (the suspension resonance, ≈ 8.5 Hz, lies far below the first wheel mode), and the damper
//! c_ps acting on the hub's part of the elastic motion, which changes the receptance's
//! imaginary part by a few per cent of the rigid body's only below ≈ 150 Hz (the test
//! `flexible_wheel_is_the_fe_wheel_on_its_axle` solves the coupled system directly). In the
//! other harmonics the contact force has no resultant and the
//! bore cannot move rigidly, so their modes with the bore held add to the sum as they are.
//! Modes above the limit frequency (and the harmonics from N on) are left out, with no
//! static (residual) correction: what they would add at the contact is the local
//! deformation under the load, which grows without bound as the mesh and the number of
//! harmonics grow (a point load) and is the half-space compliance the contact law already
//! holds (`docs/wheel_flexibility.md`).
//!
//! **Time domain.** Each mode is a single-degree-of-freedom system
//! q̈ + 2ζω_k q̇ + ω_k² q = g_k f, i.e. the rigid-wheel equation with m = 1/g_k,
//! k = ω_k²/g_k, c = 2ζω_k/g_k, so each is discretised exactly for a piecewise-linear force
//! by [`WheelDiscrete`] (first-order hold). The contact displacement is
//! z_W = z_rigid + Σ q_k, hence z_W(n+1) = known(n) + β f_{n+1} with β = Σ β_k. All states
//! are measured from static equilibrium under F0 and driven by f = F − F0, as for the rigid
//! wheel: zero states are the static equilibrium.

use num_complex::Complex64;

use super::modal::WheelModes;
use crate::wheel::{RigidWheel, WheelDiscrete, WheelState};
use crate::{Error, Result};

/// One modal term of the contact receptance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModalTerm {
    /// ω_k (rad/s).
    pub omega: f64,
    /// Modal damping ratio ζ.
    pub zeta: f64,
    /// Gain g_k (m/N·(rad/s)²); 1/g_k is the modal mass at the contact.
    pub gain: f64,
}

/// Rigid body on the primary suspension plus the wheel's modes.
#[derive(Debug, Clone, PartialEq)]
pub struct FlexibleWheel {
    pub rigid: RigidWheel,
    pub modes: Vec<ModalTerm>,
}

impl FlexibleWheel {
    /// The flexible wheel of a modal model; modes that do not move the contact are left out.
    pub fn new(rigid: RigidWheel, modes: &WheelModes, damping_ratio: f64) -> Result<Self> {
        check_damping_ratio(damping_ratio)?;
        let terms = contact_modes(modes)
            .map(|m| ModalTerm {
                omega: m.omega,
                zeta: damping_ratio,
                gain: m.gain,
            })
            .collect();
        Ok(Self {
            rigid,
            modes: terms,
        })
    }

    /// The rigid wheel alone (no modes): reproduces [`RigidWheel`] exactly.
    pub fn rigid_only(rigid: RigidWheel) -> Self {
        Self {
            rigid,
            modes: Vec::new(),
        }
    }

    /// The modes' part of the receptance (m/N).
    pub fn modal_receptance(&self, omega: f64) -> Complex64 {
        self.modes
            .iter()
            .map(|m| {
                m.gain
                    / Complex64::new(
                        m.omega * m.omega - omega * omega,
                        2.0 * m.zeta * m.omega * omega,
                    )
            })
            .sum()
    }

    /// Receptance at the contact, rigid body plus modes (m/N).
    pub fn receptance(&self, omega: f64) -> Complex64 {
        self.rigid.receptance(omega) + self.modal_receptance(omega)
    }

    /// Static compliance 1/k_ps + Σ g_k/ω_k² (m/N).
    pub fn static_compliance(&self) -> f64 {
        1.0 / self.rigid.stiffness
            + self
                .modes
                .iter()
                .map(|m| m.gain / (m.omega * m.omega))
                .sum::<f64>()
    }

    /// The exact first-order-hold discretisation at time step `dt` (s).
    pub fn discretise(&self, dt: f64) -> Result<FlexibleDiscrete> {
        let rigid = WheelDiscrete::new(&self.rigid, dt)?;
        let modes = self
            .modes
            .iter()
            .map(|m| {
                let w = RigidWheel {
                    mass: 1.0 / m.gain,
                    stiffness: m.omega * m.omega / m.gain,
                    damping: 2.0 * m.zeta * m.omega / m.gain,
                };
                WheelDiscrete::new(&w, dt)
            })
            .collect::<Result<Vec<_>>>()?;
        let beta = modes.iter().fold(rigid.beta(), |s, m| s + m.beta());
        Ok(FlexibleDiscrete { rigid, modes, beta })
    }
}

/// Refuses a modal damping ratio outside [0, 1) (`vehicle.wheel_damping_ratio`).
pub fn check_damping_ratio(damping_ratio: f64) -> Result<()> {
    if (0.0..1.0).contains(&damping_ratio) {
        Ok(())
    } else {
        Err(Error::input(
            "wheel",
            "vehicle.wheel_damping_ratio",
            format!("must be in [0, 1), found {damping_ratio}"),
        ))
    }
}

/// The modes that move the contact: positive frequency and a gain above 10⁻¹² of the
/// largest (the others are nodal at the contact to rounding).
pub fn contact_modes(modes: &WheelModes) -> impl Iterator<Item = &super::WheelMode> {
    let g_max = modes.modes.iter().map(|m| m.gain).fold(0.0, f64::max);
    modes
        .modes
        .iter()
        .filter(move |m| m.omega > 0.0 && m.gain > 1e-12 * g_max)
}

/// [`FlexibleWheel`] discretised: the rigid body's and each mode's exact FOH systems.
/// State: one [`WheelState`] per part, the rigid body first ([`FlexibleDiscrete::rest`]).
#[derive(Debug, Clone, PartialEq)]
pub struct FlexibleDiscrete {
    pub rigid: WheelDiscrete,
    pub modes: Vec<WheelDiscrete>,
    beta: f64,
}

impl FlexibleDiscrete {
    /// The state at static equilibrium (all zero), rigid body first.
    pub fn rest(&self) -> Vec<WheelState> {
        vec![[0.0; 2]; 1 + self.modes.len()]
    }

    fn parts(&self) -> impl Iterator<Item = &WheelDiscrete> {
        std::iter::once(&self.rigid).chain(&self.modes)
    }

    /// β = Σ β_k: the contact displacement at n+1 per unit f_{n+1} (m/N).
    #[inline]
    pub fn beta(&self) -> f64 {
        self.beta
    }

    /// Contact displacement at n+1 before the current force: Σ [Φ s_n + (Γ − Λ) f_n]₀ (m).
    pub fn known(&self, s: &[WheelState], f_n: f64) -> f64 {
        self.parts().zip(s).map(|(d, s)| d.known(s, f_n)[0]).sum()
    }

    /// Advances every part to n+1 with the force f_n → f_{n+1}.
    pub fn advance(&self, s: &mut [WheelState], f_n: f64, f_next: f64) {
        for (d, s) in self.parts().zip(s.iter_mut()) {
            *s = d.advance(s, f_n, f_next);
        }
    }

    /// Contact displacement of a state, z_rigid + Σ q_k (m, up).
    pub fn displacement(s: &[WheelState]) -> f64 {
        s.iter().map(|s| s[0]).sum()
    }

    /// Discrete Green's function at the contact: displacement at lags 0…n−1 due to a unit
    /// triangular force pulse at lag 0 (m/N); its sum tends to the static compliance.
    pub fn pulse_response(&self, n: usize) -> Vec<f64> {
        let mut out = vec![0.0; n];
        for d in self.parts() {
            for (o, v) in out.iter_mut().zip(d.pulse_response(n)) {
                *o += v;
            }
        }
        out
    }
}
