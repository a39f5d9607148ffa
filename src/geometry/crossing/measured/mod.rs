//! Measured crossings (docs/model.md §6): wing rail and crossing nose from cross-sections given
//! at positions along the track, interpolated between, placed in the crossing frame of
//! [`super`].
//!
//! **Sources.** A CONTACT slices file (`.slcs`, read by [`load_slices`]), or a folder of
//! cross-sections in the layout of the S&C benchmark UK crossing
//! ([`load_section_folder`]): a file `SectionPosition<Name>.txt` with lines `index
//! position_m` and one 2-column table `<Name>_<index>.txt` per section (CONTACT's canonical
//! form: y towards the field side, z down; read by [`load_profile_as`]).
//!
//! **Wing and nose.** Each slice is one polyline over both rails. It is split at the bottom
//! of its deepest valley, the flangeway: for every point i the depth
//! d_i = min(max_{j≤i} z_j, max_{j≥i} z_j) − z_i (how far the point lies below the highest
//! points on both sides); where the largest d_i is at least `split_depth_m` (15 mm: deeper
//! than the groove that opens between the two legs of the V behind the nose, up to 6.7 mm
//! in the UK crossing before its diverging leg ends, shallower than flangeways, 32 mm under
//! the UK crossing's lowered nose tip and 37 mm in `cross+wing`), the points up to it
//! (towards −y) are the nose
//! and those from it the wing rail (the frame puts the wing at the field side). A slice
//! without such a valley is one rail: the wing rail before the first slice with both, the
//! nose after the last one (between two such slices, the rail whose top is nearer). Each
//! rail is present from the first to the last slice that has it (a run without gaps).
//!
//! **Interpolation.** Per rail, between neighbouring slices that have it, by CONTACT's
//! interpolation paths (the rule of [`SlicesProfile::at`], with the corresponding points of
//! each interval computed once): the rail's part of each slice keeps the
//! slices file's features that fall inside it; without features in the file (the folder
//! format has none) each interval divides the rail's parts of its two slices at two
//! corners each (its top between them, its faces outside), so that the top is matched with
//! the top and the faces with the faces even where the files cut the faces at different
//! depths: the crossings of the level [`CORNER_DEPTH_M`] below each slice's top, the
//! leftmost and the rightmost, unless those of the two slices lie further apart laterally
//! than a rail's faces move between them ([`CORNER_SHIFT_PER_LENGTH`]) — a second, lower
//! body beside the head (the wing rail's field-side platform, the nose's diverging leg)
//! that reaches the level in one slice only; then the crossings that bound the same body
//! in both, at that depth or a shallower one ([`CORNER_DEPTHS_M`]). Parts are resampled
//! evenly in chord length and joined point by point; where neighbouring slices have
//! different parts (file features absent from one), the nearer slice is used.
//!
//! **Placement** (frame of [`super`]). x = s − `tcp_position_m` (s the slice position; by
//! default the file's positions are taken as measured from the TCP). y: the file's y,
//! mirrored when `mirror_y` (a file with its nose at +y), shifted so that the nose's
//! through-side gauge point ([`super::gauge_point`], [`super::GAUGE_DEPTH_M`] below the top
//! of the nose in its last slice, where it is fully grown) lies on the running line
//! [`super::RUNNING_LINE_Y_M`], plus `y_offset_m`; with `align_running_line = false` the
//! file's y plus `y_offset_m`. z: the file's z (up) plus `z_offset_m`. Outside the span over
//! which the slices vary (leading slices equal to the first and trailing ones equal to the
//! last are not part of it) the sections are constant.
//!
//! Files: `read.rs` (the folder of sections), `split.rs` (wing and nose),
//! `interpolate.rs` (one rail between slices, the corners); here the parameters, the
//! placement and the [`CrossingSurface`] implementation.
//!
//! [`load_profile_as`]: crate::geometry::load_profile_as

mod interpolate;
mod read;
mod split;

pub use interpolate::{
    CORNER_DEPTHS_M, CORNER_DEPTH_M, CORNER_SHIFT_PER_LENGTH, CORNER_SHIFT_TOLERANCE_M,
};
pub use read::load_section_folder;

use std::path::PathBuf;

use serde_json::json;

use super::{
    gauge_point, CrossingSurface, RailSections, Side, GAUGE_DEPTH_M, NOSE, RUNNING_LINE_Y_M, WING,
};
use crate::geometry::profile::Profile;
use crate::geometry::slices::{load_slices, SlicesProfile};
use crate::{Error, Result};
use interpolate::RailRun;
use split::split_slices;

/// Parameters of a measured crossing (SI).
#[derive(Debug, Clone, PartialEq)]
pub struct MeasuredCrossingParams {
    /// The geometry: a `.slcs` file, a `SectionPosition<Name>.txt` file, or a folder
    /// holding `SectionPositionCrossing.txt` (module docs). No default (empty).
    pub file: PathBuf,
    /// File position s of the TCP (m): x = s − s_TCP. Default 0.
    pub tcp_position_m: f64,
    /// Mirror the file's y (for files with the nose at +y). Default false.
    pub mirror_y: bool,
    /// Align the nose's gauge face with the running line (module docs). Default true.
    pub align_running_line: bool,
    /// Lateral offset added after the alignment (m, +y towards the field side). Default 0.
    pub y_offset_m: f64,
    /// Vertical offset added to both rails (m, up). Default 0.
    pub z_offset_m: f64,
    /// Smallest depth of the flangeway valley that splits a slice into nose and wing (m).
    /// Default 0.015 (module docs).
    pub split_depth_m: f64,
}

impl Default for MeasuredCrossingParams {
    fn default() -> Self {
        Self {
            file: PathBuf::new(),
            tcp_position_m: 0.0,
            mirror_y: false,
            align_running_line: true,
            y_offset_m: 0.0,
            z_offset_m: 0.0,
            split_depth_m: 0.015,
        }
    }
}

/// A measured crossing (module docs).
#[derive(Debug, Clone)]
pub struct MeasuredCrossing {
    params: MeasuredCrossingParams,
    rails: [Option<RailRun>; 2],
    x_range: (f64, f64),
    n_slices: usize,
    key: serde_json::Value,
}

/// Version of the rules that turn the files into sections (split, corners, interpolation),
/// part of [`CrossingSurface::cache_inputs`] so that rigid heights cached under older rules
/// are not reused. 2: the corners of the parts are chosen per interval, on the same body
/// in both slices (1: per slice, the leftmost and rightmost crossings 5 mm below the top,
/// and the nearer slice where one of them had no crossing on a side).
pub const SECTIONS_VERSION: u32 = 2;

impl MeasuredCrossing {
    /// Reads and places the crossing (module docs). Errors name the file (and line or
    /// field).
    pub fn new(params: MeasuredCrossingParams) -> Result<Self> {
        let file = params.file.display().to_string();
        if file.is_empty() {
            return Err(Error::input(
                "crossing",
                "crossing.file",
                "a measured crossing needs a file",
            ));
        }
        for (v, f) in [
            (params.tcp_position_m, "crossing.tcp_position_mm"),
            (params.y_offset_m, "crossing.y_offset_mm"),
            (params.z_offset_m, "crossing.z_offset_mm"),
        ] {
            if !v.is_finite() {
                return Err(Error::input(&file, f, format!("must be finite, found {v}")));
            }
        }
        if !(params.split_depth_m.is_finite() && params.split_depth_m > 0.0) {
            return Err(Error::input(
                &file,
                "crossing.split_depth_mm",
                format!("must be positive, found {} m", params.split_depth_m),
            ));
        }
        let ext = params
            .file
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        let sp = if ext == "slcs" {
            load_slices(&params.file)?
        } else if params.file.is_dir() || ext == "txt" {
            load_section_folder(&params.file)?
        } else if !params.file.exists() {
            return Err(Error::input(
                &file,
                "crossing.file",
                "no such file or folder",
            ));
        } else {
            return Err(Error::input(
                &file,
                "crossing.file",
                "expected a CONTACT slices file (.slcs), a SectionPosition<Name>.txt file or a folder of sections",
            ));
        };
        Self::from_slices(sp, params)
    }

    /// Places an already loaded slices profile (module docs); `params.file` is not read
    /// (the slices profile's source names the file in errors and the cache key).
    pub fn from_slices(sp: SlicesProfile, params: MeasuredCrossingParams) -> Result<Self> {
        let file = sp.source.clone();
        let n = sp.slices.len();
        // Without features in the file (one part per slice) the parts are cut at corners.
        let corners = sp.features.iter().all(|f| f.iter().flatten().count() <= 2);
        let split = split_slices(&sp, &params, corners, &file)?;
        // Lateral alignment: the nose's gauge point in its last slice on the running line.
        let last_nose = (0..n).rev().find(|&k| split[k][NOSE].is_some()).unwrap();
        let dy = if params.align_running_line {
            let p = &split[last_nose][NOSE].as_ref().unwrap().0;
            let g = gauge_point(p, Side::Left, GAUGE_DEPTH_M).ok_or_else(|| {
                Error::input(
                    &file,
                    format!("slice {} (s = {} m)", last_nose + 1, sp.slices[last_nose].0),
                    format!(
                        "the nose does not reach {} mm below its top on its track-centre side: no gauge face to align",
                        GAUGE_DEPTH_M * 1e3
                    ),
                )
            })?;
            RUNNING_LINE_Y_M - g.0 + params.y_offset_m
        } else {
            params.y_offset_m
        };
        let dz = params.z_offset_m;
        let xs: Vec<f64> = sp
            .slices
            .iter()
            .map(|(s, _)| s - params.tcp_position_m)
            .collect();
        let mut rails: [Option<RailRun>; 2] = [None, None];
        for (r, slot) in rails.iter_mut().enumerate() {
            let ks: Vec<usize> = (0..n).filter(|&k| split[k][r].is_some()).collect();
            if ks.is_empty() {
                continue;
            }
            if let Some(w) = ks.windows(2).find(|w| w[1] != w[0] + 1) {
                return Err(Error::input(
                    &file,
                    format!("slice {}", w[0] + 2),
                    format!(
                        "the {} is absent from slice {} but present before and after it",
                        if r == WING { "wing rail" } else { "nose" },
                        w[0] + 2
                    ),
                ));
            }
            let mut slices = Vec::with_capacity(ks.len());
            let mut features = Vec::with_capacity(ks.len());
            for &k in &ks {
                let (p, f) = split[k][r].as_ref().unwrap();
                let mut p = p.translated(dy, dz);
                p.source = format!("{} slice {} ({})", file, k + 1, p.source);
                slices.push((xs[k], p));
                features.push(f.clone());
            }
            *slot = Some(RailRun::new(
                SlicesProfile {
                    slices,
                    features,
                    u_intpol: sp.u_intpol,
                    spacing: sp.spacing,
                    source: format!("{} {}", file, if r == WING { "wing rail" } else { "nose" }),
                },
                corners,
            ));
        }
        // The span over which the sections vary.
        let same = |a: usize, b: usize| {
            (0..2).all(|r| match (&split[a][r], &split[b][r]) {
                (None, None) => true,
                (Some(p), Some(q)) => p.0.points == q.0.points,
                _ => false,
            })
        };
        let mut i0 = 0;
        while i0 + 1 < n && same(i0 + 1, 0) {
            i0 += 1;
        }
        let mut i1 = n - 1;
        while i1 > i0 + 1 && same(i1 - 1, n - 1) {
            i1 -= 1;
        }
        let mut h = blake3::Hasher::new();
        for (k, (s, p)) in sp.slices.iter().enumerate() {
            h.update(&s.to_le_bytes());
            for &(y, z) in &p.points {
                h.update(&y.to_le_bytes());
                h.update(&z.to_le_bytes());
            }
            for f in &sp.features[k] {
                h.update(&f.unwrap_or(-1.0).to_le_bytes());
            }
        }
        let key = json!({
            "kind": "measured",
            "sections_version": SECTIONS_VERSION,
            "file": file,
            "contents_blake3": h.finalize().to_hex().to_string(),
            "tcp_position_m": params.tcp_position_m,
            "mirror_y": params.mirror_y,
            "align_running_line": params.align_running_line,
            "y_offset_m": params.y_offset_m,
            "z_offset_m": params.z_offset_m,
            "split_depth_m": params.split_depth_m,
            "applied_y_shift_m": dy,
        });
        Ok(Self {
            params,
            rails,
            x_range: (xs[i0], xs[i1]),
            n_slices: n,
            key,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &MeasuredCrossingParams {
        &self.params
    }

    /// The lateral shift applied to the file's y (m; alignment plus `y_offset_m`).
    pub fn applied_y_shift(&self) -> f64 {
        self.key["applied_y_shift_m"].as_f64().unwrap_or(0.0)
    }

    /// First and last x (m) at which each rail (`[wing, nose]`) has a slice.
    pub fn rail_span(&self, rail: usize) -> Option<(f64, f64)> {
        self.rails[rail].as_ref().map(|r| r.sp.s_range())
    }
}

impl CrossingSurface for MeasuredCrossing {
    fn sections(&self, x: f64) -> RailSections {
        let x = x.clamp(self.x_range.0, self.x_range.1);
        RailSections {
            rails: [
                self.rails[WING].as_ref().and_then(|r| r.at(x)),
                self.rails[NOSE].as_ref().and_then(|r| r.at(x)),
            ],
        }
    }

    fn rail_section(&self, x: f64, rail: usize) -> Option<Profile> {
        let x = x.clamp(self.x_range.0, self.x_range.1);
        self.rails.get(rail)?.as_ref().and_then(|r| r.at(x))
    }

    fn x_range(&self) -> (f64, f64) {
        self.x_range
    }

    fn cache_inputs(&self) -> serde_json::Value {
        self.key.clone()
    }

    fn knots(&self, x0: f64, x1: f64) -> Vec<f64> {
        let mut k: Vec<f64> = vec![self.x_range.0, self.x_range.1];
        for r in self.rails.iter().flatten() {
            let sl = &r.sp.slices;
            for (i, (x, _)) in sl.iter().enumerate() {
                k.push(*x);
                if let Some((xn, _)) = sl.get(i + 1) {
                    // Different parts: the nearer slice is used, a step at the midpoint.
                    if r.sp.features[i].len() != r.sp.features[i + 1].len() {
                        k.push(0.5 * (x + xn));
                    }
                }
            }
        }
        k.retain(|&v| v >= x0 && v <= x1 && v >= self.x_range.0 && v <= self.x_range.1);
        k.sort_by(f64::total_cmp);
        k.dedup();
        k
    }

    fn describe(&self) -> String {
        format!(
            "measured {} ({} slices)",
            self.key["file"].as_str().unwrap_or(""),
            self.n_slices
        )
    }
}
