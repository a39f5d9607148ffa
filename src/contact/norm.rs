//! Kalker's frictionless normal contact problem (NORM) on the elastic half-space, for one
//! grid or for several patches on separate grids (Kalker, *Three-dimensional elastic
//! bodies in rolling contact*, 1990, ch. 5; solved as in Polonsky & Keer, Wear 231, 1999).
//!
//! On the potential-contact cells, with the undeformed gap h (m, the distance between the
//! surfaces at zero approach, ≥ 0 or not), the rigid approach δ (m) and the influence
//! matrix A ([`InfluenceGrid`]), find the pressures p (Pa) with
//!
//! $$ p \ge 0, \qquad g = h - \delta + A p \ge 0, \qquad p_i\, g_i = 0, $$
//!
//! either for a prescribed δ, or for a prescribed total force $F = \sum_i p_i\,\Delta A$
//! (δ is then the Lagrange multiplier of the force constraint). Equivalently, minimise the
//! complementary energy ½ pᵀ M A p + pᵀ M (h − δ) over p ≥ 0 (M = cell areas).
//!
//! Several patches: the potential contact area of one grid may hold separate regions; patches
//! far apart (wing rail and crossing nose) go on separate grids with one common δ and no
//! elastic coupling between grids ([`solve_patches`]). With a prescribed total force the
//! common δ is found inside the same conjugate-gradient iteration (the force constraint
//! spans all grids), which is the exact solution of the 1-D root search F1(δ) + F2(δ) = F
//! without its outer loop.

use super::cg;
use super::halfspace::InfluenceGrid;

/// What is given: the rigid approach δ (m) or the total force F (N).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Prescribed {
    /// Rigid approach δ (m), positive towards each other.
    Approach(f64),
    /// Total normal force F (N), ≥ 0.
    Force(f64),
}

/// Solver settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NormParams {
    /// Convergence: relative change of the pressures in one iteration,
    /// Σ|Δp|ΔA / Σ p ΔA ≤ tol (Polonsky & Keer's criterion). Measured on a 71 × 81 Hertz
    /// problem: the pressures are then within ≈ 10·tol·p_max of the exact discrete
    /// solution and the force (approach given) within ≈ 0.1·tol. Default 1e-6.
    pub tol: f64,
    /// Maximum number of conjugate-gradient iterations.
    pub max_iter: usize,
}

impl Default for NormParams {
    fn default() -> Self {
        Self {
            tol: 1e-6,
            max_iter: 2000,
        }
    }
}

/// How a solve converged (`Default`: no solve, nothing in contact).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NormInfo {
    /// Conjugate-gradient iterations (each costs two convolutions per grid).
    pub iterations: usize,
    /// Relative pressure change of the last iteration (see [`NormParams::tol`]).
    pub residual: f64,
    /// Complementarity error of the result (m): the largest |g| on loaded cells and the
    /// largest −g on unloaded cells.
    pub gap_error: f64,
    /// Number of loaded cells (p > 0), all grids.
    pub contact_cells: usize,
    /// True when a loaded cell lies on the border of its grid: the potential contact area
    /// is too small and the solution is not that of the unbounded half-space.
    pub touches_border: bool,
}

/// Why a solve failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NormError {
    /// The iteration limit was reached before the tolerance.
    #[error("NORM did not converge in {iterations} iterations (residual {residual:.3e} > tol {tol:.1e})")]
    NoConvergence {
        iterations: usize,
        residual: f64,
        tol: f64,
    },
    /// Inconsistent or non-finite input.
    #[error("NORM: {field}: {reason}")]
    BadInput { field: String, reason: String },
}

impl From<NormError> for crate::Error {
    fn from(e: NormError) -> Self {
        match e {
            NormError::BadInput { field, reason } => crate::Error::input("contact", field, reason),
            other => crate::Error::Numerical(other.to_string()),
        }
    }
}

/// The solution on one grid.
#[derive(Debug, Clone, PartialEq)]
pub struct NormSolution {
    /// Pressure per cell (Pa), grid order iy·nx + ix.
    pub pressure: Vec<f64>,
    /// Deformed gap g = h − δ + A p per cell (m).
    pub gap: Vec<f64>,
    /// Rigid approach δ (m).
    pub approach: f64,
    /// Total force Σ p ΔA (N).
    pub force: f64,
    pub info: NormInfo,
}

/// One patch of [`solve_patches`]: its grid, undeformed gap and optional warm start.
#[derive(Debug, Clone, Copy)]
pub struct Patch<'a> {
    pub grid: &'a InfluenceGrid,
    /// Undeformed gap h per cell (m), relative to the common approach.
    pub gap: &'a [f64],
    /// Pressures of a previous solution on the same grid (Pa), e.g. the previous position.
    pub warm_start: Option<&'a [f64]>,
}

/// The solution for several patches with one common approach.
#[derive(Debug, Clone, PartialEq)]
pub struct PatchesSolution {
    /// Per patch: pressure, gap and force; each `info` is the common one.
    pub patches: Vec<NormSolution>,
    /// Common rigid approach δ (m).
    pub approach: f64,
    /// Total force (N).
    pub force: f64,
    pub info: NormInfo,
}

/// Solves NORM on one grid; `gap` is h per cell (m), `warm_start` a previous pressure.
pub fn solve(
    grid: &InfluenceGrid,
    gap: &[f64],
    prescribed: Prescribed,
    warm_start: Option<&[f64]>,
    params: &NormParams,
) -> Result<NormSolution, NormError> {
    let patch = Patch {
        grid,
        gap,
        warm_start,
    };
    let mut s = solve_patches(&[patch], prescribed, params)?;
    Ok(s.patches.pop().expect("one patch"))
}

/// Solves NORM for several patches on separate grids sharing one rigid approach; with a
/// prescribed force, F is the total over the patches.
pub fn solve_patches(
    patches: &[Patch<'_>],
    prescribed: Prescribed,
    params: &NormParams,
) -> Result<PatchesSolution, NormError> {
    cg::solve(patches, prescribed, params)
}
