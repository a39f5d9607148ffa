//! The contact gap: the undeformed gap between the wheel and the rails of a crossing on
//! potential-contact grids, ready for NORM (docs/model.md §5 tier 2, §6).
//!
//! One file per step: [`GeometrySettings`] (`settings.rs`: wheel radius, lateral shift,
//! cells, merge distance); the lattices fixed to the touching points and the boxes of
//! lattice points that become grids (`lattice.rs`); the gap on a lattice, [`GapField`]
//! (`field.rs`); the grids cut from it, [`ContactProblem`], and each rail's load
//! [`RailLoad`] (`problem.rs`); the solve that grows the grids until the contact lies
//! inside them ([`ContactGeometry::solve_growing`], `solve.rs`). [`ContactGeometry`] here
//! holds what all positions share.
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
//! ([`solve_patches`](super::solve_patches)), without interaction.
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
//!
//! [`XI_WINDOW_PER_RADIUS`]: crate::geometry::touch::XI_WINDOW_PER_RADIUS

mod field;
mod lattice;
mod problem;
mod settings;
mod solve;

pub use field::GapField;
pub use problem::{ContactProblem, LatticePressure, PatchGrid, RailLoad};
pub use settings::GeometrySettings;

use super::halfspace::{ElasticPair, InfluenceGrid};
use super::norm::NormParams;
use crate::geometry::crossing::CrossingSurface;
use crate::geometry::touch::{rigid_touch, RigidTouch};
use crate::geometry::{Profile, ProfileKind};
use crate::{Error, Result};
use std::collections::HashMap;
use std::sync::Mutex;

/// Gap (m) given to cells where the wheel or the rail has no surface (outside a profile,
/// in the flangeway of a rail absent there): far beyond any approach, never loaded.
pub const NO_MATERIAL_GAP: f64 = 1.0;

/// Owner of a cell without rail surface.
pub const NO_RAIL: u8 = u8::MAX;

/// Largest number of cells of one grid; larger problems are refused (bad settings).
pub const MAX_GRID_CELLS: usize = 1 << 20;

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
}
