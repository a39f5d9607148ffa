//! Contact tables (docs/model.md §5, tier 2): the NORM force of each rail as a function of the
//! wheel position and that rail's own approach, T_k(x, δ_k), tabulated once per geometry
//! and cached; interpolated in the time loop.
//!
//! **Why per rail.** The time loop advances the wheel in small steps; the rapid load
//! transfer between wing rail and nose is carried by the exact rigid-touch heights Z_k(x)
//! ([`crate::geometry::touch`], sampled finely), and at datum height Z each rail's
//! approach is δ_k = Z_k(x) − Z. The force of rail k is then a smooth monotone function of
//! δ_k at fixed x, slowly varying in x, and the total is F = Σ_k T_k(x, δ_k). Each rail's
//! table is built from a NORM problem with only that rail ([`ContactGeometry::problem`]
//! with one rail included, gap zero at its own Z_k): the elastic interaction between wing
//! rail and nose is left out. Separated by the flangeway they are ≥ 20 mm apart, where it
//! changes a patch's force by about −k₂F₁/(π E* d) (a few per cent while both are loaded,
//! see [`super::gap`]); `contact.per_step = true` solves both rails together at every
//! step and keeps it whenever their grids are merged. Patches of one rail (a slices file's
//! nose and wing in one section) are solved together, interaction included.
//!
//! **Nodes.** Positions x_j = x_lo + j·s (s = [`TableSettings::spacing_m`], 10 mm) over
//! the surface's x range. At each position and rail: the rigid touch Z_k, the onset
//! δ_c = min h (≈ 0: the approach at which the first cell touches; up to slope × Δy/2
//! on steep flange contacts, where the lattice misses the continuous touching point), and
//! N + 1 approaches δ_i = δ_c + (δ_top − δ_c)(i/N)^{1.5} ([`NODE_GRADING`]), where δ_top
//! carries [`TableSettings::max_load_factor`]·F0 (5 F0). Stored per node: approach,
//! force, area, pressure centroid (x, y) and peak pressure.
//!
//! **Interpolation in δ** (at one position). q = F^{2/3} is interpolated by the monotone
//! piecewise-cubic Hermite with Fritsch–Butland tangents (Brodlie's weighted harmonic mean
//! of the adjacent secants; one-sided at the ends; Fritsch & Butland, SIAM J. Sci. Stat.
//! Comput. 5, 1984): C¹, monotone, and exact when q is linear in δ, i.e. for Hertz
//! (F = C_H (δ − δ_c)^{3/2}). Then F = q^{3/2} and
//! dF/dδ = (3/2) q^{1/2} dq/dδ, continuous; F = 0 for δ ≤ δ_c. Beyond δ_N, q continues
//! linearly with the end tangent (Hertzian extrapolation), area as q and peak pressure as
//! q^{1/2} (their Hertz scalings), centroid held. Between nodes, area, centroid and peak
//! pressure are linear in δ (area is exactly linear for Hertz).
//!
//! **Interpolation in x**: linear at fixed δ_k between the two neighbouring positions
//! (a convex combination of monotone functions: monotone in δ); where the rail is present
//! at only one of them, that one is used; constant beyond the first and last positions.
//! The zero of each δ_k follows the exact rigid heights, so what is interpolated is only
//! the shape of F_k(δ_k); features of the surface shorter than the contact length (a kink
//! in a rail's longitudinal profile, the nose tip) change that shape over ≈ 10–20 mm and
//! are resolved at the table spacing only.
//!
//! **Build**: positions in parallel (rayon, results in position order; each position is
//! computed from its own inputs only, so the table does not depend on the thread count),
//! warm starts along δ within a position. Storage: little-endian, f64, versioned
//! ([`TABLE_FORMAT_VERSION`]).
//!
//! Files: `settings.rs` ([`TableSettings`]), `nodes.rs` (one rail's nodes at one position
//! and the interpolation in δ), `build.rs`, `query.rs` (the interpolation in x),
//! `codec.rs` (the cache payload); here the table, its cache key and [`load_or_build`].
//!
//! [`ContactGeometry::problem`]: crate::contact::ContactGeometry::problem

mod build;
mod codec;
mod nodes;
mod query;
mod settings;

pub use build::NODE_GRADING;
pub use nodes::{RailNodes, RailPatch};
pub use settings::{approach_guess, TableSettings};

use super::uniform::profile_fingerprint;
use crate::cache::{Cache, CacheKey, Outcome};
use crate::geometry::crossing::CrossingSurface;
use crate::geometry::Profile;
use crate::Result;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Cache kind of contact tables.
pub const CACHE_KIND: &str = "contact";

/// Version of the table's byte layout and of its contents for the same inputs.
pub const TABLE_FORMAT_VERSION: u32 = 1;

/// How the table was computed (deterministic: no wall times).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct TableInfo {
    /// NORM solves and their conjugate-gradient iterations.
    pub solves: u64,
    pub iterations: u64,
    /// Largest final residual and complementarity error (m) of the solves.
    pub max_residual: f64,
    pub max_gap_error_m: f64,
    /// Largest number of cells of one position's problem.
    pub max_cells: usize,
    /// Nodes whose force fell below the previous node's (within the tolerance), raised to it.
    pub monotone_fixes: u64,
}

/// The per-rail contact table of one surface, wheel and settings (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct ContactTable {
    pub settings: TableSettings,
    /// The surface's one-line description.
    pub surface: String,
    /// First position (m) and spacing (m).
    pub x0: f64,
    pub spacing: f64,
    /// Per rail (`[wing, nose]`), per position: the nodes, `None` where the rail cannot
    /// touch the wheel.
    pub rails: [Vec<Option<RailNodes>>; 2],
    pub info: TableInfo,
}

/// The inputs that determine a table, as the cache key's readable JSON: the surface's own
/// inputs, the wheel profile's fingerprint and the settings (wheel radius, lateral shift,
/// material, cells, tolerance, load range).
pub fn cache_inputs(
    surface: &dyn CrossingSurface,
    wheel: &Profile,
    settings: &TableSettings,
) -> serde_json::Value {
    serde_json::json!({
        "surface": surface.cache_inputs(),
        "wheel": profile_fingerprint(wheel),
        "settings": settings,
    })
}

/// The table of a surface and wheel, from the cache or built (and then stored).
pub fn load_or_build(
    cache: &Cache,
    surface: &dyn CrossingSurface,
    wheel: &Profile,
    settings: &TableSettings,
    file: &str,
) -> Result<(Arc<ContactTable>, Outcome)> {
    settings.validate(file)?;
    let key = CacheKey::new(
        CACHE_KIND,
        TABLE_FORMAT_VERSION,
        cache_inputs(surface, wheel, settings),
    );
    let (bytes, outcome) = cache.get_or_build(&key, || {
        Ok(ContactTable::build(surface, wheel, settings, file)?.to_bytes())
    })?;
    Ok((Arc::new(ContactTable::from_bytes(&bytes)?), outcome))
}
