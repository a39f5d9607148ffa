//! The flexible wheel (docs/model.md §4): axisymmetric finite elements of the wheel's
//! cross-section with circumferential harmonics, modal synthesis of the point receptance at
//! the contact, and its exact discrete form for the time loop. The rigid wheel is
//! [`crate::wheel::RigidWheel`]; the flexible one adds the wheel's modes to the same
//! mass and suspension.
//!
//! Pipeline, one file per stage:
//! - [`geometry`], [`outline`]: the section, generic ([`WheelGeometry`], 350 kg with its
//!   axle share) or an outline from a CSV file ([`Outline`]);
//! - [`mesh`] (and `outline_mesh`): 8-node quadrilaterals; the bore nodes are marked, the
//!   contact (r₀ = 0.46 m, z = 0) is a node;
//! - [`element`]: the Fourier-expanded axisymmetric element for harmonic n ([`STEEL`]);
//! - [`axisym`]: per-harmonic generalised eigenproblems (Sturm count, shift-invert Lanczos,
//!   dense fallback; faer), harmonics n = 0…N−1 with N the first harmonic ≥ 2 with no mode
//!   below the limit; the bore held, or translating with the axle share in harmonic 1
//!   ([`axisym::Bore`]);
//! - [`modal`]: the modal model at the contact ([`WheelModes`], cached): the wheel on its
//!   translating hub in harmonic 1, the bore held in the others, each mode's family and
//!   nodal circles from [`classify`] ([`ModeFamily`]);
//! - [`receptance`]: rigid body + modes ([`FlexibleWheel`]) and its FOH discretisation
//!   ([`FlexibleDiscrete`]);
//! - [`tables`]: the tables of `railimpact wheel modes` ([`modal_summary`],
//!   [`mobility_table`]).
//!
//! Typical use: `let (modes, _) = wheel::load_or_build(&cache, &section, &settings, file)?;`
//! then `FlexibleWheel::new(rigid, &modes, DAMPING_RATIO)?.discretise(dt)?` for the time
//! loop, [`modal_summary`] and [`mobility_table`] for `railimpact wheel modes`.

pub mod axisym;
pub mod classify;
pub mod element;
mod lanczos;
pub mod mesh;
pub mod modal;
pub mod outline;
mod outline_mesh;
pub mod receptance;
pub mod rigid;
pub mod section;
pub mod tables;

pub use classify::ModeFamily;
pub use element::{Material, STEEL};
pub use mesh::Mesh;
pub use modal::{modal_analysis, ModalSettings, WheelMode, WheelModes, WHEEL_FORMAT_VERSION};
pub use receptance::{FlexibleDiscrete, FlexibleWheel, ModalTerm};
pub use rigid::{RigidWheel, WheelDiscrete, WheelState};
pub use section::{Outline, WheelSection};
pub use tables::{mobility_table, modal_summary, MobilityRow, ModeRow};

use crate::cache::{Cache, CacheKey, Outcome};
use crate::Result;
use std::sync::Arc;

/// Modal damping ratio of the wheel's modes (docs/model.md §4).
pub const DAMPING_RATIO: f64 = 0.001;

/// Cache kind of the wheel's modal models.
pub const CACHE_KIND: &str = "wheel";

/// The inputs that determine a [`WheelModes`], as the cache key's readable JSON: the
/// section (the generic parameters, or the outline's vertices' hash), the modal settings
/// and the material.
pub fn cache_inputs(section: &WheelSection, settings: &ModalSettings) -> serde_json::Value {
    let s = match section {
        WheelSection::Generic(g) => serde_json::json!({ "generic": g }),
        WheelSection::Outline(o) => {
            let mut h = blake3::Hasher::new();
            for p in o.points.iter().flatten() {
                h.update(&p.to_le_bytes());
            }
            serde_json::json!({ "outline_vertices_blake3": h.finalize().to_hex().to_string(), "vertices": o.points.len() })
        }
    };
    serde_json::json!({ "section": s, "modal": settings, "material": STEEL })
}

/// The cache key of a section's modal model.
pub fn cache_key(section: &WheelSection, settings: &ModalSettings) -> CacheKey {
    CacheKey::new(
        CACHE_KIND,
        WHEEL_FORMAT_VERSION,
        cache_inputs(section, settings),
    )
}

/// The modal model of a section, from the cache or computed (and then stored).
pub fn load_or_build(
    cache: &Cache,
    section: &WheelSection,
    settings: &ModalSettings,
    file: &str,
) -> Result<(Arc<WheelModes>, Outcome)> {
    let key = cache_key(section, settings);
    let (bytes, outcome) = cache.get_or_build(&key, || {
        Ok(modal_analysis(section, settings, &STEEL, file)?.to_bytes())
    })?;
    Ok((Arc::new(WheelModes::from_bytes(&bytes)?), outcome))
}

/// The cross-section and modal settings of a study's `[vehicle]` table: the outline file
/// (`vehicle.wheel_outline`, relative to `study_dir`) when given, else the generic
/// section `vehicle.wheel_geometry`; `wheel_modes_max_hz`, `wheel_mesh_size_m`, and
/// `unsprung_mass_kg` (the hub carries what the section does not weigh of it).
pub fn section_from_study(
    v: &crate::study::VehicleConfig,
    study_dir: &std::path::Path,
    origin: &str,
) -> Result<(WheelSection, ModalSettings)> {
    let section = match &v.wheel_outline {
        Some(f) => WheelSection::Outline(Outline::from_csv(
            &crate::study::resolve_path(study_dir, f),
            origin,
        )?),
        None => WheelSection::Generic(v.wheel_geometry.clone()),
    };
    let settings = ModalSettings {
        max_hz: v.wheel_modes_max_hz,
        mesh_size_m: v.wheel_mesh_size_m,
        unsprung_mass_kg: v.unsprung_mass_kg,
        ..ModalSettings::default()
    };
    Ok((section, settings))
}

/// The flexible wheel of a study: its modal model from the cache (or computed and stored)
/// on the study's rigid body, with `vehicle.wheel_damping_ratio`.
pub fn flexible_from_study(
    cache: &Cache,
    v: &crate::study::VehicleConfig,
    study_dir: &std::path::Path,
    origin: &str,
) -> Result<(FlexibleWheel, Arc<WheelModes>, Outcome)> {
    let (section, settings) = section_from_study(v, study_dir, origin)?;
    let (modes, outcome) = load_or_build(cache, &section, &settings, origin)?;
    let wheel = FlexibleWheel::new(RigidWheel::from_config(v), &modes, v.wheel_damping_ratio)?;
    Ok((wheel, modes, outcome))
}
