//! The optimiser: argmin's trust-region method (Nocedal & Wright, *Numerical
//! Optimization*, 2nd ed., ch. 4) on the Gauss–Newton model ½‖W^{1/2}(r + J_u δ)‖² with
//! Steihaug's conjugate-gradient subproblem (which needs no positive definite Hessian, so
//! a field the data cannot determine does not stop it), stopped by [`Converged`]; when it
//! fails or ends no better than it started, argmin's Nelder–Mead simplex on the same cost.

use argmin::core::{
    Executor, IterState, Problem as ArgminProblem, Solver, State, TerminationReason,
    TerminationStatus, KV,
};
use argmin::solver::neldermead::NelderMead;
use argmin::solver::trustregion::{Steihaug, TrustRegion};

use super::problem::Problem;
use crate::{Error, Result};

/// Which optimiser found the optimum.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    TrustRegion,
    NelderMead,
}

impl Method {
    pub fn name(self) -> &'static str {
        match self {
            Method::TrustRegion => "trust region (Steihaug), Gauss–Newton Hessian",
            Method::NelderMead => "Nelder–Mead",
        }
    }
}

/// Iteration limits.
pub const MAX_TRUST_REGION_ITERS: u64 = 100;
pub const MAX_NELDER_MEAD_ITERS: u64 = 2000;
/// Stop when every |cos| between the weighted residual and a Jacobian column is below
/// this (MINPACK's `gtol`: the residual is orthogonal to the model's directions).
pub const GTOL: f64 = 1e-8;
/// ... or when ½S has not fallen by more than this fraction over [`STALL_ITERS`]
/// iterations.
pub const FTOL: f64 = 1e-12;
pub const STALL_ITERS: u64 = 6;

/// A solver with the stopping tests of least squares added.
#[derive(Clone)]
pub struct Converged<S> {
    inner: S,
    best: f64,
    since: u64,
}

type St = IterState<Vec<f64>, Vec<f64>, (), Vec<Vec<f64>>, (), f64>;

impl<'p, 'a, S> Solver<&'p Problem<'a>, St> for Converged<S>
where
    S: Solver<&'p Problem<'a>, St>,
{
    fn name(&self) -> &str {
        self.inner.name()
    }

    fn init(
        &mut self,
        problem: &mut ArgminProblem<&'p Problem<'a>>,
        state: St,
    ) -> std::result::Result<(St, Option<KV>), argmin::core::Error> {
        self.inner.init(problem, state)
    }

    fn next_iter(
        &mut self,
        problem: &mut ArgminProblem<&'p Problem<'a>>,
        state: St,
    ) -> std::result::Result<(St, Option<KV>), argmin::core::Error> {
        self.inner.next_iter(problem, state)
    }

    fn terminate(&mut self, state: &St) -> TerminationStatus {
        let cost = state.get_cost();
        if cost == 0.0 {
            return TerminationStatus::Terminated(TerminationReason::SolverConverged);
        }
        if let (Some(g), Some(h)) = (state.get_gradient(), state.get_hessian()) {
            let rn = (2.0 * cost).sqrt();
            let worst = g
                .iter()
                .enumerate()
                .map(|(i, g)| {
                    let cn = h[i][i].sqrt();
                    if cn > 0.0 {
                        g.abs() / (cn * rn)
                    } else {
                        0.0
                    }
                })
                .fold(0.0, f64::max);
            if worst < GTOL {
                return TerminationStatus::Terminated(TerminationReason::SolverConverged);
            }
        }
        if cost < self.best * (1.0 - FTOL) {
            self.best = cost;
            self.since = 0;
        } else {
            self.since += 1;
            if self.since >= STALL_ITERS {
                return TerminationStatus::Terminated(TerminationReason::SolverConverged);
            }
        }
        TerminationStatus::NotTerminated
    }
}

/// Minimises ½S from `u0` (by Nelder–Mead alone with `nelder_mead`); returns the best u,
/// the method that found it and its iterations.
pub fn minimise(
    problem: &Problem,
    u0: &[f64],
    nelder_mead: bool,
) -> Result<(Vec<f64>, Method, u64)> {
    let start_cost = argmin::core::CostFunction::cost(&problem, &u0.to_vec())
        .map_err(|e| Error::Numerical(format!("calibration start: {e}")))?;
    if !start_cost.is_finite() {
        return Err(Error::Numerical(
            "the track model cannot be evaluated at the start values".into(),
        ));
    }
    let tr = TrustRegion::new(Steihaug::<Vec<f64>, f64>::new())
        .with_radius(0.2)
        .and_then(|t| t.with_max_radius(1.0))
        .map_err(|e| Error::Numerical(e.to_string()))?;
    let solver = Converged {
        inner: tr,
        best: f64::INFINITY,
        since: 0,
    };
    let tr_result = if nelder_mead {
        Err(argmin::core::Error::msg("not used (--nelder-mead)"))
    } else {
        Executor::new(problem, solver)
            .configure(|s| s.param(u0.to_vec()).max_iters(MAX_TRUST_REGION_ITERS))
            .run()
    };
    if let Ok(res) = &tr_result {
        let st = &res.state;
        if let Some(u) = st.get_best_param() {
            if st.get_best_cost() < start_cost || start_cost == 0.0 {
                return Ok((u.clone(), Method::TrustRegion, st.get_iter()));
            }
        }
    }
    // Fallback: a simplex of the start and one step of 0.1 in each u.
    let mut simplex = vec![u0.to_vec()];
    for i in 0..u0.len() {
        let mut v = u0.to_vec();
        v[i] += 0.1;
        simplex.push(v);
    }
    let nm = NelderMead::new(simplex)
        .with_sd_tolerance(1e-10)
        .map_err(|e| Error::Numerical(e.to_string()))?;
    let res = Executor::new(problem, nm)
        .configure(|s| s.max_iters(MAX_NELDER_MEAD_ITERS))
        .run()
        .map_err(|e| {
            let why = match &tr_result {
                Err(t) => format!("trust region: {t}; Nelder–Mead: {e}"),
                Ok(_) => format!("Nelder–Mead: {e}"),
            };
            Error::Numerical(format!("calibration failed: {why}"))
        })?;
    let st = res.state;
    let u = st
        .get_best_param()
        .cloned()
        .ok_or_else(|| Error::Numerical("Nelder–Mead returned no point".into()))?;
    Ok((u, Method::NelderMead, st.get_iter()))
}
