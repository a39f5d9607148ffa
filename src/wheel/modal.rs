//! The wheel's modal model at the contact: every mode below the limit frequency with its
//! radial point-receptance gain, and its byte layout for the cache.
//!
//! For mode k of harmonic n with M̃-normalised shape φ (cross-section matrices without the
//! θ-factor c_n, [`super::element`]) the radial point load F at θ = 0 does the work
//! F·Σ_n U_r⁽ⁿ⁾(contact), so harmonic n obeys c_n(K̃ − ω²M̃)U = F e and the radial
//! displacement at θ = 0 is Σ_n U_r⁽ⁿ⁾. Hence the gain (residue) of the mode,
//!
//! $$ g_k = \frac{\varphi_e^2}{c_n}, \qquad c_0 = 2\pi,\ c_{n\ge1} = \pi, $$
//!
//! φ_e the mode's U_r at the contact node, and α(ω) = Σ_k g_k/(ω_k² − ω² + 2jζω_kω).
//!
//! **The hub.** The wheel sits on its axle: in harmonic 1, the only one in which the contact
//! force has a resultant, the bore translates vertically with the axle share
//! m_h = m_w − m_FE lumped on it ([`Bore::Translating`]; m_w = `unsprung_mass_kg`, the rigid
//! wheel's mass), so the harmonic-1 modes are those of the wheel on a hub free to move with its
//! share of the unsprung mass. Their rigid mode (ω = 0, gain 1/(m_FE + m_h) = 1/m_w) is the
//! rigid wheel of [`super::receptance`] and is not stored; the elastic ones are. In the other
//! harmonics the bore is held (a rigid bore cannot move in them, [`super::axisym`]).
//! Holding the hub in harmonic 1 as well (an infinitely heavy axle) while the rigid wheel
//! weighs m_w would count the rim's mass twice: once in m_w and once as the modal mass of the
//! rim vibrating against the held hub (see `docs/wheel_flexibility.md`).
//!
//! Byte layout (little endian, version [`WHEEL_FORMAT_VERSION`]): `u32` version, `f64`
//! fe_mass_kg, axle_share_kg, max_hz, `u32` highest harmonic N, `u64` dofs, `u64` mode
//! count, then per mode `u32` n, `f64` ω, `f64` gain, `u8` kind (0 axial, 1 radial,
//! 2 circumferential), `u32` nodal circles.

use serde::{Deserialize, Serialize};

use super::axisym::{harmonics_below, theta_factor, Bore};
use super::classify::{classify, nodal_weights, ModeFamily};
use super::element::Material;
use super::mesh::Mesh;
use super::section::WheelSection;
use crate::cache::codec::{Reader, Writer};
use crate::{Error, Result};

/// Version of the byte layout of [`WheelModes`] and of its meaning: 2 since the
/// harmonic-1 modes are those of the wheel on its translating hub (1: hub held).
pub const WHEEL_FORMAT_VERSION: u32 = 2;

/// Bytes of one mode in the layout (n, ω, gain, kind, nodal circles).
const MODE_BYTES: usize = 4 + 8 + 8 + 1 + 4;

/// Settings of the modal analysis (they and the section determine the result).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModalSettings {
    /// Keep every mode up to this frequency (Hz); docs/model.md §4: 4000.
    pub max_hz: f64,
    /// Element size of the cross-section mesh (m).
    pub mesh_size_m: f64,
    /// Safety limit on the number of harmonics.
    pub max_harmonic: u32,
    /// The unsprung mass per wheel m_w (kg), the rigid wheel's mass: the hub carries
    /// m_w − m_FE (`vehicle.unsprung_mass_kg`; docs/model.md §4: 350).
    pub unsprung_mass_kg: f64,
}

impl Default for ModalSettings {
    fn default() -> Self {
        Self {
            max_hz: 4000.0,
            mesh_size_m: 0.01,
            max_harmonic: 60,
            unsprung_mass_kg: 350.0,
        }
    }
}

/// One elastic mode of the wheel on its hub (harmonic 1: hub translating with the axle
/// share; other harmonics: bore held).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelMode {
    /// Harmonic (number of nodal diameters).
    pub n: u32,
    /// Natural circular frequency ω_k (rad/s).
    pub omega: f64,
    /// Radial point-receptance gain at the contact g_k = φ_e²/c_n (m/N·(rad/s)²).
    pub gain: f64,
    pub kind: ModeFamily,
    pub nodal_circles: u32,
}

/// The modal model of a wheel section.
#[derive(Debug, Clone, PartialEq)]
pub struct WheelModes {
    /// Modes below `max_hz`, by harmonic then frequency.
    pub modes: Vec<WheelMode>,
    /// Mass of the finite-element wheel, 2πρ ∫ r dA (kg).
    pub fe_mass_kg: f64,
    /// The axle share moving with the hub, m_w − m_FE (kg); the default wheel's is its
    /// wheel seat ([`super::geometry`]).
    pub axle_share_kg: f64,
    pub max_hz: f64,
    /// The first harmonic (≥ 2) with no mode below `max_hz`: harmonics 0…N−1 are included.
    pub highest_harmonic: u32,
    /// Degrees of freedom per harmonic n ≥ 1.
    pub dofs: usize,
}

/// Modal analysis of a section: mesh, modes of every harmonic below the limit, gains and
/// labels. `file` names the study file in input errors.
pub fn modal_analysis(
    section: &WheelSection,
    settings: &ModalSettings,
    mat: &Material,
    file: &str,
) -> Result<WheelModes> {
    if !(settings.max_hz.is_finite() && settings.max_hz > 0.0) {
        return Err(Error::input(
            file,
            "vehicle.wheel_modes_max_hz",
            format!("must be positive, found {}", settings.max_hz),
        ));
    }
    if !(settings.mesh_size_m.is_finite() && settings.mesh_size_m > 0.0) {
        return Err(Error::input(
            file,
            "vehicle.wheel_mesh_size_m",
            format!("must be positive, found {}", settings.mesh_size_m),
        ));
    }
    let mesh = Mesh::of_section(section, settings.mesh_size_m, file)?;
    let contact = mesh
        .contact
        .ok_or_else(|| Error::Numerical("wheel mesh has no contact node".into()))?;
    let fe_mass_kg = 2.0 * std::f64::consts::PI * mat.density * mesh.first_moment();
    let axle_share_kg = settings.unsprung_mass_kg - fe_mass_kg;
    if !(axle_share_kg.is_finite() && axle_share_kg >= 0.0) {
        return Err(Error::input(
            file,
            "vehicle.unsprung_mass_kg",
            format!(
                "the flexible wheel's section alone weighs {fe_mass_kg:.1} kg: the unsprung mass \
                 per wheel must be at least that, found {} kg",
                settings.unsprung_mass_kg
            ),
        ));
    }
    let w_max = 2.0 * std::f64::consts::PI * settings.max_hz;
    let bore = Bore::Translating {
        mass_kg: axle_share_kg,
    };
    let harmonics = harmonics_below(&mesh, mat, w_max, settings.max_harmonic, bore)?;
    let weights = nodal_weights(&mesh);
    let mut modes = Vec::new();
    for h in &harmonics {
        let rigid = rigid_modes(h, w_max);
        if h.n == 1 {
            check_rigid_mode(h, &rigid, contact, settings.unsprung_mass_kg)?;
        }
        for (k, (omega, shape)) in h.omega.iter().zip(&h.shapes).enumerate() {
            if rigid.contains(&k) {
                continue;
            }
            let (kind, nodal_circles) = classify(&mesh, &weights, shape);
            let phi = shape[contact][0];
            modes.push(WheelMode {
                n: h.n,
                omega: *omega,
                gain: phi * phi / theta_factor(h.n),
                kind,
                nodal_circles,
            });
        }
    }
    Ok(WheelModes {
        modes,
        fe_mass_kg,
        axle_share_kg,
        max_hz: settings.max_hz,
        highest_harmonic: harmonics.len() as u32,
        dofs: harmonics.get(1).map_or(0, |h| h.dofs),
    })
}

/// The rigid modes of a harmonic: ω below 10⁻³ of the limit (ω² below 10⁻⁶ ω²_max, i.e.
/// zero to the solver's rounding).
fn rigid_modes(h: &super::axisym::HarmonicModes, w_max: f64) -> Vec<usize> {
    (0..h.omega.len())
        .filter(|&k| h.omega[k] < 1e-3 * w_max)
        .collect()
}

/// Harmonic 1 on the translating hub has exactly one rigid mode, the whole wheel translating
/// with its hub, whose contact gain is 1/m_w (M̃-norm m_w/π, c_1 = π).
fn check_rigid_mode(
    h: &super::axisym::HarmonicModes,
    rigid: &[usize],
    contact: usize,
    total_mass: f64,
) -> Result<()> {
    let gain = |k: usize| h.shapes[k][contact][0].powi(2) / theta_factor(1);
    match rigid {
        [k] if (gain(*k) * total_mass - 1.0).abs() < 1e-6 => Ok(()),
        _ => Err(Error::Numerical(format!(
            "wheel modes, harmonic 1: expected one rigid translation with contact gain 1/{total_mass} kg, found {:?}",
            rigid.iter().map(|&k| (h.omega[k], gain(k))).collect::<Vec<_>>()
        ))),
    }
}

impl WheelModes {
    /// Serialises the model.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut w = Writer::with_capacity(48 + MODE_BYTES * self.modes.len());
        w.u32(WHEEL_FORMAT_VERSION);
        w.f64s(&[self.fe_mass_kg, self.axle_share_kg, self.max_hz]);
        w.u32(self.highest_harmonic);
        w.usize(self.dofs);
        w.usize(self.modes.len());
        for m in &self.modes {
            w.u32(m.n);
            w.f64(m.omega);
            w.f64(m.gain);
            w.u8(match m.kind {
                ModeFamily::Axial => 0,
                ModeFamily::Radial => 1,
                ModeFamily::Circumferential => 2,
            });
            w.u32(m.nodal_circles);
        }
        w.into_bytes()
    }

    /// Deserialises a model written by [`WheelModes::to_bytes`]; every length is checked.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self> {
        let mut r = Reader::new(bytes, "wheel modes");
        r.version(WHEEL_FORMAT_VERSION)?;
        let (fe_mass_kg, axle_share_kg, max_hz) = (r.f64()?, r.f64()?, r.f64()?);
        let highest_harmonic = r.u32()?;
        let dofs = r.u64()? as usize;
        let count = r.count(MODE_BYTES)?;
        let mut modes = Vec::with_capacity(count);
        for _ in 0..count {
            let n = r.u32()?;
            let (omega, gain) = (r.f64()?, r.f64()?);
            let kind = match r.u8()? {
                0 => ModeFamily::Axial,
                1 => ModeFamily::Radial,
                2 => ModeFamily::Circumferential,
                k => return Err(r.error(format_args!("mode kind {k}"))),
            };
            let nodal_circles = r.u32()?;
            modes.push(WheelMode {
                n,
                omega,
                gain,
                kind,
                nodal_circles,
            });
        }
        r.finish()?;
        Ok(Self {
            modes,
            fe_mass_kg,
            axle_share_kg,
            max_hz,
            highest_harmonic,
            dofs,
        })
    }
}
