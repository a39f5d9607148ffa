//! Tier-2 wheel–rail contact: Kalker's frictionless normal problem (NORM) on the elastic
//! half-space, solved fast (docs/model.md §5).
//!
//! - [`halfspace`]: Love's influence coefficients for uniform pressure on rectangles, the
//!   combined modulus E* ([`ElasticPair`]), the grid ([`GridSpec`]) and its influence
//!   matrix applied by DC-FFT ([`InfluenceGrid`]);
//! - `dcfft`: the zero-padded real 2-D FFT convolution (Liu, Wang & Liu, Wear 2000);
//! - [`norm`]: the problem p ≥ 0, g = h − δ + A p ≥ 0, p·g = 0 with prescribed approach or
//!   force ([`solve`], several grids: [`solve_patches`]), `NormParams`/`NormInfo`/`NormError`;
//! - `cg`: the bound-constrained conjugate gradient (Polonsky & Keer, Wear 1999);
//! - [`hertz_ref`]: the Hertz ellipse by elliptic integrals (Johnson 1985), for the tests;
//! - [`summary`]: force, area, peak pressure and centroid of each patch;
//! - [`gap`]: the undeformed gap between the wheel (a body of revolution) and the rails of
//!   a [`crate::geometry::crossing::CrossingSurface`] on potential-contact grids
//!   ([`ContactGeometry`], [`GeometrySettings`], [`GapField`], [`ContactProblem`]);
//! - [`table`]: the per-rail contact tables T_k(x, δ_k), cached ([`ContactTable`],
//!   [`TableSettings`], [`table::load_or_build`]);
//! - [`static_solve`]: NORM at one position with both rails, per time step
//!   ([`PerStepSolver`], [`solve_at`]) and for `railimpact contact solve`
//!   ([`solve_static`]);
//! - [`uniform`]: one-rail surfaces ([`UniformRail`], [`SlicedRail`]).
//!
//! Units: SI (m, Pa, N). Grids are indexed iy·nx + ix (x, the rolling direction, fastest).

mod cg;
mod dcfft;
pub mod gap;
pub mod halfspace;
pub mod hertz;
pub mod hertz_ref;
pub mod norm;
pub mod static_solve;
pub mod summary;
pub mod table;
pub mod uniform;

pub use dcfft::{padded_len, Workspace};
pub use gap::{ContactGeometry, ContactProblem, GapField, GeometrySettings, PatchGrid, RailLoad};
pub use halfspace::{love_rectangle, ElasticPair, GridSpec, InfluenceGrid};
pub use hertz::HertzContact;
pub use hertz_ref::{elliptic_ke, hertz_ellipse, HertzEllipse};
pub use norm::{
    solve, solve_patches, NormError, NormInfo, NormParams, NormSolution, Patch, PatchesSolution,
    Prescribed,
};
pub use static_solve::{
    solve_at, solve_static, PerStepSolver, PressureCell, StaticPatch, StaticRequest, StaticResult,
    StepSolution,
};
pub use summary::{regions, summarize, PatchSummary};
pub use table::{ContactTable, RailNodes, RailPatch, TableInfo, TableSettings};
pub use uniform::{profile_fingerprint, SlicedRail, UniformRail};
