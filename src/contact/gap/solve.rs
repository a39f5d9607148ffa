//! Solving at one position with grids grown until the solution lies inside them.

use super::field::GapField;
use super::problem::{ContactProblem, LatticePressure};
use super::ContactGeometry;
use crate::contact::norm::{PatchesSolution, Prescribed};
use crate::geometry::touch::RigidTouch;
use crate::{Error, Result};

impl ContactGeometry<'_> {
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
