//! The NORM problem of one wheel position: grids cut from a gap field, solved with one
//! common approach, and the load each rail carries ([`super`] docs, "Grids").

use super::field::{GapField, RailField};
use super::lattice::{physical_distance, LatticeBox};
use super::{ContactGeometry, MAX_GRID_CELLS, NO_MATERIAL_GAP, NO_RAIL};
use crate::contact::halfspace::{GridSpec, InfluenceGrid};
use crate::contact::norm::{
    solve_patches, NormInfo, NormParams, Patch, PatchesSolution, Prescribed,
};
use crate::geometry::touch::RigidTouch;
use crate::{Error, Result};
use serde::Serialize;
use std::collections::HashMap;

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
                info: NormInfo::default(),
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

impl ContactGeometry<'_> {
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
}
