//! Contact laws of the time loop: the patch forces at one position as a function of the
//! wheel's approach to the *envelope* (the higher rail, docs/model.md §5–7).
//!
//! At a position x the geometry gives each rail's rigid-touch height g_i(x) (the wheel
//! datum height at which it would just touch rail i; `None` where the rail is absent) and
//! the envelope g_env = max_i g_i. The time loop's unknown is the wheel's approach to the
//! envelope, δ = g_env − (wheel datum height under load) (> 0 in compression); rail i's own
//! approach is δ_i = δ − (g_env − g_i). A law returns the patch forces F_i and the slope
//! dS/dδ of their total S = Σ F_i, which the loop's Newton iteration uses (an estimate is
//! enough: the iteration is safeguarded by bisection).
//!
//! - [`HertzLaw`]: every rail a Hertz spring F_i = C_H·max(δ_i, 0)^{3/2} (tier 1).
//! - [`PerRailLaw`]: every rail its own force–approach curve F_i(x, δ_i) ([`RailForce`],
//!   e.g. a NORM contact table, `crate::contact::ContactTable`): the rapid load transfer
//!   from wing to nose is carried by the exact heights g_i(x), the slowly varying contact
//!   stiffness by the table.
//! - Anything else that implements [`ContactLaw`] (NORM solved at every step).
//!
//! Every law must be monotone non-decreasing in δ and zero for δ ≤ min_i(g_env − g_i)
//! (no rail touched): the loop's root is then unique.

use crate::contact::HertzContact;
use crate::Result;

/// Patch forces and the slope of their total at one evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactEval {
    /// `[wing, nose]` forces (N, ≥ 0); NaN where that rail is absent.
    pub patch: [f64; 2],
    /// Σ of the present patches (N).
    pub total: f64,
    /// d(total)/dδ (N/m), ≥ 0.
    pub slope: f64,
}

impl ContactEval {
    fn from_patches(patch: [f64; 2], slope: f64) -> Self {
        let total = patch.iter().filter(|f| !f.is_nan()).sum();
        Self {
            patch,
            total,
            slope,
        }
    }
}

/// A contact law (module docs).
pub trait ContactLaw {
    /// The patch forces at x, `heights` = the rails' rigid-touch heights there (m), for the
    /// approach δ to the envelope (m).
    fn evaluate(&mut self, x: f64, heights: &[Option<f64>; 2], delta: f64) -> Result<ContactEval>;
}

/// The envelope (higher rail) of the heights, if any rail is present.
pub fn envelope(heights: &[Option<f64>; 2]) -> Option<f64> {
    match heights {
        [Some(a), Some(b)] => Some(a.max(*b)),
        [a, b] => a.or(*b),
    }
}

/// Tier 1: a Hertz spring on every rail.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HertzLaw(pub HertzContact);

impl ContactLaw for HertzLaw {
    fn evaluate(&mut self, _x: f64, heights: &[Option<f64>; 2], delta: f64) -> Result<ContactEval> {
        let Some(env) = envelope(heights) else {
            return Ok(ContactEval::from_patches([f64::NAN; 2], 0.0));
        };
        let mut slope = 0.0;
        let patch = heights.map(|g| match g {
            Some(g) => {
                let d = delta - (env - g);
                slope += self.0.stiffness(d);
                self.0.force(d)
            }
            None => f64::NAN,
        });
        Ok(ContactEval::from_patches(patch, slope))
    }
}

/// A per-rail force–approach relation F_i(x, δ_i).
pub trait RailForce: Send + Sync {
    /// Force (N) and dF/dδ (N/m) of rail `rail` (0 wing, 1 nose) at x for its own approach
    /// δ_i (m); zero for δ_i ≤ 0. `None` where the relation has no such rail.
    fn rail_force(&self, rail: usize, x: f64, delta: f64) -> Option<(f64, f64)>;
}

/// Every rail its own [`RailForce`] curve, driven by its own approach δ_i.
#[derive(Clone, Copy)]
pub struct PerRailLaw<'a>(pub &'a dyn RailForce);

impl ContactLaw for PerRailLaw<'_> {
    fn evaluate(&mut self, x: f64, heights: &[Option<f64>; 2], delta: f64) -> Result<ContactEval> {
        let Some(env) = envelope(heights) else {
            return Ok(ContactEval::from_patches([f64::NAN; 2], 0.0));
        };
        let mut slope = 0.0;
        let mut patch = [f64::NAN; 2];
        for (i, g) in heights.iter().enumerate() {
            let Some(g) = g else { continue };
            let d = delta - (env - g);
            let (f, s) = if d > 0.0 {
                self.0.rail_force(i, x, d).ok_or_else(|| {
                    crate::Error::Numerical(format!(
                        "the contact table has no {} rail at x = {x} m, but the geometry has",
                        ["wing", "nose"][i]
                    ))
                })?
            } else {
                (0.0, 0.0)
            };
            patch[i] = f;
            slope += s;
        }
        Ok(ContactEval::from_patches(patch, slope))
    }
}

impl RailForce for crate::contact::ContactTable {
    fn rail_force(&self, rail: usize, x: f64, delta: f64) -> Option<(f64, f64)> {
        crate::contact::ContactTable::rail_force(self, rail, x, delta)
    }
}

/// NORM solved at every evaluation (`contact.per_step = true`): all patches on their
/// grids, the elastic interaction of close patches included, warm-started from the
/// previous solve ([`crate::contact::static_solve::PerStepSolver`]). The solver measures
/// the approach from the exact rigid touch of the envelope at x; the loop's δ is measured
/// from the interpolated heights it reads, so the solver is given the wheel datum height
/// Z = g_env − δ, which both agree on.
pub struct NormPerStep<'a> {
    pub solver: crate::contact::static_solve::PerStepSolver<'a>,
    /// Solves done (each is one NORM problem).
    pub solves: usize,
}

impl ContactLaw for NormPerStep<'_> {
    fn evaluate(&mut self, x: f64, heights: &[Option<f64>; 2], delta: f64) -> Result<ContactEval> {
        let Some(env) = envelope(heights) else {
            return Ok(ContactEval::from_patches([f64::NAN; 2], 0.0));
        };
        // The wheel datum height Z = env − δ, solved from the exact touch (one search).
        self.solves += 1;
        let s = self.solver.solve_datum_height(x, env - delta)?;
        let patch = std::array::from_fn(|i| {
            if heights[i].is_some() {
                s.rails[i].force_n
            } else {
                f64::NAN
            }
        });
        Ok(ContactEval::from_patches(
            patch,
            s.stiffness_n_per_m.max(0.0),
        ))
    }
}

/// The approach δ (m) at which the law carries `force` at x: bisection on a bracket grown
/// from `guess` (the law is monotone), to 10⁻¹² relative.
pub fn approach_for_force(
    law: &mut dyn ContactLaw,
    x: f64,
    heights: &[Option<f64>; 2],
    force: f64,
    guess: f64,
) -> Result<f64> {
    let mut hi = guess.max(1e-9);
    let mut lo = 0.0;
    let mut grow = 0;
    while law.evaluate(x, heights, hi)?.total < force {
        lo = hi;
        hi *= 2.0;
        grow += 1;
        if grow > 60 || !hi.is_finite() {
            return Err(crate::Error::Numerical(format!(
                "no approach carries {force} N at x = {x} m (the contact law stays below it)"
            )));
        }
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if law.evaluate(x, heights, mid)?.total < force {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-12 * hi {
            break;
        }
    }
    Ok(0.5 * (lo + hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Linear;
    impl RailForce for Linear {
        fn rail_force(&self, rail: usize, _x: f64, d: f64) -> Option<(f64, f64)> {
            let k = [1e9, 2e9][rail];
            Some((k * d.max(0.0), if d > 0.0 { k } else { 0.0 }))
        }
    }

    #[test]
    fn per_rail_law_drives_each_rail_by_its_own_approach() {
        let mut law = PerRailLaw(&Linear);
        // Nose 30 µm below the wing: at δ = 50 µm the nose's own approach is 20 µm.
        let e = law
            .evaluate(0.0, &[Some(1e-3), Some(1e-3 - 30e-6)], 50e-6)
            .unwrap();
        assert!((e.patch[0] - 5e4).abs() < 1e-6 && (e.patch[1] - 4e4).abs() < 1e-6);
        assert!((e.total - 9e4).abs() < 1e-6 && e.slope == 3e9);
        let e = law.evaluate(0.0, &[None, Some(0.0)], 1e-5).unwrap();
        assert!(e.patch[0].is_nan() && (e.total - 2e4).abs() < 1e-9);
    }

    #[test]
    fn hertz_law_equals_the_hertz_spring_and_inverts() {
        let h = HertzContact::from_linear_stiffness(1e5, 1.44e9).unwrap();
        let mut law = HertzLaw(h);
        let e = law
            .evaluate(0.0, &[Some(0.0), None], h.static_approach())
            .unwrap();
        assert!((e.total - 1e5).abs() < 1e-6 * 1e5);
        assert!((e.slope - 1.44e9).abs() < 1e-6 * 1.44e9);
        let d = approach_for_force(&mut law, 0.0, &[Some(0.0), None], 1e5, 1e-6).unwrap();
        assert!((d / h.static_approach() - 1.0).abs() < 1e-10);
    }
}
