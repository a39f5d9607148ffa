//! The crossing a job's wheel runs over, from its study: the 1-D pair or table
//! (`crossing.kind = "profile-1d"`), or the real 3-D surfaces (`"generic"`, `"measured"`,
//! `crate::geometry::crossing`) turned into the rails' rigid-touch heights at 1 mm
//! (`crate::geometry::touch::crossing_1d`), which the time loop reads like a 1-D
//! table while the contact law (Hertz per rail or a NORM table per rail) supplies the
//! elastic approach (`super::contact_law`).
//!
//! Study fields → geometry: `crossing.angle_1_in`, `rail_profile`, `nose_tip_x_m`,
//! `flangeway_mm`, `wing_end_x_m`, `nose_top_radius_mm` and the V's `transition_x_m`,
//! `nose_full_height_x_m`, `wing_slope_share`, `vertical_curve_m` →
//! [`GenericCrossingParams`] (designed by `GenericCrossing::designed` for
//! `crossing.dip_angle_mrad`: the vertical offsets of wing and nose that make the wheel's
//! rigid trajectory the V); `crossing.file`, `tcp_position_m`, `mirror_y`, `y_offset_mm`, `z_offset_mm` →
//! [`MeasuredCrossingParams`]; `vehicle.wheel_profile`, `wheel_radius_mm`,
//! `lateral_shift_mm` → the wheel.

use std::path::Path;
use std::sync::Arc;

use crate::cache::codec::{Reader, Writer};
use crate::contact::HertzContact;
use crate::geometry::crossing::generic::{Offsets, VDesign};
use crate::geometry::crossing::Crossing1d;
use crate::geometry::crossing::{
    CrossingSurface, GenericCrossing, GenericCrossingParams, MeasuredCrossing,
    MeasuredCrossingParams,
};
use crate::geometry::touch::crossing_1d;
use crate::geometry::wear::hollow_worn;
use crate::geometry::{profile_by_name_or_file, Profile, ProfileKind};
use crate::study::{resolve_path, CrossingKind, StudyFile};
use crate::trajectory::{design_generic, dip_of, DipEstimate};
use crate::{Error, Result};

/// A job's crossing: what the time loop reads, and the surfaces behind it.
#[derive(Clone)]
pub struct JobCrossing {
    /// Rigid-touch heights of wing rail and nose (the 1-D pair itself for profile-1d).
    pub heights: Crossing1d,
    /// The 3-D surfaces (`None` for profile-1d).
    pub surface: Option<Arc<dyn CrossingSurface>>,
    /// The wheel profile meeting them.
    pub wheel_profile: Option<Profile>,
    /// R0 (m) and the lateral shift (m).
    pub wheel_radius_m: f64,
    pub lateral_shift_m: f64,
    /// The quasi-static trajectory's dip estimate (3-D kinds).
    pub dip: Option<DipEstimate>,
    /// The generic crossing's designed V and vertical offsets.
    pub design: Option<(VDesign, Offsets)>,
}

/// Cache kind of a job's wheel on a 3-D crossing: the design (V and offsets), the rigid
/// heights and the dip estimate.
pub const CACHE_KIND: &str = "crossing";
/// Byte layout version of a cached [`JobCrossing`] (3: keyed by the design wheel too).
pub const CROSSING_FORMAT_VERSION: u32 = 3;
/// Cache kind of the generic crossing's design for its design wheel.
pub const DESIGN_CACHE_KIND: &str = "crossing-design";
/// Byte layout version of a cached design.
pub const DESIGN_FORMAT_VERSION: u32 = 1;

/// Field names the geometry uses for parameters the study file gives in other units.
const RENAMED: [(&str, &str); 3] = [
    ("crossing.nose_tip_x_mm", "crossing.nose_tip_x_m"),
    ("crossing.wing_end_x_mm", "crossing.wing_end_x_m"),
    ("crossing.tcp_position_mm", "crossing.tcp_position_m"),
];

/// Puts the study file's name (and its field names) on an input error raised without it.
fn in_study(e: Error, origin: &str, field: &str) -> Error {
    match e {
        Error::Input {
            file,
            field: f,
            reason,
        } => Error::Input {
            file: origin.to_string(),
            field: match RENAMED.iter().find(|(g, _)| *g == f) {
                Some((_, s)) => s.to_string(),
                None if f.is_empty() => field.to_string(),
                None => f,
            },
            reason: if file.is_empty() || file == origin {
                reason
            } else {
                format!("{file}: {reason}")
            },
        },
        e => e,
    }
}

/// The wheel profile of `[vehicle]`, hollow-worn as `wheel_hollow_depth_mm` and
/// `wheel_hollow_width_mm` say ([`crate::geometry::wear`]).
pub fn wheel_profile(study: &StudyFile, dir: &Path, origin: &str) -> Result<Profile> {
    let v = &study.vehicle;
    let p = profile_by_name_or_file(&v.wheel_profile, dir)
        .map_err(|e| in_study(e, origin, "vehicle.wheel_profile"))?
        .with_kind(ProfileKind::Wheel);
    hollow_worn(
        &p,
        v.wheel_hollow_depth_mm * 1e-3,
        v.wheel_hollow_width_mm * 1e-3,
        v.wheel_hollow_centre_mm * 1e-3,
    )
    .map_err(|e| in_study(e, origin, "vehicle.wheel_hollow_depth_mm"))
}

/// The generic crossing's parameters from `[crossing]` (before tuning).
pub fn generic_params(
    study: &StudyFile,
    dir: &Path,
    origin: &str,
) -> Result<GenericCrossingParams> {
    let c = &study.crossing;
    let rail = profile_by_name_or_file(&c.rail_profile, dir)
        .map_err(|e| in_study(e, origin, "crossing.rail_profile"))?
        .with_kind(ProfileKind::Rail);
    Ok(GenericCrossingParams {
        angle_1_in: c.angle_1_in,
        rail_profile: rail,
        flangeway_m: c.flangeway_mm * 1e-3,
        nose_tip_x_m: c.nose_tip_x_m,
        wing_end_x_m: c.wing_end_x_m,
        nose_top_radius_m: c.nose_top_radius_mm * 1e-3,
        transition_x_m: c.transition_x_m,
        nose_full_height_x_m: c.nose_full_height_x_m,
        wing_slope_share: c.wing_slope_share,
        vertical_curve_m: c.vertical_curve_m,
        ..GenericCrossingParams::default()
    })
}

/// The measured crossing's parameters from `[crossing]`.
pub fn measured_params(
    study: &StudyFile,
    dir: &Path,
    origin: &str,
) -> Result<MeasuredCrossingParams> {
    let c = &study.crossing;
    let Some(file) = &c.file else {
        return Err(Error::input(
            origin,
            "crossing.file",
            "a measured crossing needs crossing.file = \"<slices file>.slcs\"",
        ));
    };
    Ok(MeasuredCrossingParams {
        file: resolve_path(dir, file),
        tcp_position_m: c.tcp_position_m,
        mirror_y: c.mirror_y,
        y_offset_m: c.y_offset_mm * 1e-3,
        z_offset_m: c.z_offset_mm * 1e-3,
        ..MeasuredCrossingParams::default()
    })
}

/// The study's 3-D surface before tuning: the generic crossing with its default
/// inclinations, or the measured one.
enum Base {
    Generic(GenericCrossing),
    Measured(Arc<MeasuredCrossing>),
}

impl Base {
    fn of(study: &StudyFile, dir: &Path, origin: &str) -> Result<Self> {
        Ok(match study.crossing.kind {
            CrossingKind::Measured => Base::Measured(Arc::new(
                MeasuredCrossing::new(measured_params(study, dir, origin)?)
                    .map_err(|e| in_study(e, origin, "crossing.file"))?,
            )),
            _ => Base::Generic(
                GenericCrossing::new(generic_params(study, dir, origin)?)
                    .map_err(|e| in_study(e, origin, "crossing"))?,
            ),
        })
    }

    fn cache_inputs(&self) -> serde_json::Value {
        match self {
            Base::Generic(g) => g.cache_inputs(),
            Base::Measured(m) => m.cache_inputs(),
        }
    }
}

/// The wheel the generic crossing is designed for (`crossing.design_wheel_profile`, new)
/// and its lateral shift (m).
pub fn design_wheel(study: &StudyFile, dir: &Path, origin: &str) -> Result<(Profile, f64)> {
    let c = &study.crossing;
    let p = profile_by_name_or_file(&c.design_wheel_profile, dir)
        .map_err(|e| in_study(e, origin, "crossing.design_wheel_profile"))?;
    Ok((
        p.with_kind(ProfileKind::Wheel),
        c.design_lateral_shift_mm * 1e-3,
    ))
}

/// A 3-D crossing ready for the job's wheel: the generic one designed (with the design
/// wheel's dip estimate and the design wheel, profile and shift), or the measured one.
enum Surface {
    Designed(Box<(GenericCrossing, DipEstimate, (Profile, f64))>),
    Measured(Arc<MeasuredCrossing>),
}

/// The cache key of the generic crossing's design: its surface before the design, the dip
/// angle, the design wheel (profile, R0, shift) and the Hertz law of the dip estimate.
fn design_key(study: &StudyFile, base: &Base, design: &(Profile, f64)) -> crate::cache::CacheKey {
    let (c, v) = (&study.crossing, &study.vehicle);
    let inputs = serde_json::json!({
        "surface": base.cache_inputs(),
        "target_dip_mrad": c.dip_angle_mrad,
        "design_wheel": crate::contact::profile_fingerprint(&design.0),
        "wheel_radius_mm": v.wheel_radius_mm,
        "design_lateral_shift_mm": design.1 * 1e3,
        "static_load_kn": v.static_load_kn,
        "hertz_stiffness_kn_per_mm": study.contact.hertz_stiffness_kn_per_mm,
    });
    crate::cache::CacheKey::new(DESIGN_CACHE_KIND, DESIGN_FORMAT_VERSION, inputs)
}

/// The cache key of a 3-D crossing as a job's wheel meets it: the surface before the
/// design, for the generic crossing the dip angle and design wheel it is designed for,
/// the job's wheel (its worn profile, R0, shift) and the Hertz law of the trajectory.
fn key_of(
    study: &StudyFile,
    base: &Base,
    design: Option<&(Profile, f64)>,
    wheel: &Profile,
) -> crate::cache::CacheKey {
    let (c, v) = (&study.crossing, &study.vehicle);
    let inputs = serde_json::json!({
        "surface": base.cache_inputs(),
        "target_dip_mrad": (c.kind == CrossingKind::Generic).then_some(c.dip_angle_mrad),
        "design_wheel": design.map(|d| crate::contact::profile_fingerprint(&d.0)),
        "design_lateral_shift_mm": design.map(|d| d.1 * 1e3),
        "wheel": crate::contact::profile_fingerprint(wheel),
        "wheel_radius_mm": v.wheel_radius_mm,
        "lateral_shift_mm": v.lateral_shift_mm,
        "static_load_kn": v.static_load_kn,
        "hertz_stiffness_kn_per_mm": study.contact.hertz_stiffness_kn_per_mm,
        "dx_m": 1e-3,
    });
    crate::cache::CacheKey::new(CACHE_KIND, CROSSING_FORMAT_VERSION, inputs)
}

/// The design wheel of a generic study (None for the measured crossing).
fn design_of(study: &StudyFile, dir: &Path, origin: &str) -> Result<Option<(Profile, f64)>> {
    match study.crossing.kind {
        CrossingKind::Generic => design_wheel(study, dir, origin).map(Some),
        _ => Ok(None),
    }
}

/// The cache key of the 3-D crossing of `study` (generic or measured; an input error for
/// `profile-1d`, which is not cached), without building it.
pub fn cache_key(study: &StudyFile, dir: &Path, origin: &str) -> Result<crate::cache::CacheKey> {
    if study.crossing.kind == CrossingKind::Profile1d {
        return Err(Error::input(
            origin,
            "crossing.kind",
            "a profile-1d crossing is not cached",
        ));
    }
    let base = Base::of(study, dir, origin)?;
    let wheel = wheel_profile(study, dir, origin)?;
    let design = design_of(study, dir, origin)?;
    Ok(key_of(study, &base, design.as_ref(), &wheel))
}

/// The generic crossing designed for the dip angle with the design wheel, and the design
/// wheel's dip estimate.
fn designed(
    study: &StudyFile,
    g: &GenericCrossing,
    design: &(Profile, f64),
    origin: &str,
) -> Result<(GenericCrossing, DipEstimate)> {
    let hertz = HertzContact::from_config(&study.vehicle, &study.contact, origin)?;
    design_generic(
        g.params().clone(),
        &design.0,
        study.vehicle.wheel_radius_mm * 1e-3,
        design.1,
        study.crossing.dip_angle_mrad * 1e-3,
        &hertz,
    )
    .map_err(|e| in_study(e, origin, "crossing"))
}

/// Bytes of a generic crossing's design: version, the V (α, x_t, x_e, s, L), the design
/// wheel's dip estimate (dip, x_t, L2), then the offsets ([`Offsets::to_bytes`]).
fn design_to_bytes(v: &VDesign, o: &Offsets, dip: &DipEstimate) -> Vec<u8> {
    let mut w = Writer::default();
    w.f64(DESIGN_FORMAT_VERSION as f64);
    w.f64s(&[
        v.dip_angle_rad,
        v.transition_x_m,
        v.full_height_x_m,
        v.wing_share,
        v.vertical_curve_m,
        dip.estimated_dip_angle_mrad,
        dip.transition_x_m,
        dip.two_contact_length_m,
    ]);
    w.raw(&o.to_bytes());
    w.into_bytes()
}

fn design_from_bytes(b: &[u8]) -> Result<(VDesign, Offsets, DipEstimate)> {
    let mut r = Reader::new(b, "cached crossing design");
    if b.len() % 8 != 0 {
        return Err(r.error("payload length"));
    }
    let head = r.f64s(9)?;
    if head[0] != DESIGN_FORMAT_VERSION as f64 {
        return Err(r.error("format version"));
    }
    let v = VDesign {
        dip_angle_rad: head[1],
        transition_x_m: head[2],
        full_height_x_m: head[3],
        wing_share: head[4],
        vertical_curve_m: head[5],
    };
    let dip = DipEstimate {
        estimated_dip_angle_mrad: head[6],
        transition_x_m: head[7],
        two_contact_length_m: head[8],
    };
    let rest = r.f64s(r.remaining() / 8)?;
    let (o, used) = Offsets::from_values(&rest).ok_or_else(|| r.error("offsets"))?;
    if used != rest.len() {
        return Err(r.error("payload length"));
    }
    r.finish()?;
    Ok((v, o, dip))
}

impl JobCrossing {
    /// The crossing of a resolved job (`dir` = the study's folder, `origin` its file).
    pub fn from_study(study: &StudyFile, dir: &Path, origin: &str) -> Result<Self> {
        if study.crossing.kind == CrossingKind::Profile1d {
            let v = &study.vehicle;
            return Ok(Self {
                heights: Crossing1d::from_config(&study.crossing, dir, origin)?,
                surface: None,
                wheel_profile: None,
                wheel_radius_m: v.wheel_radius_mm * 1e-3,
                lateral_shift_m: v.lateral_shift_mm * 1e-3,
                dip: None,
                design: None,
            });
        }
        let surface = match Base::of(study, dir, origin)? {
            Base::Generic(g) => {
                let design = design_wheel(study, dir, origin)?;
                let (g, dip) = designed(study, &g, &design, origin)?;
                Surface::Designed(Box::new((g, dip, design)))
            }
            Base::Measured(m) => Surface::Measured(m),
        };
        Self::meet(study, surface, wheel_profile(study, dir, origin)?, origin)
    }

    /// The job's wheel on a 3-D crossing (the generic one designed): the 1 mm rigid
    /// heights and the dip estimate of that wheel's trajectory (the design's own when the
    /// job's wheel is the design wheel; None when the trajectory has no usable
    /// wing-to-nose transition, e.g. a wheel far off the design's running line).
    fn meet(study: &StudyFile, surface: Surface, wheel: Profile, origin: &str) -> Result<Self> {
        let v = &study.vehicle;
        let (r0, shift) = (v.wheel_radius_mm * 1e-3, v.lateral_shift_mm * 1e-3);
        let hertz = HertzContact::from_config(&study.vehicle, &study.contact, origin)?;
        let (surface, dip, design): (Arc<dyn CrossingSurface>, _, _) = match surface {
            Surface::Designed(d) => {
                let (g, dip, (dw, dshift)) = *d;
                let design = g.design().map(|d| (*d, g.offsets().clone()));
                let dip = if dw == wheel && dshift == shift {
                    Some(dip)
                } else {
                    dip_of(&g, &wheel, r0, shift, &hertz).ok()
                };
                (Arc::new(g), dip, design)
            }
            Surface::Measured(m) => {
                let dip = dip_of(m.as_ref(), &wheel, r0, shift, &hertz).ok();
                (m, dip, None)
            }
        };
        let heights = crossing_1d(surface.as_ref(), &wheel, r0, shift, 1e-3)
            .map_err(|e| in_study(e, origin, "crossing"))?;
        Ok(Self {
            heights,
            surface: Some(surface),
            wheel_profile: Some(wheel),
            wheel_radius_m: r0,
            lateral_shift_m: shift,
            dip,
            design,
        })
    }

    /// [`Self::from_study`] through the cache: the generic crossing's design (its V,
    /// offsets and the design wheel's dip estimate, kind [`DESIGN_CACHE_KIND`]) keyed by
    /// the offset-free surface, the dip angle, the design wheel and the Hertz law, shared
    /// by every job wheel that runs over it; and the job's wheel on it (kind
    /// [`CACHE_KIND`]: the 1 mm rigid heights, 2–4 s, and the dip estimate) keyed by those
    /// and the job's wheel profile (worn or not), R0 and lateral shift. The surface itself
    /// is rebuilt (milliseconds). Profile-1d crossings are not cached (microseconds).
    pub fn load_or_build(
        cache: &crate::cache::Cache,
        study: &StudyFile,
        dir: &Path,
        origin: &str,
    ) -> Result<(Self, Option<crate::cache::Outcome>)> {
        let c = &study.crossing;
        let v = &study.vehicle;
        if c.kind == CrossingKind::Profile1d {
            return Ok((Self::from_study(study, dir, origin)?, None));
        }
        let base = Base::of(study, dir, origin)?;
        let wheel = wheel_profile(study, dir, origin)?;
        let design = design_of(study, dir, origin)?;
        let key = key_of(study, &base, design.as_ref(), &wheel);
        let (bytes, outcome) = cache.get_or_build(&key, || {
            let surface = match (&base, &design) {
                (Base::Generic(g), Some(dw)) => {
                    let (bytes, _) = cache.get_or_build(&design_key(study, &base, dw), || {
                        let (d, dip) = designed(study, g, dw, origin)?;
                        let vd = d.design().expect("a designed crossing has its V");
                        Ok(design_to_bytes(vd, d.offsets(), &dip))
                    })?;
                    let (vd, o, dip) = design_from_bytes(&bytes)?;
                    Surface::Designed(Box::new((g.with_offsets(vd, o), dip, dw.clone())))
                }
                (Base::Measured(m), _) => Surface::Measured(m.clone()),
                (Base::Generic(_), None) => unreachable!("a generic study has a design wheel"),
            };
            Ok(Self::meet(study, surface, wheel.clone(), origin)?.to_bytes())
        })?;
        let (heights, dip, design) = Self::decode(&bytes)?;
        let surface: Arc<dyn CrossingSurface> = match (base, &design) {
            (Base::Generic(g), Some((v, o))) => Arc::new(g.with_offsets(*v, o.clone())),
            (Base::Generic(_), None) => {
                return Err(Error::Cache(
                    "a cached generic crossing without its design".into(),
                ))
            }
            (Base::Measured(m), _) => m,
        };
        let crossing = Self {
            heights,
            surface: Some(surface),
            wheel_profile: Some(wheel),
            wheel_radius_m: v.wheel_radius_mm * 1e-3,
            lateral_shift_m: v.lateral_shift_mm * 1e-3,
            dip,
            design,
        };
        Ok((crossing, Some(outcome)))
    }

    /// Bytes (little-endian f64): version, design flag + the V (α, x_t, x_e, s, L), dip
    /// flag + (dip, x_t, L2), n, then x, wing, nose heights (NaN = absent), then the
    /// offsets ([`Offsets::to_bytes`]) when designed.
    fn to_bytes(&self) -> Vec<u8> {
        let mut w = Writer::default();
        w.f64(CROSSING_FORMAT_VERSION as f64);
        match &self.design {
            Some((d, _)) => w.f64s(&[
                1.0,
                d.dip_angle_rad,
                d.transition_x_m,
                d.full_height_x_m,
                d.wing_share,
                d.vertical_curve_m,
            ]),
            None => w.f64s(&[0.0, f64::NAN, f64::NAN, f64::NAN, f64::NAN, f64::NAN]),
        }
        match &self.dip {
            Some(d) => w.f64s(&[
                1.0,
                d.estimated_dip_angle_mrad,
                d.transition_x_m,
                d.two_contact_length_m,
            ]),
            None => w.f64s(&[0.0, f64::NAN, f64::NAN, f64::NAN]),
        }
        let h = &self.heights;
        w.f64(h.x.len() as f64);
        w.f64s(&h.x);
        for r in &h.z {
            for z in r {
                w.f64(z.unwrap_or(f64::NAN));
            }
        }
        if let Some((_, o)) = &self.design {
            w.raw(&o.to_bytes());
        }
        w.into_bytes()
    }

    #[allow(clippy::type_complexity)]
    fn decode(b: &[u8]) -> Result<(Crossing1d, Option<DipEstimate>, Option<(VDesign, Offsets)>)> {
        let mut r = Reader::new(b, "cached crossing");
        if b.len() % 8 != 0 {
            return Err(r.error("payload length"));
        }
        let head = r.f64s(12)?;
        if head[0] != CROSSING_FORMAT_VERSION as f64 {
            return Err(r.error("format version"));
        }
        let design = (head[1] == 1.0).then_some(VDesign {
            dip_angle_rad: head[2],
            transition_x_m: head[3],
            full_height_x_m: head[4],
            wing_share: head[5],
            vertical_curve_m: head[6],
        });
        let dip = (head[7] == 1.0).then_some(DipEstimate {
            estimated_dip_angle_mrad: head[8],
            transition_x_m: head[9],
            two_contact_length_m: head[10],
        });
        let n = head[11];
        if !(n >= 2.0 && n <= (r.remaining() / 24) as f64) {
            return Err(r.error("row count"));
        }
        let n = n as usize;
        let x = r.f64s(n)?;
        let mut col = || -> Result<Vec<Option<f64>>> {
            Ok(r.f64s(n)?
                .into_iter()
                .map(|z| (!z.is_nan()).then_some(z))
                .collect())
        };
        let heights = Crossing1d {
            x,
            z: [col()?, col()?],
        };
        let rest = r.f64s(r.remaining() / 8)?;
        let design = match design {
            Some(d) => {
                let (o, used) = Offsets::from_values(&rest).ok_or_else(|| r.error("offsets"))?;
                if used != rest.len() {
                    return Err(r.error("payload length"));
                }
                Some((d, o))
            }
            None if rest.is_empty() => None,
            None => return Err(r.error("payload length")),
        };
        r.finish()?;
        Ok((heights, dip, design))
    }

    /// Where the load passes from wing to nose: the trajectory's estimate for 3-D
    /// crossings, `crossing.transition_x_m` otherwise.
    pub fn transition_x(&self, study: &StudyFile) -> f64 {
        self.dip
            .as_ref()
            .map_or(study.crossing.transition_x_m, |d| d.transition_x_m)
    }
}

/// The NORM contact table's settings from `[contact]` and `[vehicle]`.
pub fn table_settings(study: &StudyFile) -> crate::contact::TableSettings {
    let (c, v) = (&study.contact, &study.vehicle);
    let d = crate::contact::TableSettings::default();
    crate::contact::TableSettings {
        youngs_modulus_pa: c.youngs_modulus_gpa * 1e9,
        poisson_ratio: c.poisson_ratio,
        static_load_n: v.static_load_kn * 1e3,
        spacing_m: c.table_spacing_mm * 1e-3,
        geometry: crate::contact::GeometrySettings {
            wheel_radius_m: v.wheel_radius_mm * 1e-3,
            lateral_shift_m: v.lateral_shift_mm * 1e-3,
            cell_x_m: c.grid_mm * 1e-3,
            cell_y_m: c.grid_mm * 1e-3,
            ..d.geometry
        },
        ..d
    }
}
