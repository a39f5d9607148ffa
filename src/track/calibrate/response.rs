//! The model's responses at the measured points: for every frequency of any response, the
//! dynamic stiffness D(ω) = K + jωC − ω²M is factored once (banded LU) and each distinct
//! excitation column D⁻¹e_j is solved once; every response (point or transfer) reads its
//! response degree of freedom from those columns. Frequencies run in parallel; each is
//! independent, so the result does not depend on the thread count.

use num_complex::Complex64 as C64;
use rayon::prelude::*;

use super::measured::Quantity;
use crate::study::TrackConfig;
use crate::track::{FeTrack, SectionShape, TrackModel};
use crate::{Error, Result};

/// Where one response is excited and read, and what it is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Positions {
    /// Excitation position (m from the TCP).
    pub x_excitation: f64,
    /// Response position (m from the TCP).
    pub x_response: f64,
    pub quantity: Quantity,
}

/// The frequency grid of all responses and, per response, the indices of its points in it.
#[derive(Debug, Clone)]
pub struct Grid {
    /// Union of the responses' frequencies (Hz), increasing.
    pub freq_hz: Vec<f64>,
    pub index: Vec<Vec<usize>>,
}

impl Grid {
    pub fn new(per_response: &[&[f64]]) -> Self {
        let mut all: Vec<f64> = per_response
            .iter()
            .flat_map(|f| f.iter().copied())
            .collect();
        all.sort_by(f64::total_cmp);
        all.dedup();
        let index = per_response
            .iter()
            .map(|f| {
                f.iter()
                    .map(|v| all.binary_search_by(|a| a.total_cmp(v)).expect("in union"))
                    .collect()
            })
            .collect();
        Grid {
            freq_hz: all,
            index,
        }
    }
}

/// Builds the track of `cfg` with a section shape already read.
pub fn track_of(cfg: &TrackConfig, shape: &SectionShape) -> Result<TrackModel> {
    Ok(match cfg.kind {
        crate::study::TrackKind::Lumped => TrackModel::Lumped(crate::track::LumpedTrack {
            mass: cfg.lumped_mass_kg,
            stiffness: cfg.lumped_stiffness_mn_per_m * 1e6,
            damping: cfg.lumped_damping_kns_per_m * 1e3,
        }),
        crate::study::TrackKind::Fe => TrackModel::Fe(Box::new(FeTrack::build(cfg, shape)?)),
    })
}

/// The responses (in their quantities) of `track` at `grid`: one vector per response, at
/// that response's frequencies.
pub fn responses(track: &TrackModel, grid: &Grid, at: &[Positions]) -> Result<Vec<Vec<C64>>> {
    let two_pi = 2.0 * std::f64::consts::PI;
    // All responses at every grid frequency (receptance), then picked.
    let per_freq: Vec<Vec<C64>> = match track {
        TrackModel::Lumped(l) => grid
            .freq_hz
            .iter()
            .map(|&f| vec![l.receptance(two_pi * f); at.len()])
            .collect(),
        TrackModel::Fe(t) => {
            let dof = |x: f64| t.w_dof[t.nearest_node(x)].expect("interior node");
            let mut exc: Vec<usize> = at.iter().map(|p| dof(p.x_excitation)).collect();
            exc.sort_unstable();
            exc.dedup();
            let reads: Vec<(usize, usize)> = at
                .iter()
                .map(|p| {
                    let e = exc.binary_search(&dof(p.x_excitation)).expect("listed");
                    (e, dof(p.x_response))
                })
                .collect();
            let lowest = reads.iter().map(|r| r.1).min().unwrap_or(0);
            grid.freq_hz
                .par_iter()
                .map(|&f| -> Result<Vec<C64>> {
                    let lu = t.factor(two_pi * f)?;
                    let mut cols = vec![vec![C64::new(0.0, 0.0); t.ndof()]; exc.len()];
                    for (j, col) in exc.iter().zip(cols.iter_mut()) {
                        lu.solve_unit_into(*j, lowest, col);
                    }
                    Ok(reads.iter().map(|&(e, i)| cols[e][i]).collect())
                })
                .collect::<Result<_>>()?
        }
    };
    let mut out = Vec::with_capacity(at.len());
    for (k, p) in at.iter().enumerate() {
        let v: Vec<C64> = grid.index[k]
            .iter()
            .map(|&i| {
                let om = two_pi * grid.freq_hz[i];
                p.quantity.from_receptance(per_freq[i][k], om)
            })
            .collect();
        if let Some(bad) = v
            .iter()
            .position(|h| !h.norm().is_finite() || h.norm() == 0.0)
        {
            return Err(Error::Numerical(format!(
                "track response {k} is {} at {} Hz",
                v[bad], grid.freq_hz[grid.index[k][bad]]
            )));
        }
        out.push(v);
    }
    Ok(out)
}
