//! The undeformed gap on a lattice: wheel and rail surfaces sampled at the lattice points,
//! h = min_k [z_wheel − z_k] + Z_ref ([`super`] docs, "Gap" and "Potential
//! contact area").

use super::lattice::Lattice;
use super::{ContactGeometry, NO_RAIL};
use crate::geometry::touch::{RigidTouch, XI_WINDOW_PER_RADIUS};
use crate::geometry::{Profile, ProfileKind};
use crate::{Error, Result};
use std::sync::OnceLock;

/// The undeformed gap h (m) on one lattice over a window of columns and all lateral
/// lattice points under the wheel (+∞ where a body has no surface), with each point's rail.
#[derive(Debug, Clone)]
pub(super) struct RailField {
    pub(super) lattice: Lattice,
    pub(super) rails: [bool; 2],
    pub(super) m_lo: i64,
    pub(super) nm: usize,
    pub(super) k_lo: i64,
    pub(super) nk: usize,
    /// r(y_k) of the wheel (NaN outside its profile).
    pub(super) radii: Vec<f64>,
    /// h at (m_lo + j, k_lo + i), index i·nm + j.
    pub(super) h: Vec<f64>,
    pub(super) owner: Vec<u8>,
}

impl RailField {
    fn onset(&self) -> f64 {
        self.h.iter().copied().fold(f64::INFINITY, f64::min)
    }
}

/// The undeformed gap at one wheel position for the rails included, holding every point
/// with h < `delta_max` ([`super`] docs): one field per rail on that rail's lattice, and on
/// demand one on the higher rail's lattice for both rails together (when their patches
/// are to share a grid). Problems for any δ_grid ≤ `delta_max` are cut from it by
/// [`ContactGeometry::problem_from`].
#[derive(Debug, Clone)]
pub struct GapField {
    pub x: f64,
    pub z_ref: f64,
    pub rails: [bool; 2],
    pub delta_max: f64,
    pub(super) touches: [Option<RigidTouch>; 2],
    pub(super) parts: Vec<RailField>,
    pub(super) combined: OnceLock<RailField>,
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

impl ContactGeometry<'_> {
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
    pub(super) fn gap_column(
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

    /// The gap at x for the rails in `rails` holding every point with h < `delta_max`
    /// ([`super`] docs); `None` when none of the included rails can touch the wheel.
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
    pub(super) fn combined_field(&self, f: &GapField) -> RailField {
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
}
