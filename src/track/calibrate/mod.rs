//! Track calibration: the `[track]` fields that make the model reproduce measured point and
//! transfer responses (a hammer test), by weighted least squares on the log magnitude
//! (optionally the phase), with bounds, standard errors, correlations and what the data
//! cannot determine (docs/calibration.md).
//!
//! - [`measured`]: the measured tables (CSV or Parquet) and their checks;
//! - [`params`]: the fittable fields, bounds and the bounded transformation;
//! - [`response`]: the model's responses, one factorisation per frequency for all;
//! - [`objective`]: residuals and the one-third octave weights;
//! - [`problem`]: the least-squares problem for argmin, Jacobian by differences;
//! - [`solve`]: trust region (Steihaug), Nelder–Mead as a fallback;
//! - [`stats`]: covariance and identifiability from the Jacobian at the optimum;
//! - [`synthetic`]: a model response with seeded noise (the worked example's data).

pub mod measured;
pub mod objective;
pub mod params;
pub mod problem;
pub mod response;
pub mod solve;
pub mod stats;
pub mod synthetic;

use std::path::Path;

use num_complex::Complex64 as C64;

pub use measured::{Measured, Quantity};
pub use params::{Param, FIELDS};
pub use response::Positions;
pub use solve::Method;
pub use stats::Uncertainty;

use crate::spectral::ThirdOctave;
use crate::study::{TrackConfig, TrackKind};
use crate::track::{SectionShape, TrackModel};
use crate::{Error, Result};

/// What to fit.
#[derive(Debug, Clone)]
pub struct Calibration<'a> {
    /// The study's `[track]` table: the start values and every field not fitted.
    pub track: &'a TrackConfig,
    /// The study file's folder (resolves `track.section_table`) and name (errors).
    pub study_dir: &'a Path,
    pub origin: &'a str,
    /// Fitted field names (empty: [`params::default_fields`]).
    pub fit: Vec<String>,
    /// Bounds (field, lo, hi) in the field's units.
    pub bounds: Vec<(String, f64, f64)>,
    /// The measured responses, each with where it was excited and read.
    pub responses: Vec<(Measured, Positions)>,
    /// Fit the phase as well as the log magnitude.
    pub phase: bool,
    /// Minimise by Nelder–Mead alone (else trust region, Nelder–Mead as its fallback).
    pub nelder_mead: bool,
}

/// The fit residual of one band of one response.
#[derive(Debug, Clone, PartialEq)]
pub struct BandResidual {
    pub band: ThirdOctave,
    pub points: usize,
    /// RMS of 20 lg(|H_m|/|H|) over the band's points (dB).
    pub rms_magnitude_db: f64,
    /// RMS of the phase difference (degrees), when the file gives the phase.
    pub rms_phase_deg: Option<f64>,
}

/// One response: the measurement, the model at the start and at the optimum.
#[derive(Debug, Clone)]
pub struct FittedResponse {
    pub measured: Measured,
    pub at: Positions,
    pub start: Vec<C64>,
    pub fitted: Vec<C64>,
    pub bands: Vec<BandResidual>,
}

/// The outcome of a calibration.
#[derive(Debug, Clone)]
pub struct Fit {
    pub params: Vec<Param>,
    /// Fitted values in the fields' units.
    pub values: Vec<f64>,
    /// Whether each fitted value is within 10⁻³ of its log range of a bound.
    pub at_bound: Vec<bool>,
    pub uncertainty: Uncertainty,
    pub method: Method,
    pub iterations: u64,
    /// Model evaluations (each: every response at every frequency).
    pub evaluations: usize,
    /// Objective S at the start and at the optimum (dB², weighted).
    pub objective_start: f64,
    pub objective: f64,
    /// Frequencies the model was evaluated at (the union of the responses').
    pub frequencies: usize,
    pub responses: Vec<FittedResponse>,
    /// The `[track]` table with the fitted values.
    pub track: TrackConfig,
}

impl Fit {
    /// Standard error of fitted value i in its units (NaN when not identifiable).
    pub fn standard_error(&self, i: usize) -> f64 {
        self.values[i] * self.uncertainty.relative_se(i)
    }
}

/// Checks the positions of each response against the track; the error names the file.
fn check_positions(track: &TrackModel, responses: &[(Measured, Positions)]) -> Result<()> {
    for (m, p) in responses {
        match track {
            TrackModel::Lumped(_) => {
                if p.x_excitation != p.x_response {
                    return Err(Error::input(
                        &m.file,
                        "--response-x",
                        "a lumped track has a single point: transfer responses need \
                         track.kind = \"fe\"",
                    ));
                }
            }
            TrackModel::Fe(t) => {
                let (lo, hi) = (t.nodes_x[1], t.nodes_x[t.nodes_x.len() - 2]);
                for (opt, x) in [("--x", p.x_excitation), ("--response-x", p.x_response)] {
                    if !(x.is_finite() && (lo..=hi).contains(&x)) {
                        return Err(Error::input(
                            &m.file,
                            opt,
                            format!("{x} m is outside the rail ({lo:.3} … {hi:.3} m)"),
                        ));
                    }
                }
            }
        }
    }
    Ok(())
}

/// Per-band RMS residuals of one response.
pub fn band_residuals(model: &[C64], m: &Measured) -> Vec<BandResidual> {
    let (bands, _) = objective::band_weights(&m.freq_hz);
    let mut out: Vec<BandResidual> = Vec::new();
    let mut i = 0;
    while i < bands.len() {
        let b = bands[i];
        let end = (i..bands.len())
            .find(|&k| bands[k] != b)
            .unwrap_or(bands.len());
        let n = end - i;
        let mag: f64 = (i..end)
            .map(|k| (20.0 * (model[k].norm() / m.magnitude[k]).log10()).powi(2))
            .sum::<f64>()
            / n as f64;
        let ph = m.phase.as_ref().map(|ph| {
            ((i..end)
                .map(|k| objective::wrap(model[k].arg() - ph[k]).to_degrees().powi(2))
                .sum::<f64>()
                / n as f64)
                .sqrt()
        });
        out.push(BandResidual {
            band: b,
            points: n,
            rms_magnitude_db: mag.sqrt(),
            rms_phase_deg: ph,
        });
        i = end;
    }
    out
}

/// Fits the track (module doc).
pub fn calibrate(c: &Calibration) -> Result<Fit> {
    if c.responses.is_empty() {
        return Err(Error::input(
            "command line",
            "--measured",
            "no measured response given",
        ));
    }
    let fit_names: Vec<String> = if c.fit.is_empty() {
        params::default_fields(c.track.kind)
            .into_iter()
            .map(String::from)
            .collect()
    } else {
        c.fit.clone()
    };
    let params = params::params(c.track, c.origin, &fit_names, &c.bounds)?;
    // The panel's shape as given (scale 1); each evaluation scales it by its own
    // `panel_section_scale`, which may be a fitted field.
    let shape = match c.track.kind {
        TrackKind::Fe => {
            let unscaled = TrackConfig {
                panel_section_scale: 1.0,
                ..c.track.clone()
            };
            SectionShape::from_config(&unscaled, c.study_dir, c.origin)?
        }
        TrackKind::Lumped => SectionShape::uniform(),
    };
    let start_shape = shape
        .clone()
        .scaled(c.track.panel_section_scale, c.origin)?;
    let start_track = response::track_of(c.track, &start_shape).map_err(|e| e.in_file(c.origin))?;
    check_positions(&start_track, &c.responses)?;
    for (m, _) in &c.responses {
        if m.freq_hz.len() < 2 {
            return Err(Error::input(
                &m.file,
                "column freq_hz",
                format!(
                    "{} frequencies within --fmin … --fmax: at least 2 are needed",
                    m.freq_hz.len()
                ),
            ));
        }
        if c.phase && m.phase.is_none() {
            return Err(Error::input(
                &m.file,
                "column phase_deg",
                "missing: --phase fits the phase, and this file has only magnitude_db \
                 (add phase_deg, or give re, im)",
            ));
        }
    }
    let measured: Vec<Measured> = c.responses.iter().map(|r| r.0.clone()).collect();
    let at: Vec<Positions> = c.responses.iter().map(|r| r.1).collect();
    let problem = problem::Problem::new(c.track, &shape, &params, &measured, &at, c.phase);
    let n_res = problem.weights.len();
    if n_res <= params.len() {
        return Err(Error::input(
            "command line",
            "--measured",
            format!(
                "{n_res} residuals for {} fitted fields: more measured points are needed",
                params.len()
            ),
        ));
    }
    let q0: Vec<f64> = params.iter().map(|p| p.start.ln()).collect();
    let u0: Vec<f64> = params.iter().map(|p| p.u_of(p.start)).collect();
    let r_start = problem.residuals(&q0)?;
    let (u, method, iterations) = solve::minimise(&problem, &u0, c.nelder_mead)?;
    let q = problem.q_of_u(&u);
    let r = problem.residuals(&q)?;
    let j = problem.jacobian(&q, &r, true)?;
    let names: Vec<&str> = params.iter().map(|p| p.field.name).collect();
    let uncertainty = stats::uncertainty(&j, &problem.weights, &r, &names)?;
    let values: Vec<f64> = q.iter().map(|q| q.exp()).collect();
    let at_bound = params
        .iter()
        .zip(&values)
        .map(|(p, &v)| p.at_bound(v))
        .collect();
    let start_model = problem.model(&q0)?;
    let fitted_model = problem.model(&q)?;
    let responses = c
        .responses
        .iter()
        .zip(start_model.into_iter().zip(fitted_model))
        .map(|((m, p), (s, f))| FittedResponse {
            bands: band_residuals(&f, m),
            measured: m.clone(),
            at: *p,
            start: s,
            fitted: f,
        })
        .collect();
    Ok(Fit {
        objective_start: problem.objective(&r_start),
        objective: problem.objective(&r),
        frequencies: problem.grid.freq_hz.len(),
        evaluations: problem
            .evaluations
            .load(std::sync::atomic::Ordering::Relaxed),
        track: params::apply(c.track, &params, &q),
        params,
        values,
        at_bound,
        uncertainty,
        method,
        iterations,
        responses,
    })
}

/// The `[track]` table of the fitted values as TOML, with the standard errors and the
/// fields not identifiable as comments above it.
pub fn fitted_toml(fit: &Fit, study: &str) -> Result<String> {
    #[derive(serde::Serialize)]
    struct Table<'a> {
        track: &'a TrackConfig,
    }
    let body = toml::to_string(&Table { track: &fit.track })
        .map_err(|e| Error::Store(format!("fitted [track] table: {e}")))?;
    let mut head = format!(
        "# [track] fitted by `railimpact track calibrate` to {} measured response(s), \
         start values from {study}.\n# Fitted fields (value ± standard error):\n",
        fit.responses.len()
    );
    for (i, p) in fit.params.iter().enumerate() {
        let u = &fit.uncertainty;
        let note = if u.identifiable[i] {
            format!("{:.6} ± {:.3}", fit.values[i], fit.standard_error(i))
        } else {
            format!("{:.6}, NOT IDENTIFIABLE: {}", fit.values[i], u.why_not[i])
        };
        let bound = if fit.at_bound[i] { " (at a bound)" } else { "" };
        head.push_str(&format!("#   {} = {note}{bound}\n", p.field.name));
    }
    Ok(head + &body)
}
