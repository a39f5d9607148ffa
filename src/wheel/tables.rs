//! The tables of `railimpact wheel modes` (docs/model.md §4): the modal summary (one row per
//! mode) and the point mobilities of the rigid and the flexible wheel.
//!
//! **Modal mass at the contact.** With M̃-normalised shapes, the radial point receptance
//! of mode k of harmonic n is φ_e²/(c_n (ω_k² − ω² + 2jζω_kω)) (see [`super::receptance`]);
//! its modal mass at the contact is m_k = c_n/φ_e² (kg), infinite for a mode with no radial
//! motion there.

use num_complex::Complex64;
use serde::Serialize;

use super::classify::label;
use super::modal::WheelModes;
use super::receptance::FlexibleWheel;

/// One row of the mode table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModeRow {
    /// Number of nodal diameters (circumferential harmonic).
    pub n: u32,
    pub frequency_hz: f64,
    /// Modal mass at the contact, radial (kg); infinite if the contact does not move.
    pub modal_mass_kg: f64,
    pub label: String,
}

/// The mode table (by harmonic, then frequency) and the total mass of the wheel with its
/// axle share (kg).
pub fn modal_summary(modes: &WheelModes) -> (Vec<ModeRow>, f64) {
    let rows = modes
        .modes
        .iter()
        .map(|m| ModeRow {
            n: m.n,
            frequency_hz: m.omega / (2.0 * std::f64::consts::PI),
            modal_mass_kg: if m.gain > 0.0 {
                1.0 / m.gain
            } else {
                f64::INFINITY
            },
            label: label(m.kind, m.nodal_circles),
        })
        .collect();
    (rows, modes.fe_mass_kg + modes.axle_share_kg)
}

/// Point mobility Y = jω α at the contact of both wheel models at one frequency.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MobilityRow {
    pub frequency_hz: f64,
    /// Rigid wheel on its primary suspension (m/(N·s)).
    pub rigid: Complex64,
    /// Flexible wheel: the same rigid body plus the wheel's modes (m/(N·s)).
    pub flexible: Complex64,
}

/// The point mobilities of the rigid and the flexible wheel at `frequencies_hz`.
pub fn mobility_table(wheel: &FlexibleWheel, frequencies_hz: &[f64]) -> Vec<MobilityRow> {
    frequencies_hz
        .iter()
        .map(|&f| {
            let w = 2.0 * std::f64::consts::PI * f;
            let jw = Complex64::new(0.0, w);
            MobilityRow {
                frequency_hz: f,
                rigid: jw * wheel.rigid.receptance(w),
                flexible: jw * wheel.receptance(w),
            }
        })
        .collect()
}
