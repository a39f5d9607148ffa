//! The generic parametric crossing (docs/model.md §6): a wing rail and a crossing nose built
//! from one rail profile, as cross-sections at stations every 10 mm
//! ([`super::SECTION_SPACING_M`]) interpolated between, with vertical offsets of wing and
//! nose designed so that the wheel's rigid trajectory is a V with one slope discontinuity,
//! the dip, and rounded outer corners ([`design`]; designed for a dip angle by `crate::trajectory::design_generic`).
//!
//! **Plan view** (frame of [`super`]: x from the TCP, y from the wheel's tread datum, +y
//! towards the field side). The two gauge lines of the crossing meet at the TCP at the
//! crossing angle 1 : N: the through route's at y = y_g ([`super::RUNNING_LINE_Y_M`]), the
//! diverging route's at y_d(x) = y_g + x/N. Gauge faces are located [`super::GAUGE_DEPTH_M`]
//! below the top of their head ([`super::gauge_point`]).
//!
//! - **Crossing nose**, from its tip x_tip on (absent before): the V between the gauge
//!   lines, of width w(x) = x/N at gauge height. Its section joins two heads of the rail
//!   profile P: the through leg A (P with its left gauge point on y_g) and the diverging
//!   leg B (P mirrored, its right gauge point on y_g + w), A up to their crossing point
//!   nearest the middle y_g + w/2 and B beyond it ([`nose`]). While the heads overlap
//!   (w < head width) this is their intersection, a narrow nose with both gauge corners
//!   whose top is lower than a full rail head and rises as the nose widens (the "nose
//!   lowered near the tip" arises from the head shape), its ridge sharp or rounded with
//!   radius r_n (`crossing.nose_top_radius_mm`); once they separate it is their union, the
//!   two legs of the V.
//! - **Wing rail**: P with its gauge face on the through line up to the throat (knuckle)
//!   x_k = −N·t_f, then diverging outwards at the crossing angle, its gauge face at
//!   y_d(x) + t_f (flangeway t_f from the nose's diverging face); it ends at x_we.
//!
//! How the dip arises (docs/model.md §6): past the throat the wing moves to the field side under
//! the wheel, the contact walks outwards on the tread where the rolling radius is smaller
//! (S1002 tread slopes 1:30 to 1:15), and the wheel drops by about z_w'(y)/N per metre
//! (≈ 5 mrad on S1002 at 1:12); the nose, under the flange side of the tread, rises by its
//! head shape until it carries the wheel. Left like that, the trajectory has corners where
//! the wing turns away (the throat), where the contact jumps across the tread, and where
//! the nose reaches full width: each one an excitation besides the dip. The vertical
//! offsets Δz_w(x), Δz_n(x) of the sections make the design wheel's rigid trajectory the V
//! of [`design::VDesign`] instead: level, a vertical curve, a straight descent on the wing
//! at s·α, the transition at x_t, a straight rise on the nose at (1 − s)·α, a vertical
//! curve back to full height. They start where the wheel starts to descend on the plain
//! wing (the throat), raise the wing rail where the coning would drop the wheel faster than
//! the V (a raised wing rail, as modern crossings have) and lower the nose where it would
//! carry too early.
//!
//! **Representation.** The sections are exact at the stations x_j = j·10 mm and linear in
//! x between neighbouring stations point by point (CONTACT's interpolation paths): the wing
//! keeps P's points (a translation), the nose's points correspond from station to station
//! ([`nose`]). The offsets are added after the blend, from their own 1 mm tables
//! ([`design::Offsets`]). A rail is present between two stations where it is present at
//! both: the nose starts at the first station at or after x_tip, the wing ends at the last
//! station at or before x_we. Outside the station range (before the V starts or the throat,
//! to where the diverging leg has left the wheel) the sections are constant.
//!
//! **Rail inclination.** Fixed crossings are commonly built with upright (vertical) rails
//! even in inclined track, the inclination being taken out in the switch panel (A); so the
//! default is upright, `rail_inclination_rad` = 0. A value such as atan(1/40) rotates P for
//! the wing and the through leg and mirrors it for the diverging leg.
//!
//! **Dimensions.** Flangeway t_f = 44 mm: the S&C benchmark UK crossing (CONTACT test bank,
//! `tests/data/uk_crossing`) has 43.7 mm between nose and wing 8 mm below the top, and UIC
//! crossings have 41–45 mm (A). Nose tip at x_tip = 0.15 m: the UK crossing's nose starts
//! at 0.116–0.119 m from its TCP at 1:9.25, a nose 12.6 mm wide between the gauge lines; the
//! same width at 1:12 is at 0.15 m.

pub mod design;
mod nose;

use std::sync::Arc;

use serde_json::json;

pub use design::{Offsets, VDesign};

use super::{
    gauge_point, CrossingSurface, RailSections, Side, GAUGE_DEPTH_M, NOSE, RUNNING_LINE_Y_M,
    SECTION_SPACING_M, WING,
};
use crate::geometry::builtin::rail_60e1;
use crate::geometry::profile::{Profile, ProfileKind};
use crate::{Error, Result};

/// Lateral position (m) beyond which the nose's diverging leg no longer meets the wheel:
/// the S1002 tread ends 60 mm to the field side of the datum; 30 mm more covers lateral
/// shifts. The nose's stations end when the leg's field-side edge has passed it.
pub const WHEEL_REACH_Y_M: f64 = 0.09;

/// Point spacing (m) of the nose heads' fixed grids ([`nose::arc_grid`]).
pub const NOSE_POINT_SPACING_M: f64 = 1e-4;

/// Segments of the rounded ridge's arc.
const RIDGE_ARC_SEGMENTS: usize = 64;

/// Parameters of the generic crossing (SI). `Default` is the reference case: 1:12, 60E1
/// upright, the V of the reference study (x_t = 0.25 m, x_e = 0.6 m, s = ½, L = 0.4 m),
/// zero lateral shift, a sharp nose ridge.
#[derive(Debug, Clone, PartialEq)]
pub struct GenericCrossingParams {
    /// N of the crossing angle 1 : N (tan of the angle = 1/N). Default 12.
    pub angle_1_in: f64,
    /// Rail profile of the wing rail and both legs of the nose, in the internal convention
    /// (upright, origin at the top; [`Profile`]). Default the built-in 60E1.
    pub rail_profile: Profile,
    /// Rail inclination (rad; positive raises the field side, [`Profile::rotated`]).
    /// Default 0 (upright, module docs).
    pub rail_inclination_rad: f64,
    /// Lateral position of the through route's running line in the wheel frame (m).
    /// Default [`RUNNING_LINE_Y_M`] = −32.5 mm.
    pub running_line_y_m: f64,
    /// Flangeway t_f between the nose's diverging gauge face and the wing rail's gauge face
    /// (m). Default 0.044 (module docs). The throat lies at x_k = −N·t_f.
    pub flangeway_m: f64,
    /// Position of the nose tip x_tip (m from the TCP, > 0). Default 0.15.
    pub nose_tip_x_m: f64,
    /// End of the wing rail x_we (m from the TCP). Default 1.0 (its gauge face then lies
    /// 95 mm to the field side of the datum, beyond the tread).
    pub wing_end_x_m: f64,
    /// Radius of the nose's rounded ridge r_n (m); 0 keeps the sharp intersection of the
    /// two heads. Default 0.
    pub nose_top_radius_m: f64,
    /// The V's transition x_t, where the nose takes the load over (m from the TCP).
    /// Default 0.25 (A): 0.1 m after the nose tip, the nose 21 mm wide, while the wing
    /// rail still lies under the tread's 1:15 cone.
    pub transition_x_m: f64,
    /// The V's far corner x_e, where the nose's rise meets full height (m). Default 0.6
    /// (nose 50 mm wide at 1:12).
    pub nose_full_height_x_m: f64,
    /// Share s of the dip angle taken by the descent on the wing rail. Default 0.5.
    pub wing_slope_share: f64,
    /// Length L of the vertical curves at the V's outer corners (m). Default 0.4.
    pub vertical_curve_m: f64,
}

impl Default for GenericCrossingParams {
    fn default() -> Self {
        Self {
            angle_1_in: 12.0,
            rail_profile: rail_60e1(),
            rail_inclination_rad: 0.0,
            running_line_y_m: RUNNING_LINE_Y_M,
            flangeway_m: 0.044,
            nose_tip_x_m: 0.15,
            wing_end_x_m: 1.0,
            nose_top_radius_m: 0.0,
            transition_x_m: 0.25,
            nose_full_height_x_m: 0.6,
            wing_slope_share: 0.5,
            vertical_curve_m: 0.4,
        }
    }
}

impl GenericCrossingParams {
    /// The V for dip angle `dip_angle_rad` with these parameters.
    pub fn v_design(&self, dip_angle_rad: f64) -> VDesign {
        VDesign {
            dip_angle_rad,
            transition_x_m: self.transition_x_m,
            full_height_x_m: self.nose_full_height_x_m,
            wing_share: self.wing_slope_share,
            vertical_curve_m: self.vertical_curve_m,
        }
    }
}

/// The offset-free station sections, shared between crossings designed for other dip
/// angles.
#[derive(Debug)]
struct Stations {
    /// Grid index of the first station: x_j = (j0 + j)·Δ.
    j0: i64,
    n: usize,
    /// The rail profile as placed for the wing at zero offsets (gauge point at y = 0).
    wing_base: Profile,
    /// Wing gauge-face y per station; `None` where the wing is absent.
    wing_y: Vec<Option<f64>>,
    /// Nose points per station (fixed count, corresponding), `None` before the tip.
    nose: Vec<Option<Vec<(f64, f64)>>>,
    /// The base geometry's cache inputs.
    key: serde_json::Value,
}

/// The generic crossing (module docs): the stations and the vertical offsets.
#[derive(Debug, Clone)]
pub struct GenericCrossing {
    params: GenericCrossingParams,
    stations: Arc<Stations>,
    offsets: Arc<Offsets>,
    /// The V the offsets were designed for (`None`: no offsets).
    design: Option<VDesign>,
}

fn bad(field: &str, reason: String) -> Error {
    Error::input("crossing", field, reason)
}

/// P mirrored about y = 0 (points reversed so y still increases along them).
fn mirrored(p: &Profile) -> Profile {
    let points = p.points.iter().rev().map(|&(y, z)| (-y, z)).collect();
    Profile {
        points,
        kind: ProfileKind::Rail,
        source: format!("{} mirrored", p.source),
    }
}

impl GenericCrossing {
    /// The crossing without vertical offsets; errors name the parameter
    /// (`crossing.<field>`).
    pub fn new(params: GenericCrossingParams) -> Result<Self> {
        let stations = Arc::new(Self::build_stations(&params)?);
        Ok(Self {
            params,
            stations,
            offsets: Arc::new(Offsets::zero()),
            design: None,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &GenericCrossingParams {
        &self.params
    }

    /// The vertical offsets (zero for an undesigned crossing).
    pub fn offsets(&self) -> &Offsets {
        &self.offsets
    }

    /// The V the offsets were designed for.
    pub fn design(&self) -> Option<&VDesign> {
        self.design.as_ref()
    }

    /// The same stations with other offsets (the designed V they belong to, for reports
    /// and cache keys).
    pub fn with_offsets(&self, design: VDesign, offsets: Offsets) -> Self {
        Self {
            params: self.params.clone(),
            stations: Arc::clone(&self.stations),
            offsets: Arc::new(offsets),
            design: Some(design),
        }
    }

    /// The same stations without offsets.
    pub fn offset_free(&self) -> Self {
        Self {
            params: self.params.clone(),
            stations: Arc::clone(&self.stations),
            offsets: Arc::new(Offsets::zero()),
            design: None,
        }
    }

    /// The throat (knuckle) x_k = −N·t_f (m).
    pub fn throat_x(&self) -> f64 {
        -self.params.angle_1_in * self.params.flangeway_m
    }

    /// Station positions (m), first and last.
    pub fn station_range(&self) -> (f64, f64) {
        let s = &self.stations;
        (
            s.j0 as f64 * SECTION_SPACING_M,
            (s.j0 + s.n as i64 - 1) as f64 * SECTION_SPACING_M,
        )
    }

    /// Position of the first station carrying the nose (m): x_tip rounded up to the grid.
    pub fn first_nose_station_x(&self) -> f64 {
        (self.params.nose_tip_x_m / SECTION_SPACING_M - 1e-9).ceil() * SECTION_SPACING_M
    }

    fn build_stations(p: &GenericCrossingParams) -> Result<Stations> {
        let n_ = p.angle_1_in;
        if !(n_.is_finite() && (3.0..=50.0).contains(&n_)) {
            return Err(bad(
                "crossing.angle_1_in",
                format!("must lie between 3 and 50, found {n_}"),
            ));
        }
        if !(p.flangeway_m.is_finite() && p.flangeway_m > 0.0 && p.flangeway_m < 0.2) {
            return Err(bad(
                "crossing.flangeway_mm",
                format!(
                    "must be positive and below 200 mm, found {} m",
                    p.flangeway_m
                ),
            ));
        }
        if !(p.nose_tip_x_m.is_finite() && p.nose_tip_x_m > 0.0 && p.nose_tip_x_m < 5.0) {
            return Err(bad(
                "crossing.nose_tip_x_mm",
                format!(
                    "the nose tip must lie after the TCP (0 < x < 5 m), found {} m",
                    p.nose_tip_x_m
                ),
            ));
        }
        if !(p.wing_end_x_m.is_finite() && p.wing_end_x_m > p.nose_tip_x_m) {
            return Err(bad(
                "crossing.wing_end_x_mm",
                format!(
                    "the wing rail must end after the nose tip ({} m), found {} m",
                    p.nose_tip_x_m, p.wing_end_x_m
                ),
            ));
        }
        if !(p.transition_x_m.is_finite()
            && p.transition_x_m - design::LINE_EXTENSION_M >= p.nose_tip_x_m)
        {
            return Err(bad(
                "crossing.transition_x_m",
                format!(
                    "the transition must lie at least {} m after the nose tip ({} m), where \
                     the nose can be shaped to the V, found {} m",
                    design::LINE_EXTENSION_M,
                    p.nose_tip_x_m,
                    p.transition_x_m
                ),
            ));
        }
        if !p.running_line_y_m.is_finite() {
            return Err(bad(
                "crossing",
                "the running line's lateral position must be finite".into(),
            ));
        }
        if !(p.nose_top_radius_m.is_finite() && (0.0..=0.1).contains(&p.nose_top_radius_m)) {
            return Err(bad(
                "crossing.nose_top_radius_mm",
                format!(
                    "must lie between 0 (sharp) and 100 mm, found {} mm",
                    p.nose_top_radius_m * 1e3
                ),
            ));
        }
        // The V's geometry does not depend on the dip angle: check it with any.
        p.v_design(0.01).check()?;
        if !(p.rail_inclination_rad.is_finite() && p.rail_inclination_rad.abs() < 0.2) {
            return Err(bad(
                "crossing.rail_inclination",
                format!(
                    "must be finite and small (|·| < 0.2 rad), found {}",
                    p.rail_inclination_rad
                ),
            ));
        }
        let rail = p
            .rail_profile
            .clone()
            .with_kind(ProfileKind::Rail)
            .rotated(p.rail_inclination_rad);
        let src = &p.rail_profile.source;
        let no_gauge = |side: &str| {
            bad(
                "crossing.rail_profile",
                format!(
                    "profile {src} does not reach {} mm below its top on its {side} side: no gauge face",
                    GAUGE_DEPTH_M * 1e3
                ),
            )
        };
        let gl = gauge_point(&rail, Side::Left, GAUGE_DEPTH_M).ok_or_else(|| no_gauge("left"))?;
        let mir = mirrored(&rail);
        let gr = gauge_point(&mir, Side::Right, GAUGE_DEPTH_M).ok_or_else(|| no_gauge("right"))?;
        let yg = p.running_line_y_m;
        let a = rail.translated(yg - gl.0, 0.0);
        let (m_lo, _) = mir.y_range();
        // The diverging leg's field-side edge is at y_g + w + (m_lo − gr.y).
        let w_far = WHEEL_REACH_Y_M - yg - (m_lo - gr.0);
        let v = p.v_design(0.01);
        let x_nose_end = (n_ * w_far).max(v.end_x() + 0.3);
        let x_k = -n_ * p.flangeway_m;
        let x_first = x_k.min(v.start_x()).min(p.nose_tip_x_m) - 3.0 * SECTION_SPACING_M;
        let x_last = x_nose_end.max(p.wing_end_x_m) + SECTION_SPACING_M;
        let j0 = (x_first / SECTION_SPACING_M).floor() as i64;
        let j1 = (x_last / SECTION_SPACING_M).ceil() as i64;
        let n = (j1 - j0 + 1) as usize;
        let a_grid = nose::arc_grid(&a.points, NOSE_POINT_SPACING_M);
        let b_grid0 = nose::arc_grid_from_end(&mir.points, NOSE_POINT_SPACING_M);
        let first_nose = (p.nose_tip_x_m / SECTION_SPACING_M - 1e-9).ceil() as i64;
        let last_wing = (p.wing_end_x_m / SECTION_SPACING_M + 1e-9).floor() as i64;
        let mut wing_y = Vec::with_capacity(n);
        let mut nose = Vec::with_capacity(n);
        for j in j0..=j1 {
            let x = j as f64 * SECTION_SPACING_M;
            wing_y.push((j <= last_wing).then(|| {
                if x <= x_k {
                    yg
                } else {
                    yg + x / n_ + p.flangeway_m
                }
            }));
            if j < first_nose {
                nose.push(None);
                continue;
            }
            let w = x / n_;
            let dy = yg + w - gr.0;
            let b = mir.translated(dy, 0.0);
            let b_grid: Vec<(f64, f64)> = b_grid0.iter().map(|&(y, z)| (y + dy, z)).collect();
            nose.push(Some(nose::nose_section(
                &a,
                &b,
                &a_grid,
                &b_grid,
                yg + 0.5 * w,
                p.nose_top_radius_m,
                RIDGE_ARC_SEGMENTS,
            )));
        }
        let hash = {
            let mut h = blake3::Hasher::new();
            for &(y, z) in &p.rail_profile.points {
                h.update(&y.to_le_bytes());
                h.update(&z.to_le_bytes());
            }
            h.finalize().to_hex().to_string()
        };
        let key = json!({
            "kind": "generic",
            "angle_1_in": p.angle_1_in,
            "rail_profile": {"source": p.rail_profile.source, "points_blake3": hash},
            "rail_inclination_rad": p.rail_inclination_rad,
            "running_line_y_m": p.running_line_y_m,
            "flangeway_m": p.flangeway_m,
            "nose_tip_x_m": p.nose_tip_x_m,
            "wing_end_x_m": p.wing_end_x_m,
            "nose_top_radius_m": p.nose_top_radius_m,
            "v_start_x_m": v.start_x(),
            "section_spacing_m": SECTION_SPACING_M,
            "nose_point_spacing_m": NOSE_POINT_SPACING_M,
            "nose": "fixed chord grids",
            "design_version": design::DESIGN_VERSION,
        });
        Ok(Stations {
            j0,
            n,
            wing_base: rail.translated(-gl.0, 0.0),
            wing_y,
            nose,
            key,
        })
    }

    /// The station interval (index i, 0-based, and fraction t) holding x, clamped to the
    /// stations; at a station (to rounding) exactly that station, t = 0.
    fn locate(&self, x: f64) -> (usize, f64) {
        let s = &self.stations;
        let mut u = (x / SECTION_SPACING_M - s.j0 as f64).clamp(0.0, (s.n - 1) as f64);
        let r = u.round();
        if (u - r).abs() < 1e-9 {
            u = r;
        }
        let i = (u.floor() as usize).min(s.n - 1);
        (i, u - i as f64)
    }

    /// The section of one rail at station index i (0-based) and the next, blended by t,
    /// with that rail's offset at the blended position.
    fn rail_at(&self, rail: usize, i: usize, t: f64) -> Option<Profile> {
        let s = &self.stations;
        let xi = |k: usize| (s.j0 + k as i64) as f64 * SECTION_SPACING_M;
        let x = xi(i) + t * SECTION_SPACING_M;
        let dz = self.offsets.at(rail, x);
        let both = |a: bool, b: bool| a && (b || t == 0.0);
        match rail {
            WING => {
                let (y0, y1) = (s.wing_y[i], s.wing_y.get(i + 1).copied().flatten());
                if !both(y0.is_some(), y1.is_some()) {
                    return None;
                }
                let y0 = y0.unwrap();
                let y1 = y1.unwrap_or(y0);
                let mut p = s.wing_base.translated(y0 + t * (y1 - y0), dz);
                p.source = format!("generic wing rail at x = {x:.4} m");
                Some(p)
            }
            _ => {
                let a = s.nose[i].as_ref();
                let b = s.nose.get(i + 1).and_then(|v| v.as_ref());
                if !both(a.is_some(), b.is_some()) {
                    return None;
                }
                let a = a.unwrap();
                let b = b.unwrap_or(a);
                let mut points: Vec<(f64, f64)> = a
                    .iter()
                    .zip(b)
                    .map(|(p, q)| (p.0 + t * (q.0 - p.0), p.1 + t * (q.1 - p.1) + dz))
                    .collect();
                nose::dedup(&mut points);
                Some(Profile {
                    points,
                    kind: ProfileKind::Rail,
                    source: format!("generic crossing nose at x = {x:.4} m"),
                })
            }
        }
    }
}

impl CrossingSurface for GenericCrossing {
    fn sections(&self, x: f64) -> RailSections {
        let (i, t) = self.locate(x);
        RailSections {
            rails: [self.rail_at(WING, i, t), self.rail_at(NOSE, i, t)],
        }
    }

    fn rail_section(&self, x: f64, rail: usize) -> Option<Profile> {
        let (i, t) = self.locate(x);
        self.rail_at(rail, i, t)
    }

    fn x_range(&self) -> (f64, f64) {
        self.station_range()
    }

    fn cache_inputs(&self) -> serde_json::Value {
        let mut v = self.stations.key.clone();
        v["design"] = self
            .design
            .as_ref()
            .map_or(serde_json::Value::Null, VDesign::cache_inputs);
        v["offsets_blake3"] = json!(self.offsets.fingerprint());
        v
    }

    fn describe(&self) -> String {
        let head = format!(
            "generic 1:{}, {}",
            self.params.angle_1_in, self.params.rail_profile.source
        );
        match &self.design {
            Some(d) => format!(
                "{head}, V for {:.2} mrad ({:.2} mm deep at x = {:.3} m, from {:.3} to {:.3} m)",
                d.dip_angle_rad * 1e3,
                d.depth() * 1e3,
                d.transition_x_m,
                d.start_x(),
                d.end_x()
            ),
            None => format!("{head}, no vertical offsets"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn symmetric_heads_meet_in_the_middle() {
        let p = rail_60e1();
        let gl = gauge_point(&p, Side::Left, GAUGE_DEPTH_M).unwrap();
        let m = mirrored(&p);
        let gr = gauge_point(&m, Side::Right, GAUGE_DEPTH_M).unwrap();
        assert!(
            (gl.0 + gr.0).abs() < 1e-12 && gl.0 < -0.0355 && gl.0 > -0.0362,
            "{gl:?}"
        );
        let (yg, w) = (-0.0325, 0.03);
        let a = p.translated(yg - gl.0, 0.0);
        let b = m.translated(yg + w - gr.0, 0.0);
        let ag = nose::arc_grid(&a.points, 1e-4);
        let bg = nose::arc_grid_from_end(&b.points, 1e-4);
        let mut pts = nose::nose_section(&a, &b, &ag, &bg, yg + 0.5 * w, 0.0, 8);
        nose::dedup(&mut pts);
        let nose = Profile::new(pts, ProfileKind::Rail, "t").unwrap();
        let (y, z) = nose.highest_point();
        assert!((y - (yg + 0.5 * w)).abs() < 1e-6, "{y}");
        assert!((z - a.z_at(yg + 0.5 * w).unwrap()).abs() < 1e-9);
    }
}
