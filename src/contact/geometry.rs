//! Contact geometry: the undeformed gap between the wheel and the rails of a crossing on
//! potential-contact grids, ready for NORM (docs/model.md §5 tier 2, §6).
//!
//! **Wheel.** A body of revolution, nominal rolling radius R0 at its profile's datum
//! (z_w = 0), shifted laterally by u, centre at track position x, tread-datum height Z
//! (as in [`crate::geometry::touch`]): the rolling radius at track-frame y is
//! r(y) = R0 − z_w(y − u), and at longitudinal offset ξ from the centre its surface is
//! exactly
//!
//! $$ z_{wheel}(\xi, y) = Z + R_0 - \sqrt{r(y)^2 - \xi^2}. $$
//!
//! **Rails.** Rail k's running surface z_k(x', y) is the section
//! `surface.sections(x').rails[k]` (its visible envelope, linear between the profile's
//! points, as in the rigid-touch search), evaluated exactly at every cell column's
//! position x' = x + ξ_m: blending neighbouring sections in z at fixed y would smear a
//! ridge that moves sideways (by ≈ 1 µm for the generic nose at 0.5 mm), enough to move
//! the force by ~1 %.
//!
//! **Gap.** With Z_ref the datum height of zero approach (the rigid first touch Z_k of
//! [`rigid_touch`] for one rail; the highest of them, the envelope, for several rails), the
//! undeformed gap at (ξ, y) and the approach are
//!
//! $$ h(\xi, y) = \min_k \big[ z_{wheel}(\xi, y)|_{Z=0} - z_k(x+\xi, y) \big] + Z_{ref},
//!    \qquad \delta = Z_{ref} - Z, $$
//!
//! so that h ≥ 0 with equality at the touching point, and NORM's g = h − δ + A p. The gap
//! is vertical and the grid lies in the horizontal (x, y) plane: exact for the tread and
//! crown contacts of a crossing (contact angles of a few degrees: the vertical gap is the
//! normal gap × 1/cos γ, 0.5 % at γ = 6°), approximate on flange and gauge-corner faces.
//! The force is vertical.
//!
//! **Cells** (defaults 0.5 mm × 0.5 mm) sit on a lattice fixed to each rail's touching
//! point (ξ_t, y_t) of [`rigid_touch`]: ξ_m = ξ_t + m·Δx, y_k = y_t + k·Δy. So the gap is
//! sampled at the exact first contact (h = 0 there: the force starts at δ = 0) and in the
//! same way at every wheel position. A lattice fixed to the track instead samples the
//! contact at a sub-cell offset that cycles as the contact moves sideways: on a sharp
//! ridge (the generic nose top, two rail heads meeting at a kink) that shifts the onset by
//! up to slope × Δy/2 ≈ 25 µm and the force at a fixed approach by ±2.5 %, periodically
//! in x, which a table at 10 mm would alias. Regions of two rails that share a grid use
//! the higher rail's lattice. A uniform rail gives the same problem at every x.
//!
//! **Potential contact area.** A loaded cell has g = 0, i.e. h = δ − (A p) < δ because
//! A p > 0 there: the contact lies inside {h < δ}. The grids therefore cover every lattice
//! point with h < δ_grid (the largest approach of interest) plus a ring of one cell, which
//! guarantees that no loaded cell lies on a grid border for δ ≤ δ_grid (NORM's
//! `touches_border` is still checked by the callers, which then grow δ_grid). The search
//! window spans the wheel profile's whole lateral range and a range of ξ grown until no
//! point of {h < δ_grid} lies on its ends, within the rigid-touch search's domain
//! |ξ| ≤ 0.1·R0 ([`XI_WINDOW_PER_RADIUS`]; rail slopes up to 0.1): beyond it the wheel has
//! no surface here, as there, so the gap's zero and the gap agree. (Only contacts of no
//! consequence reach it: on the generic crossing, the wheel profile's field-side end
//! against the gauge face of the diverging wing rail, far below the nose.)
//!
//! **Grids.** Each 8-connected region of {h < δ_grid} of a rail gives a box on that rail's
//! lattice; boxes closer than [`GeometrySettings::merge_distance_m`] (or overlapping once
//! rounded to fast FFT sizes) are combined on one grid, so their elastic interaction is
//! kept; boxes of different rails that close put all regions on the higher rail's lattice.
//! Farther boxes are separate grids solved together with one common approach
//! ([`solve_patches`]), without interaction.
//!
//! **Interaction neglected between separate grids.** A patch of force F₁ displaces the
//! surface at distance d by about F₁/(π E* d) (Boussinesq's point load); a second patch of
//! stiffness k₂ = dF₂/dδ then carries about ΔF₂ ≈ −k₂ F₁/(π E* d) less than on its own
//! grid. For two 50 kN patches with k ≈ 1.1 kN/µm, 40 mm apart, ΔF₂ ≈ −3.8 kN (8 %): the
//! default merge distance (10 mm between grid edges) keeps the interaction of patches on
//! one rail head, and wing rail and nose (separated by the flangeway) are solved apart.
//! Note that on one grid the half-space couples both bodies, while wing rail and nose are
//! separate rail bodies: only the wheel's half of the interaction is physical between them.
//! `tests/contact_table.rs` measures the effect.

use super::halfspace::{ElasticPair, GridSpec, InfluenceGrid};
use super::norm::{solve_patches, NormInfo, NormParams, Patch, PatchesSolution, Prescribed};
use super::padded_len;
use crate::geometry::crossing::CrossingSurface;
use crate::geometry::touch::{rigid_touch, RigidTouch, XI_WINDOW_PER_RADIUS};
use crate::geometry::{Profile, ProfileKind};
use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::sync::{Mutex, OnceLock};

/// Gap (m) given to cells where the wheel or the rail has no surface (outside a profile,
/// in the flangeway of a rail absent there): far beyond any approach, never loaded.
pub const NO_MATERIAL_GAP: f64 = 1.0;

/// Owner of a cell without rail surface.
pub const NO_RAIL: u8 = u8::MAX;

/// Largest number of cells of one grid; larger problems are refused (bad settings).
pub const MAX_GRID_CELLS: usize = 1 << 20;

/// Where the wheel is and how the potential contact area is discretised (SI).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeometrySettings {
    /// Nominal rolling radius R0 (m) at the wheel profile's datum. Default 0.46.
    pub wheel_radius_m: f64,
    /// Lateral shift u of the wheel (m, + towards the field side). Default 0.
    pub lateral_shift_m: f64,
    /// Cell length Δx along the track (m). Default 0.5 mm.
    pub cell_x_m: f64,
    /// Cell width Δy (m). Default 0.5 mm.
    pub cell_y_m: f64,
    /// Regions of potential contact whose boxes are closer than this (m) share one grid
    /// (elastic interaction kept). Default 10 mm (module docs).
    pub merge_distance_m: f64,
}

impl Default for GeometrySettings {
    fn default() -> Self {
        Self {
            wheel_radius_m: 0.46,
            lateral_shift_m: 0.0,
            cell_x_m: 0.5e-3,
            cell_y_m: 0.5e-3,
            merge_distance_m: 0.01,
        }
    }
}

impl GeometrySettings {
    /// Checks ranges; errors name `file` and the field.
    pub fn validate(&self, file: &str) -> Result<()> {
        let positive = |v: f64, field: &str, limit: f64| {
            if v.is_finite() && v > 0.0 && v <= limit {
                Ok(())
            } else {
                Err(Error::input(
                    file,
                    field,
                    format!("must be positive and at most {limit} m, found {v} m"),
                ))
            }
        };
        positive(self.wheel_radius_m, "wheel_radius_m", 5.0)?;
        positive(self.cell_x_m, "cell_x_m", 0.01)?;
        positive(self.cell_y_m, "cell_y_m", 0.01)?;
        if !self.lateral_shift_m.is_finite() || self.lateral_shift_m.abs() > 0.1 {
            return Err(Error::input(
                file,
                "lateral_shift_m",
                format!("must be within ±0.1 m, found {} m", self.lateral_shift_m),
            ));
        }
        if !(self.merge_distance_m.is_finite() && self.merge_distance_m >= 0.0) {
            return Err(Error::input(
                file,
                "merge_distance_m",
                format!("must be ≥ 0, found {} m", self.merge_distance_m),
            ));
        }
        Ok(())
    }
}

/// The cell lattice of one problem: centres at ξ = xi0 + m·Δx, y = y0 + k·Δy, the point
/// (m, k) = (0, 0) at the touching point of the rail it belongs to (module docs, "Cells").
#[derive(Debug, Clone, Copy, PartialEq)]
struct Lattice {
    /// [`WING`](crate::geometry::crossing::WING), [`NOSE`](crate::geometry::crossing::NOSE),
    /// or 2 for a lattice shared by both rails.
    tag: u8,
    xi0: f64,
    y0: f64,
}

/// One potential-contact grid with its undeformed gap.
#[derive(Debug, Clone)]
pub struct PatchGrid {
    /// Cells and influence coefficients; cell (ix, iy) is lattice point (m0 + ix, k0 + iy)
    /// of lattice `lattice`, its centre at the grid's (x, y) (track frame, m).
    pub grid: InfluenceGrid,
    /// Undeformed gap h per cell (m), grid order iy·nx + ix.
    pub gap: Vec<f64>,
    /// The rail whose surface is nearest the wheel at each cell ([`NO_RAIL`] if none).
    pub owner: Vec<u8>,
    /// The lattice: the rail whose touching point is its origin (0 wing, 1 nose), 2 for a
    /// grid shared by both rails (aligned to the higher one).
    pub lattice: u8,
    /// Lattice index of cell (0, 0).
    pub m0: i64,
    pub k0: i64,
}

/// Pressures by (lattice, m, k), for warm starts across problems: lattices are fixed to
/// the touching points, so the pressures of the previous position are a close start.
pub type LatticePressure = HashMap<(u8, i64, i64), f64>;

/// The NORM problem of one wheel position: its grids, gaps and zero of approach.
#[derive(Debug, Clone)]
pub struct ContactProblem {
    /// Wheel centre (m from the TCP).
    pub x: f64,
    /// Datum height Z_ref of zero approach (m).
    pub z_ref: f64,
    /// The grids cover {h < delta_grid} (m) plus one ring.
    pub delta_grid: f64,
    /// The rails included.
    pub rails: [bool; 2],
    pub patches: Vec<PatchGrid>,
}

/// The undeformed gap h (m) on one lattice over a window of columns and all lateral
/// lattice points under the wheel (+∞ where a body has no surface), with each point's rail.
#[derive(Debug, Clone)]
struct RailField {
    lattice: Lattice,
    rails: [bool; 2],
    m_lo: i64,
    nm: usize,
    k_lo: i64,
    nk: usize,
    /// r(y_k) of the wheel (NaN outside its profile).
    radii: Vec<f64>,
    /// h at (m_lo + j, k_lo + i), index i·nm + j.
    h: Vec<f64>,
    owner: Vec<u8>,
}

impl RailField {
    fn onset(&self) -> f64 {
        self.h.iter().copied().fold(f64::INFINITY, f64::min)
    }
}

/// The undeformed gap at one wheel position for the rails included, holding every point
/// with h < `delta_max` (module docs): one field per rail on that rail's lattice, and on
/// demand one on the higher rail's lattice for both rails together (when their patches
/// are to share a grid). Problems for any δ_grid ≤ `delta_max` are cut from it by
/// [`ContactGeometry::problem_from`].
#[derive(Debug, Clone)]
pub struct GapField {
    pub x: f64,
    pub z_ref: f64,
    pub rails: [bool; 2],
    pub delta_max: f64,
    touches: [Option<RigidTouch>; 2],
    parts: Vec<RailField>,
    combined: OnceLock<RailField>,
}

impl GapField {
    /// The smallest undeformed gap (m).
    pub fn onset(&self) -> f64 {
        self.parts
            .iter()
            .map(RailField::onset)
            .fold(f64::INFINITY, f64::min)
    }
}

/// Load carried by one rail: sums over the loaded cells it owns.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct RailLoad {
    /// Force (N).
    pub force_n: f64,
    /// Contact area (m²).
    pub area_m2: f64,
    /// Pressure centroid, track x (m); NaN without load.
    pub x_m: f64,
    /// Pressure centroid, lateral y (m); NaN without load.
    pub y_m: f64,
    /// Peak pressure (Pa).
    pub p_max_pa: f64,
    /// Loaded cells.
    pub cells: usize,
}

impl ContactProblem {
    /// The smallest undeformed gap (m): the approach at which the first cell touches.
    pub fn onset(&self) -> f64 {
        self.patches
            .iter()
            .flat_map(|p| p.gap.iter().copied())
            .fold(f64::INFINITY, f64::min)
    }

    /// Number of cells over all grids.
    pub fn cells(&self) -> usize {
        self.patches.iter().map(|p| p.gap.len()).sum()
    }

    /// Solves NORM on all grids with one common approach (δ relative to `z_ref`), warm
    /// started from `warm` (pressures by lattice point) when given.
    pub fn solve(
        &self,
        prescribed: Prescribed,
        warm: Option<&LatticePressure>,
        params: &NormParams,
    ) -> Result<PatchesSolution> {
        if self.patches.is_empty() {
            // No lattice point below δ_grid: nothing can touch (approach given).
            let approach = match prescribed {
                Prescribed::Approach(d) => d,
                Prescribed::Force(0.0) => self.delta_grid,
                Prescribed::Force(_) => {
                    return Err(Error::Numerical(format!(
                        "contact at x = {} m: force prescribed on an empty potential contact area",
                        self.x
                    )))
                }
            };
            return Ok(PatchesSolution {
                patches: Vec::new(),
                approach,
                force: 0.0,
                info: NormInfo {
                    iterations: 0,
                    residual: 0.0,
                    gap_error: 0.0,
                    contact_cells: 0,
                    touches_border: false,
                },
            });
        }
        let starts: Option<Vec<Vec<f64>>> = warm.map(|w| {
            self.patches
                .iter()
                .map(|p| {
                    let s = p.grid.spec();
                    (0..s.ny)
                        .flat_map(|iy| (0..s.nx).map(move |ix| (ix, iy)))
                        .map(|(ix, iy)| {
                            *w.get(&(p.lattice, p.m0 + ix as i64, p.k0 + iy as i64))
                                .unwrap_or(&0.0)
                        })
                        .collect()
                })
                .collect()
        });
        let patches: Vec<Patch<'_>> = self
            .patches
            .iter()
            .enumerate()
            .map(|(i, p)| Patch {
                grid: &p.grid,
                gap: &p.gap,
                warm_start: starts
                    .as_ref()
                    .map(|s| s[i].as_slice())
                    .filter(|s| s.iter().any(|&v| v > 0.0)),
            })
            .collect();
        Ok(solve_patches(&patches, prescribed, params)?)
    }

    /// The loaded cells of a solution by lattice point.
    pub fn lattice_pressure(&self, sol: &PatchesSolution) -> LatticePressure {
        let mut out = HashMap::new();
        for (p, s) in self.patches.iter().zip(&sol.patches) {
            let nx = p.grid.spec().nx;
            for (i, &v) in s.pressure.iter().enumerate() {
                if v > 0.0 {
                    let key = (p.lattice, p.m0 + (i % nx) as i64, p.k0 + (i / nx) as i64);
                    out.insert(key, v);
                }
            }
        }
        out
    }

    /// Force, area, centroid and peak pressure per rail (`[wing, nose]`).
    pub fn rail_loads(&self, sol: &PatchesSolution) -> [RailLoad; 2] {
        let mut acc = [(0.0, 0.0, 0.0, 0.0, 0.0f64, 0usize); 2];
        for (p, s) in self.patches.iter().zip(&sol.patches) {
            let spec = p.grid.spec();
            let da = spec.cell_area();
            for (i, &v) in s.pressure.iter().enumerate() {
                let o = p.owner[i] as usize;
                if v > 0.0 && o < 2 {
                    let a = &mut acc[o];
                    let f = v * da;
                    a.0 += f;
                    a.1 += da;
                    a.2 += f * spec.x(i % spec.nx);
                    a.3 += f * spec.y(i / spec.nx);
                    a.4 = a.4.max(v);
                    a.5 += 1;
                }
            }
        }
        acc.map(|(f, area, fx, fy, pmax, cells)| RailLoad {
            force_n: f,
            area_m2: area,
            x_m: if f > 0.0 { fx / f } else { f64::NAN },
            y_m: if f > 0.0 { fy / f } else { f64::NAN },
            p_max_pa: pmax,
            cells,
        })
    }
}

/// A rectangle of lattice points [m_lo, m_hi] × [k_lo, k_hi] (inclusive).
#[derive(Debug, Clone, Copy, PartialEq)]
struct LatticeBox {
    m_lo: i64,
    m_hi: i64,
    k_lo: i64,
    k_hi: i64,
}

impl LatticeBox {
    fn point(m: i64, k: i64) -> Self {
        Self {
            m_lo: m,
            m_hi: m,
            k_lo: k,
            k_hi: k,
        }
    }
    fn union(&self, o: &Self) -> Self {
        Self {
            m_lo: self.m_lo.min(o.m_lo),
            m_hi: self.m_hi.max(o.m_hi),
            k_lo: self.k_lo.min(o.k_lo),
            k_hi: self.k_hi.max(o.k_hi),
        }
    }
    /// Euclidean distance (m) between the boxes' cell edges; 0 when they touch or overlap.
    fn distance(&self, o: &Self, dx: f64, dy: f64) -> f64 {
        let gap = |a_lo: i64, a_hi: i64, b_lo: i64, b_hi: i64| {
            ((b_lo - a_hi).max(a_lo - b_hi) - 1).max(0) as f64
        };
        let gx = gap(self.m_lo, self.m_hi, o.m_lo, o.m_hi) * dx;
        let gy = gap(self.k_lo, self.k_hi, o.k_lo, o.k_hi) * dy;
        gx.hypot(gy)
    }
    fn overlaps(&self, o: &Self) -> bool {
        self.m_lo <= o.m_hi && o.m_lo <= self.m_hi && self.k_lo <= o.k_hi && o.k_lo <= self.k_hi
    }
    /// Widened, centred, to the largest size with the same FFT length (free cells; fewer
    /// distinct kernels).
    fn rounded(&self) -> Self {
        let widen = |lo: i64, hi: i64| {
            let n = (hi - lo + 1) as usize;
            let m = padded_len(n) / 2;
            let extra = (m.max(n) - n) as i64;
            (lo - extra / 2, hi + extra - extra / 2)
        };
        let (m_lo, m_hi) = widen(self.m_lo, self.m_hi);
        let (k_lo, k_hi) = widen(self.k_lo, self.k_hi);
        Self {
            m_lo,
            m_hi,
            k_lo,
            k_hi,
        }
    }
    fn nx(&self) -> usize {
        (self.m_hi - self.m_lo + 1) as usize
    }
    fn ny(&self) -> usize {
        (self.k_hi - self.k_lo + 1) as usize
    }
    /// The box's cell-edge extent in the track frame relative to the wheel centre:
    /// (ξ_lo, ξ_hi, y_lo, y_hi) (m).
    fn extent(&self, l: &Lattice, dx: f64, dy: f64) -> (f64, f64, f64, f64) {
        (
            l.xi0 + (self.m_lo as f64 - 0.5) * dx,
            l.xi0 + (self.m_hi as f64 + 0.5) * dx,
            l.y0 + (self.k_lo as f64 - 0.5) * dy,
            l.y0 + (self.k_hi as f64 + 0.5) * dy,
        )
    }
}

/// Distance (m) between two boxes on different lattices (0 when they overlap).
fn physical_distance(a: (f64, f64, f64, f64), b: (f64, f64, f64, f64)) -> f64 {
    let gx = (b.0 - a.1).max(a.0 - b.1).max(0.0);
    let gy = (b.2 - a.3).max(a.2 - b.3).max(0.0);
    gx.hypot(gy)
}

/// z of a profile at increasing `ys`: linear between its points, the visible envelope at
/// vertical steps (as [`Profile::z_at`]), NaN outside.
fn sample_at(p: &Profile, ys: &[f64]) -> Vec<f64> {
    if !p.is_y_sorted() {
        return ys.iter().map(|&y| p.z_at(y).unwrap_or(f64::NAN)).collect();
    }
    let pts = &p.points;
    let n = pts.len();
    let mut j = ys
        .first()
        .map_or(0, |&y0| pts.partition_point(|q| q.0 < y0));
    ys.iter()
        .map(|&y| {
            if !(y >= pts[0].0 && y <= pts[n - 1].0) {
                return f64::NAN;
            }
            while j < n && pts[j].0 < y {
                j += 1;
            }
            if j < n && pts[j].0 == y {
                let run = pts[j..].iter().take_while(|q| q.0 == y).map(|q| q.1);
                return match p.kind {
                    ProfileKind::Rail => run.fold(f64::NEG_INFINITY, f64::max),
                    ProfileKind::Wheel => run.fold(f64::INFINITY, f64::min),
                };
            }
            let ((y0, z0), (y1, z1)) = (pts[j - 1], pts[j]);
            z0 + (y - y0) / (y1 - y0) * (z1 - z0)
        })
        .collect()
}

/// The contact geometry of one wheel on one crossing surface: sections, rigid touch and
/// grids, with caches shared by all positions (thread-safe; results do not depend on the
/// order of calls).
pub struct ContactGeometry<'a> {
    surface: &'a dyn CrossingSurface,
    wheel: Profile,
    settings: GeometrySettings,
    pair: ElasticPair,
    params: NormParams,
    kernels: Mutex<HashMap<(usize, usize), InfluenceGrid>>,
}

impl std::fmt::Debug for ContactGeometry<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ContactGeometry")
            .field("surface", &self.surface.describe())
            .field("wheel", &self.wheel.source)
            .field("settings", &self.settings)
            .finish()
    }
}

impl<'a> ContactGeometry<'a> {
    /// Prepares `wheel` over `surface`.
    pub fn new(
        surface: &'a dyn CrossingSurface,
        wheel: &Profile,
        settings: &GeometrySettings,
        pair: ElasticPair,
        params: NormParams,
        file: &str,
    ) -> Result<Self> {
        settings.validate(file)?;
        let wheel = wheel.clone().with_kind(ProfileKind::Wheel);
        let (lo, hi) = wheel.y_range();
        if hi - lo < settings.cell_y_m {
            return Err(Error::input(
                file,
                "wheel",
                format!("profile {} spans no lateral cell", wheel.source),
            ));
        }
        Ok(Self {
            surface,
            wheel,
            settings: *settings,
            pair,
            params,
            kernels: Mutex::default(),
        })
    }

    pub fn settings(&self) -> &GeometrySettings {
        &self.settings
    }

    pub fn surface(&self) -> &'a dyn CrossingSurface {
        self.surface
    }

    pub fn pair(&self) -> &ElasticPair {
        &self.pair
    }

    pub fn params(&self) -> &NormParams {
        &self.params
    }

    /// The rigid first touch per rail at x: the zero of approach
    /// ([`crate::geometry::touch::rigid_touch`]).
    pub fn touch(&self, x: f64) -> [Option<RigidTouch>; 2] {
        rigid_touch(
            self.surface,
            &self.wheel,
            self.settings.wheel_radius_m,
            self.settings.lateral_shift_m,
            x,
        )
    }

    /// Rail heights at track position `xa` and lateral positions `ys`: the sections
    /// evaluated exactly there (as the rigid-touch search does).
    fn rail_heights(&self, xa: f64, ys: &[f64], rails: [bool; 2]) -> [Option<Vec<f64>>; 2] {
        let s = self.surface.sections(xa);
        let mut out = [None, None];
        for (i, (slot, r)) in out.iter_mut().zip(s.rails).enumerate() {
            if rails[i] {
                *slot = r.map(|p| sample_at(&p.with_kind(ProfileKind::Rail), ys));
            }
        }
        out
    }

    /// The lattice lines m with |ξ| ≤ Ξ = [`XI_WINDOW_PER_RADIUS`]·R0, the domain of the
    /// rigid-touch search (rail slopes up to 0.1): the wheel's surface is taken there only,
    /// so that the gap's zero and the gap agree.
    fn m_limits(&self, l: &Lattice) -> (i64, i64) {
        let xi = XI_WINDOW_PER_RADIUS * self.settings.wheel_radius_m;
        let dx = self.settings.cell_x_m;
        (
            ((-xi - l.xi0) / dx).ceil() as i64,
            ((xi - l.xi0) / dx).floor() as i64,
        )
    }

    /// The lateral lattice lines under the wheel: (k_lo, radii r(y_k)).
    fn lateral(&self, l: &Lattice) -> (i64, Vec<f64>) {
        let (lo, hi) = self.wheel.y_range();
        let (u, dy) = (self.settings.lateral_shift_m, self.settings.cell_y_m);
        let k_lo = ((lo + u - l.y0) / dy).ceil() as i64;
        let k_hi = ((hi + u - l.y0) / dy).floor() as i64;
        let etas: Vec<f64> = (k_lo..=k_hi).map(|k| l.y0 + k as f64 * dy - u).collect();
        let r0 = self.settings.wheel_radius_m;
        let radii = sample_at(&self.wheel, &etas)
            .into_iter()
            .map(|z| r0 - z)
            .collect();
        (k_lo, radii)
    }

    /// h = min over the included rails of z_wheel|_{Z=0} − z_rail, + z_ref, on column m of
    /// lattice `l` at the lateral lines k_lo … (+∞ where undefined), with the owner.
    #[allow(clippy::too_many_arguments)]
    fn gap_column(
        &self,
        x: f64,
        l: &Lattice,
        rails: [bool; 2],
        z_ref: f64,
        m: i64,
        k_lo: i64,
        radii: &[f64],
    ) -> (Vec<f64>, Vec<u8>) {
        let nk = radii.len();
        let mut d = vec![f64::INFINITY; nk];
        let mut owner = vec![NO_RAIL; nk];
        let (m_min, m_max) = self.m_limits(l);
        if m < m_min || m > m_max {
            return (d, owner);
        }
        let (dx, dy) = (self.settings.cell_x_m, self.settings.cell_y_m);
        let xi = l.xi0 + m as f64 * dx;
        let r0 = self.settings.wheel_radius_m;
        let ys: Vec<f64> = (0..nk)
            .map(|i| l.y0 + (k_lo + i as i64) as f64 * dy)
            .collect();
        let heights = self.rail_heights(x + xi, &ys, rails);
        for (i, h) in heights.iter().enumerate() {
            let Some(h) = h else {
                continue;
            };
            for k in 0..nk {
                let q = radii[k] * radii[k] - xi * xi;
                if q <= 0.0 || q.is_nan() || h[k].is_nan() {
                    continue;
                }
                let v = r0 - q.sqrt() - h[k] + z_ref;
                if v < d[k] {
                    d[k] = v;
                    owner[k] = i as u8;
                }
            }
        }
        (d, owner)
    }

    /// The field of lattice `l` holding every point with h < `delta_max` (the ξ window
    /// grown from the touching points `xi_span` until none lies on its ends), plus a margin.
    fn rail_field(
        &self,
        x: f64,
        l: Lattice,
        rails: [bool; 2],
        z_ref: f64,
        xi_span: (f64, f64),
        delta_max: f64,
    ) -> RailField {
        let (dx, r0) = (self.settings.cell_x_m, self.settings.wheel_radius_m);
        let (k_lo, radii) = self.lateral(&l);
        let nk = radii.len();
        let (m_min, m_max) = self.m_limits(&l);
        // Half-length of {h < δ} along ξ for a level rail, with a margin.
        let mut reach = 1.5 * (2.0 * r0 * delta_max.max(1e-7)).sqrt() + 3.0 * dx;
        loop {
            let core_lo = (((xi_span.0 - reach - l.xi0) / dx).floor() as i64).max(m_min);
            let core_hi = (((xi_span.1 + reach - l.xi0) / dx).ceil() as i64).min(m_max);
            // Margin for the rings and the rounding of the boxes to FFT sizes.
            let margin = 4 + (core_hi - core_lo) / 4;
            let (m_lo, m_hi) = (core_lo - margin, core_hi + margin);
            let nm = (m_hi - m_lo + 1) as usize;
            let mut h = vec![f64::INFINITY; nm * nk];
            let mut owner = vec![NO_RAIL; nm * nk];
            let mut edge = false;
            for (j, m) in (m_lo..=m_hi).enumerate() {
                let (d, o) = self.gap_column(x, &l, rails, z_ref, m, k_lo, &radii);
                let in_core = (core_lo..=core_hi).contains(&m);
                // A core end at the domain's limit is where the wheel surface ends.
                let at_end = (m == core_lo && m != m_min) || (m == core_hi && m != m_max);
                for k in 0..nk {
                    h[k * nm + j] = d[k];
                    owner[k * nm + j] = o[k];
                    edge |= d[k] < delta_max && (!in_core || at_end);
                }
            }
            if !edge {
                return RailField {
                    lattice: l,
                    rails,
                    m_lo,
                    nm,
                    k_lo,
                    nk,
                    radii,
                    h,
                    owner,
                };
            }
            reach *= 1.5;
        }
    }

    /// The influence grid of nx × ny cells at the settings' cell size (kernels shared).
    fn kernel(&self, nx: usize, ny: usize) -> Result<InfluenceGrid> {
        if nx * ny > MAX_GRID_CELLS {
            return Err(Error::Numerical(format!(
                "contact grid of {nx} × {ny} cells exceeds {MAX_GRID_CELLS}: approach or cells unreasonable"
            )));
        }
        if let Some(g) = self
            .kernels
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .get(&(nx, ny))
        {
            return Ok(g.clone());
        }
        let spec = GridSpec::centred(nx, ny, self.settings.cell_x_m, self.settings.cell_y_m);
        let g = InfluenceGrid::new(spec, &self.pair)?;
        Ok(self
            .kernels
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .entry((nx, ny))
            .or_insert(g)
            .clone())
    }

    /// The NORM problem at x for the rails in `rails`, zero of approach at the highest of
    /// their touches (`touches` from [`Self::touch`]), grids covering {h < delta_grid}.
    /// `None` when none of the included rails can touch the wheel.
    pub fn problem(
        &self,
        x: f64,
        touches: &[Option<RigidTouch>; 2],
        rails: [bool; 2],
        delta_grid: f64,
    ) -> Result<Option<ContactProblem>> {
        match self.gap_field(x, touches, rails, delta_grid)? {
            None => Ok(None),
            Some(f) => self.problem_from(&f, delta_grid).map(Some),
        }
    }

    /// The gap at x for the rails in `rails` holding every point with h < `delta_max`
    /// (module docs); `None` when none of the included rails can touch the wheel.
    pub fn gap_field(
        &self,
        x: f64,
        touches: &[Option<RigidTouch>; 2],
        rails: [bool; 2],
        delta_max: f64,
    ) -> Result<Option<GapField>> {
        let rails = [
            rails[0] && touches[0].is_some(),
            rails[1] && touches[1].is_some(),
        ];
        let present: Vec<(usize, RigidTouch)> = (0..2)
            .filter(|&i| rails[i])
            .map(|i| (i, touches[i].expect("present")))
            .collect();
        if present.is_empty() {
            return Ok(None);
        }
        if !delta_max.is_finite() {
            return Err(Error::Numerical(format!(
                "contact grid for approach {delta_max} m"
            )));
        }
        let z_ref = present
            .iter()
            .map(|(_, t)| t.height_m)
            .fold(f64::NEG_INFINITY, f64::max);
        let parts = present
            .iter()
            .map(|&(i, t)| {
                let mut only = [false; 2];
                only[i] = true;
                let l = Lattice {
                    tag: i as u8,
                    xi0: t.xi_m,
                    y0: t.y_m,
                };
                self.rail_field(x, l, only, z_ref, (t.xi_m, t.xi_m), delta_max)
            })
            .collect();
        Ok(Some(GapField {
            x,
            z_ref,
            rails,
            delta_max,
            touches: *touches,
            parts,
            combined: OnceLock::new(),
        }))
    }

    /// The field of both rails on the higher rail's lattice (for patches sharing a grid).
    fn combined_field(&self, f: &GapField) -> RailField {
        let present: Vec<RigidTouch> = (0..2)
            .filter(|&i| f.rails[i])
            .filter_map(|i| f.touches[i])
            .collect();
        let top = present
            .iter()
            .copied()
            .reduce(|a, b| if b.height_m > a.height_m { b } else { a })
            .expect("a rail is present");
        let lo = present.iter().map(|t| t.xi_m).fold(f64::INFINITY, f64::min);
        let hi = present
            .iter()
            .map(|t| t.xi_m)
            .fold(f64::NEG_INFINITY, f64::max);
        let l = Lattice {
            tag: 2,
            xi0: top.xi_m,
            y0: top.y_m,
        };
        self.rail_field(f.x, l, f.rails, f.z_ref, (lo, hi), f.delta_max)
    }

    /// The problem with grids covering {h < delta_grid} (≤ the field's `delta_max`): each
    /// rail's regions on its own lattice, or all on the higher rail's lattice when regions
    /// of different rails are closer than the merge distance.
    pub fn problem_from(&self, field: &GapField, delta_grid: f64) -> Result<ContactProblem> {
        if !(delta_grid.is_finite() && delta_grid <= field.delta_max) {
            return Err(Error::Numerical(format!(
                "contact grid for approach {delta_grid} m from a field up to {} m",
                field.delta_max
            )));
        }
        let (dx, dy) = (self.settings.cell_x_m, self.settings.cell_y_m);
        let per_part: Vec<Vec<LatticeBox>> = field
            .parts
            .iter()
            .map(|p| self.field_boxes(p, delta_grid))
            .collect();
        let mut close = false;
        for i in 0..per_part.len() {
            for j in i + 1..per_part.len() {
                for a in &per_part[i] {
                    for b in &per_part[j] {
                        let da = a.extent(&field.parts[i].lattice, dx, dy);
                        let db = b.extent(&field.parts[j].lattice, dx, dy);
                        close |= physical_distance(da, db) <= self.settings.merge_distance_m;
                    }
                }
            }
        }
        let mut patches = Vec::new();
        if close {
            let c = field.combined.get_or_init(|| self.combined_field(field));
            for b in self.field_boxes(c, delta_grid) {
                patches.push(self.patch_grid(field, c, &b.rounded())?);
            }
        } else {
            for (p, boxes) in field.parts.iter().zip(&per_part) {
                for b in boxes {
                    patches.push(self.patch_grid(field, p, &b.rounded())?);
                }
            }
        }
        Ok(ContactProblem {
            x: field.x,
            z_ref: field.z_ref,
            delta_grid,
            rails: field.rails,
            patches,
        })
    }

    /// The grid of box `b` (rounded) on field `f`'s lattice.
    fn patch_grid(&self, field: &GapField, f: &RailField, b: &LatticeBox) -> Result<PatchGrid> {
        let (dx, dy) = (self.settings.cell_x_m, self.settings.cell_y_m);
        let (nx, ny) = (b.nx(), b.ny());
        let l = &f.lattice;
        let kernel = self.kernel(nx, ny)?;
        let grid = kernel.with_origin(
            field.x + l.xi0 + b.m_lo as f64 * dx,
            l.y0 + b.k_lo as f64 * dy,
        );
        let mut gap = vec![NO_MATERIAL_GAP; nx * ny];
        let mut owner = vec![NO_RAIL; nx * ny];
        for (ix, m) in (b.m_lo..=b.m_hi).enumerate() {
            let j = m - f.m_lo;
            // Columns beyond the field's margin (rare): computed here.
            let outside = (j < 0 || j >= f.nm as i64)
                .then(|| self.gap_column(field.x, l, f.rails, field.z_ref, m, f.k_lo, &f.radii));
            for (iy, k) in (b.k_lo..=b.k_hi).enumerate() {
                let kk = k - f.k_lo;
                if kk < 0 || kk >= f.nk as i64 {
                    continue;
                }
                let kk = kk as usize;
                let (v, o) = match &outside {
                    Some((d, o)) => (d[kk], o[kk]),
                    None => {
                        let i = kk * f.nm + j as usize;
                        (f.h[i], f.owner[i])
                    }
                };
                if v.is_finite() {
                    gap[iy * nx + ix] = v.min(NO_MATERIAL_GAP);
                    owner[iy * nx + ix] = o;
                }
            }
        }
        Ok(PatchGrid {
            grid,
            gap,
            owner,
            lattice: l.tag,
            m0: b.m_lo,
            k0: b.k_lo,
        })
    }

    /// Boxes (lattice indices, not rounded) of the 8-connected regions of {h < δ} on one
    /// field plus one ring, merged when closer than the merge distance or overlapping once
    /// rounded; sorted.
    fn field_boxes(&self, f: &RailField, delta: f64) -> Vec<LatticeBox> {
        let (nm, nk) = (f.nm, f.nk);
        let cand: Vec<bool> = f.h.iter().map(|&v| v < delta).collect();
        let mut label = vec![false; cand.len()];
        let mut boxes: Vec<LatticeBox> = Vec::new();
        let mut stack = Vec::new();
        for start in 0..cand.len() {
            if !cand[start] || label[start] {
                continue;
            }
            let (j, k) = ((start % nm) as i64, (start / nm) as i64);
            let mut b = LatticeBox::point(j, k);
            label[start] = true;
            stack.push(start);
            while let Some(i) = stack.pop() {
                let (j, k) = ((i % nm) as i64, (i / nm) as i64);
                b = b.union(&LatticeBox::point(j, k));
                for dk in -1..=1 {
                    for dj in -1..=1 {
                        let (jn, kn) = (j + dj, k + dk);
                        if jn < 0 || kn < 0 || jn >= nm as i64 || kn >= nk as i64 {
                            continue;
                        }
                        let n = kn as usize * nm + jn as usize;
                        if cand[n] && !label[n] {
                            label[n] = true;
                            stack.push(n);
                        }
                    }
                }
            }
            boxes.push(b);
        }
        // To lattice indices, with the ring.
        let mut boxes: Vec<LatticeBox> = boxes
            .into_iter()
            .map(|b| LatticeBox {
                m_lo: b.m_lo + f.m_lo - 1,
                m_hi: b.m_hi + f.m_lo + 1,
                k_lo: b.k_lo + f.k_lo - 1,
                k_hi: b.k_hi + f.k_lo + 1,
            })
            .collect();
        let (dx, dy) = (self.settings.cell_x_m, self.settings.cell_y_m);
        'merge: loop {
            for i in 0..boxes.len() {
                for j in i + 1..boxes.len() {
                    let close = boxes[i].distance(&boxes[j], dx, dy)
                        <= self.settings.merge_distance_m
                        || boxes[i].rounded().overlaps(&boxes[j].rounded());
                    if close {
                        boxes[i] = boxes[i].union(&boxes[j]);
                        boxes.swap_remove(j);
                        continue 'merge;
                    }
                }
            }
            break;
        }
        boxes.sort_by_key(|b| (b.k_lo, b.m_lo));
        boxes
    }

    /// Solves at x prescribed by approach or force, growing the grids until the solution
    /// lies inside them (approach ≤ δ_grid, no loaded border cell); `delta_guess` is the
    /// first δ_grid for a prescribed force (and a lower bound for a prescribed approach).
    /// `None` when no included rail can touch.
    pub fn solve_growing(
        &self,
        x: f64,
        touches: &[Option<RigidTouch>; 2],
        rails: [bool; 2],
        prescribed: Prescribed,
        delta_guess: f64,
        warm: Option<&LatticePressure>,
    ) -> Result<Option<(ContactProblem, PatchesSolution)>> {
        let mut cache = None;
        self.solve_growing_cached(x, touches, rails, prescribed, delta_guess, warm, &mut cache)
    }

    /// [`Self::solve_growing`] reusing the gap field in `cache` when it is for the same x
    /// and rails and reaches far enough (left there for the next call: the time loop's
    /// Newton iteration solves several approaches at one x).
    #[allow(clippy::too_many_arguments)]
    pub fn solve_growing_cached(
        &self,
        x: f64,
        touches: &[Option<RigidTouch>; 2],
        rails: [bool; 2],
        prescribed: Prescribed,
        delta_guess: f64,
        warm: Option<&LatticePressure>,
        cache: &mut Option<GapField>,
    ) -> Result<Option<(ContactProblem, PatchesSolution)>> {
        let mut dg = match prescribed {
            Prescribed::Approach(d) => d.max(delta_guess),
            Prescribed::Force(_) => delta_guess,
        }
        .max(1e-7);
        let mut warm = warm.cloned();
        for _ in 0..16 {
            let reusable = cache.as_ref().is_some_and(|f| {
                f.x.to_bits() == x.to_bits()
                    && f.delta_max >= dg
                    && f.rails
                        == [
                            rails[0] && touches[0].is_some(),
                            rails[1] && touches[1].is_some(),
                        ]
                    && f.touches == *touches
            });
            if !reusable {
                // Room for the next few approaches at this x.
                *cache = self.gap_field(x, touches, rails, 1.5 * dg)?;
            }
            let Some(field) = cache.as_ref() else {
                return Ok(None);
            };
            let problem = self.problem_from(field, dg)?;
            if problem.patches.is_empty() && matches!(prescribed, Prescribed::Force(f) if f > 0.0) {
                dg *= 4.0;
                continue;
            }
            let sol = problem.solve(prescribed, warm.as_ref(), &self.params)?;
            if sol.approach <= dg && !sol.info.touches_border {
                return Ok(Some((problem, sol)));
            }
            dg = 1.3 * sol.approach.max(dg);
            warm = Some(problem.lattice_pressure(&sol));
        }
        Err(Error::Numerical(format!(
            "contact at x = {x} m: the potential contact area did not converge (approach {dg} m)"
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sampling_matches_z_at_including_vertical_steps() {
        let pts = vec![(0.0, 0.0), (1.0, 1.0), (1.0, 3.0), (2.0, 2.0)];
        let p = Profile::new(pts, ProfileKind::Rail, "t").unwrap();
        let ys: Vec<f64> = (0..11)
            .map(|i| (i as f64 - 1.0) * 0.25 + 0.01)
            .chain([1.0])
            .collect();
        let mut ys = ys;
        ys.sort_by(f64::total_cmp);
        let s = sample_at(&p, &ys);
        for (&y, v) in ys.iter().zip(&s) {
            match p.z_at(y) {
                Some(z) => assert!((z - v).abs() < 1e-15, "y {y}: {z} vs {v}"),
                None => assert!(v.is_nan()),
            }
        }
    }

    #[test]
    fn boxes_merge_by_distance_and_round_to_fft_sizes() {
        let a = LatticeBox {
            m_lo: 0,
            m_hi: 9,
            k_lo: 0,
            k_hi: 9,
        };
        let b = LatticeBox {
            m_lo: 0,
            m_hi: 9,
            k_lo: 14,
            k_hi: 20,
        };
        // 4 empty rows between them: 4 cells of 0.5 mm = 2 mm.
        assert!((a.distance(&b, 0.5e-3, 0.5e-3) - 2e-3).abs() < 1e-15);
        assert_eq!(a.distance(&a, 1.0, 1.0), 0.0);
        let r = LatticeBox {
            m_lo: 0,
            m_hi: 36,
            k_lo: 0,
            k_hi: 0,
        }
        .rounded();
        assert!(r.nx() >= 37 && padded_len(r.nx()) == padded_len(37));
        assert!(r.m_lo <= 0 && r.m_hi >= 36);
    }
}
