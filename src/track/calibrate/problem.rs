//! The calibration as a least-squares problem on q = ln p: residuals, their Jacobian by
//! finite differences, and the argmin interfaces (cost ½·Σw r², gradient J_uᵀWr and the
//! Gauss–Newton Hessian J_uᵀWJ_u on the unbounded variables u of [`super::params`]).

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use argmin::core::{CostFunction, Gradient, Hessian};
use rayon::prelude::*;

use super::measured::Measured;
use super::objective::{band_weights, residuals_into};
use super::params::{apply, Param};
use super::response::{responses, track_of, Grid, Positions};
use crate::study::TrackConfig;
use crate::track::SectionShape;
use crate::Result;

/// Relative step of the forward differences in q (ln p).
pub const STEP_FORWARD: f64 = 1e-6;
/// Step of the central differences at the optimum.
pub const STEP_CENTRAL: f64 = 1e-4;

/// A linearisation: the point u, the columns ∂r/∂q and the residuals r there.
type Linearised = (Vec<f64>, Vec<Vec<f64>>, Vec<f64>);

/// Everything a model evaluation needs.
pub struct Problem<'a> {
    pub base: &'a TrackConfig,
    pub shape: &'a SectionShape,
    pub params: &'a [Param],
    pub measured: &'a [Measured],
    pub at: &'a [Positions],
    pub phase: bool,
    pub grid: Grid,
    /// Weight of each residual (same order as [`Problem::residuals`]).
    pub weights: Vec<f64>,
    /// Model evaluations so far (one evaluation: every response at every frequency).
    pub evaluations: AtomicUsize,
    /// Last Jacobian (u, J_q, r) for the gradient and Hessian at the same point.
    last: Mutex<Option<Linearised>>,
}

impl<'a> Problem<'a> {
    pub fn new(
        base: &'a TrackConfig,
        shape: &'a SectionShape,
        params: &'a [Param],
        measured: &'a [Measured],
        at: &'a [Positions],
        phase: bool,
    ) -> Self {
        let freqs: Vec<&[f64]> = measured.iter().map(|m| m.freq_hz.as_slice()).collect();
        let grid = Grid::new(&freqs);
        let mut weights = Vec::new();
        for m in measured {
            let (_, w) = band_weights(&m.freq_hz);
            weights.extend_from_slice(&w);
            if phase {
                weights.extend_from_slice(&w);
            }
        }
        Problem {
            base,
            shape,
            params,
            measured,
            at,
            phase,
            grid,
            weights,
            evaluations: AtomicUsize::new(0),
            last: Mutex::new(None),
        }
    }

    /// The model's responses at q.
    pub fn model(&self, q: &[f64]) -> Result<Vec<Vec<num_complex::Complex64>>> {
        self.evaluations.fetch_add(1, Ordering::Relaxed);
        let cfg = apply(self.base, self.params, q);
        let shape = self
            .shape
            .clone()
            .scaled(cfg.panel_section_scale, "track calibrate")?;
        let track = track_of(&cfg, &shape)?;
        responses(&track, &self.grid, self.at)
    }

    /// Residuals (dB) at q: per response its magnitudes, then its phases when fitted.
    pub fn residuals(&self, q: &[f64]) -> Result<Vec<f64>> {
        let model = self.model(q)?;
        let mut r = Vec::with_capacity(self.weights.len());
        for (h, m) in model.iter().zip(self.measured) {
            residuals_into(h, m, self.phase, &mut r);
        }
        Ok(r)
    }

    /// S = Σ w r².
    pub fn objective(&self, r: &[f64]) -> f64 {
        r.iter().zip(&self.weights).map(|(r, w)| w * r * r).sum()
    }

    /// Columns ∂r/∂q_j by forward (or central) differences, in parallel over j.
    pub fn jacobian(&self, q: &[f64], r0: &[f64], central: bool) -> Result<Vec<Vec<f64>>> {
        (0..q.len())
            .into_par_iter()
            .map(|j| {
                let shifted = |h: f64| {
                    let mut qq = q.to_vec();
                    qq[j] += h;
                    self.residuals(&qq)
                };
                if central {
                    let (a, b) = (shifted(STEP_CENTRAL)?, shifted(-STEP_CENTRAL)?);
                    Ok(a.iter()
                        .zip(&b)
                        .map(|(a, b)| (a - b) / (2.0 * STEP_CENTRAL))
                        .collect())
                } else {
                    let a = shifted(STEP_FORWARD)?;
                    Ok(a.iter()
                        .zip(r0)
                        .map(|(a, b)| (a - b) / STEP_FORWARD)
                        .collect())
                }
            })
            .collect()
    }

    pub fn q_of_u(&self, u: &[f64]) -> Vec<f64> {
        self.params
            .iter()
            .zip(u)
            .map(|(p, &u)| p.q_of_u(u))
            .collect()
    }

    /// (J_q, r) at u, cached for the gradient and Hessian of one point.
    fn linearised(&self, u: &[f64]) -> Result<(Vec<Vec<f64>>, Vec<f64>)> {
        if let Some((lu, j, r)) = self.last.lock().expect("not poisoned").as_ref() {
            if lu.as_slice() == u {
                return Ok((j.clone(), r.clone()));
            }
        }
        let q = self.q_of_u(u);
        let r = self.residuals(&q)?;
        let j = self.jacobian(&q, &r, false)?;
        *self.last.lock().expect("not poisoned") = Some((u.to_vec(), j.clone(), r.clone()));
        Ok((j, r))
    }

    /// Columns ∂r/∂u_j = ∂r/∂q_j · dq_j/du_j.
    fn jacobian_u(&self, u: &[f64]) -> Result<(Vec<Vec<f64>>, Vec<f64>)> {
        let (mut j, r) = self.linearised(u)?;
        for (col, (p, &u)) in j.iter_mut().zip(self.params.iter().zip(u)) {
            let d = p.dq_du(u);
            col.iter_mut().for_each(|v| *v *= d);
        }
        Ok((j, r))
    }
}

impl CostFunction for &Problem<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    /// ½ S at u (a model that cannot be evaluated there costs +∞: the step is refused).
    fn cost(&self, u: &Vec<f64>) -> std::result::Result<f64, argmin::core::Error> {
        match self.residuals(&self.q_of_u(u)) {
            Ok(r) => Ok(0.5 * self.objective(&r)),
            Err(crate::Error::Numerical(_)) => Ok(f64::INFINITY),
            Err(e) => Err(e.into()),
        }
    }
}

impl Gradient for &Problem<'_> {
    type Param = Vec<f64>;
    type Gradient = Vec<f64>;

    fn gradient(&self, u: &Vec<f64>) -> std::result::Result<Vec<f64>, argmin::core::Error> {
        let (j, r) = self.jacobian_u(u)?;
        Ok(j.iter()
            .map(|c| {
                c.iter()
                    .zip(&r)
                    .zip(&self.weights)
                    .map(|((c, r), w)| w * c * r)
                    .sum()
            })
            .collect())
    }
}

impl Hessian for &Problem<'_> {
    type Param = Vec<f64>;
    type Hessian = Vec<Vec<f64>>;

    fn hessian(&self, u: &Vec<f64>) -> std::result::Result<Vec<Vec<f64>>, argmin::core::Error> {
        let (j, _) = self.jacobian_u(u)?;
        Ok(gram(&j, &self.weights))
    }
}

/// JᵀWJ of the columns `j`.
pub fn gram(j: &[Vec<f64>], w: &[f64]) -> Vec<Vec<f64>> {
    j.iter()
        .map(|a| {
            j.iter()
                .map(|b| a.iter().zip(b).zip(w).map(|((a, b), w)| w * a * b).sum())
                .collect()
        })
        .collect()
}
