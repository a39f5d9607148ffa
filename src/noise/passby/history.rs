//! The receiver's mean square per band and slot during a pass-by: the impacts of the axles
//! and the rolling noise of the moving train (module doc of [`super`]).

use super::envelope::BandEnvelope;
use super::PassBySource;
use crate::noise::setup::NoiseSetup;
use crate::study::Train;
use std::f64::consts::PI;

/// The slots of a pass-by: $t_j = t_0 + jh$, slot j = $[t_j, t_j + h)$.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    pub t0_s: f64,
    pub step_s: f64,
    pub len: usize,
}

impl Grid {
    /// The slot holding time t (may be outside the grid).
    pub fn slot_of(&self, t_s: f64) -> i64 {
        ((t_s - self.t0_s) / self.step_s).floor() as i64
    }
    /// The start of slot j (s).
    pub fn start_s(&self, j: usize) -> f64 {
        self.t0_s + j as f64 * self.step_s
    }
}

/// Per band (outer) and slot (inner) slot-mean squares (Pa²) of the impacts and of the
/// rolling noise.
#[derive(Debug, Clone, PartialEq)]
pub struct BandHistory {
    pub impact: Vec<Vec<f64>>,
    pub rolling: Vec<Vec<f64>>,
}

/// Adds each axle's impact: band b's energy $E_b$ spread over the slots as its envelope says,
/// starting at the slot of the axle's impact moment $t_a$.
pub fn impacts(
    grid: &Grid,
    impact_times_s: &[f64],
    energy_pa2s: &[f64],
    envelopes: &[BandEnvelope],
) -> Vec<Vec<f64>> {
    let mut out = vec![vec![0.0; grid.len]; energy_pa2s.len()];
    for ((series, e), env) in out.iter_mut().zip(energy_pa2s).zip(envelopes) {
        let per_slot = e / grid.step_s;
        for &t in impact_times_s {
            let origin = grid.slot_of(t) + env.first_slot;
            for (i, f) in env.fractions.iter().enumerate() {
                let j = origin + i as i64;
                if j >= 0 && (j as usize) < grid.len {
                    series[j as usize] += per_slot * f;
                }
            }
        }
    }
    out
}

/// The rolling noise of the moving train: every axle a point source (one per rail for the
/// track, one per wheel) moving with it, $x_a(t) = V(t - t_a)$ along the track from the
/// receiver's foot point. From the stationary line level of the nominal train (the model's
/// rolling noise, $\overline{p^2}_{line} = \frac{\rho_0c_0Q n'}{4} W\sum_c 1/d_c$) the
/// axle's contribution is
/// $$ p^2_a(t) = \frac{\overline{p^2}_{line}}{\pi n' \sum_c 1/d_c}\sum_c \frac{1}{d_c^2 + x_a^2}, $$
/// which integrates over an infinite line of n′ axles per metre back to the line level.
/// Evaluated at the middle of each slot.
pub fn rolling(
    grid: &Grid,
    source: &PassBySource,
    train: &Train,
    speed_m_s: f64,
    setup: &NoiseSetup,
) -> Vec<Vec<f64>> {
    let g = setup.half_gauge;
    let rail_d = [setup.distance_from(g, 0.0), setup.distance_from(-g, 0.0)];
    let wheel_d = [
        setup.distance_from(g, setup.wheel.radius),
        setup.distance_from(-g, setup.wheel.radius),
    ];
    let n_line = setup.axles_per_m;
    // Per slot, Σ_a Σ_c 1/(d_c² + x_a²) for the track and for the wheels.
    let shape = |d: [f64; 2]| -> Vec<f64> {
        let norm = PI * n_line * (1.0 / d[0] + 1.0 / d[1]);
        (0..grid.len)
            .map(|j| {
                let t = grid.start_s(j) + 0.5 * grid.step_s;
                train
                    .axles_m
                    .iter()
                    .map(|s| {
                        let x = speed_m_s * t - s;
                        1.0 / (d[0] * d[0] + x * x) + 1.0 / (d[1] * d[1] + x * x)
                    })
                    .sum::<f64>()
                    / norm
            })
            .collect()
    };
    let (track_shape, wheel_shape) = (shape(rail_d), shape(wheel_d));
    source
        .rolling_track_p2
        .iter()
        .zip(&source.rolling_wheel_p2)
        .map(|(pt, pw)| {
            track_shape
                .iter()
                .zip(&wheel_shape)
                .map(|(st, sw)| pt * st + pw * sw)
                .collect()
        })
        .collect()
}
