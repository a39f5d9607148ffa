//! Sound power of rail, sleepers and wheel per mean-square contact force, at one frequency
//! (docs/model.md §9), and the contact force per roughness.
//!
//! With the contact force F (rms) at $x_0$, the track quantities of a
//! [`TrackPoint`] and ω = 2πf:
//! - rail: $W_R = \rho_0c_0\,\sigma_R P_R\,\omega^2 I_R\,\overline{F^2}$
//!   (= $\rho_0c_0\sigma_R P_R\overline{v_0^2}\,(2\cdot4.343/\Delta)$ with Δ from the energy
//!   method), σ_R of the equivalent cylinder at $ka_R$;
//! - sleepers: $W_S = \rho_0c_0\,\sigma_S S_S\,\omega^2 \Sigma_S\,\overline{F^2}$, the sum over
//!   the model's half sleepers of $|v_{S,n}|^2 = |T_{S,n} v_R(x_n)|^2$, σ_S of the baffled
//!   rectangular piston $S_S = l\times b$;
//! - wheel: [`WheelDynamics::power_per_force2`].
//!
//! Contact force per unit roughness: $H_{rF} = 1/(\alpha_R + \alpha_W + 1/k_H)$
//! ([`super::force_per_roughness`]).

use super::decay::{TrackPoint, TrackResponse};
use super::propagation::decaying_line_factor;
use super::radiation::{baffled_rectangle_efficiency, cylinder_dipole_efficiency, wavenumber};
use super::setup::NoiseSetup;
use super::wheel_modes::WheelDynamics;
use num_complex::Complex64 as C64;
use std::f64::consts::PI;

/// Radiated powers per mean-square contact force (W/N²).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PowerPerForce {
    pub rail: f64,
    pub sleeper: f64,
    pub wheel: f64,
}

impl PowerPerForce {
    /// Rail plus sleepers.
    pub fn track(&self) -> f64 {
        self.rail + self.sleeper
    }
}

/// The track's two power-per-force terms (rail, sleepers) at `point.frequency_hz`.
pub fn track_power_per_force2(point: &TrackPoint, setup: &NoiseSetup) -> (f64, f64) {
    let f = point.frequency_hz;
    let (omega, k) = (2.0 * PI * f, wavenumber(f, setup.c));
    let rho_c = setup.rho_c();
    let sigma_r = cylinder_dipole_efficiency(k * setup.rail_radius);
    let sigma_s = baffled_rectangle_efficiency(k, setup.sleeper_length, setup.sleeper_width);
    let w2 = omega * omega;
    (
        rho_c * sigma_r * setup.rail_perimeter * w2 * point.rail_integral,
        rho_c * sigma_s * setup.sleeper_length * setup.sleeper_width * w2 * point.sleeper_sum,
    )
}

/// The track as a source, tabulated on its response grid: point receptance, rail and
/// sleeper power per mean-square force, decay rate, and the decaying-line factor
/// $g(d, \Delta)$ of [`super::propagation::decaying_line_factor`] for the near rail. Between grid points the receptance is
/// interpolated linearly in lg f (real and imaginary parts), the rest in lg–lg (all are
/// smooth: the FE track is damped and the efficiencies are smooth), so the fine grids of
/// the band integrals cost no extra solves or radiation integrals.
type Row = (f64, C64, f64, f64, f64, f64);

#[derive(Debug, Clone, PartialEq)]
pub struct TrackSource {
    /// (f, α₀, W_R/F², W_S/F², Δ, g) ascending in f.
    rows: Vec<Row>,
}

/// One interpolated row of a [`TrackSource`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackSourcePoint {
    pub receptance: C64,
    pub rail: f64,
    pub sleeper: f64,
    pub decay_db_per_m: f64,
    /// $g(d, \Delta)$ (1/m²) at the near rail's distance from the receiver.
    pub line_factor: f64,
}

impl TrackSource {
    pub fn new(track: &TrackResponse, setup: &NoiseSetup) -> Self {
        let d = setup.distance_from(setup.half_gauge, 0.0);
        let rows = track
            .points
            .iter()
            .map(|p| {
                let (r, s) = track_power_per_force2(p, setup);
                let delta = p.decay_db_per_m();
                let g = decaying_line_factor(d, delta);
                (p.frequency_hz, p.receptance, r, s, delta, g)
            })
            .collect();
        Self { rows }
    }

    /// The row at f (clamped to the grid's ends).
    pub fn at(&self, f: f64) -> TrackSourcePoint {
        let r = &self.rows;
        let i = r.partition_point(|q| q.0 <= f);
        let pick = |q: &Row| TrackSourcePoint {
            receptance: q.1,
            rail: q.2,
            sleeper: q.3,
            decay_db_per_m: q.4,
            line_factor: q.5,
        };
        if i == 0 {
            return pick(&r[0]);
        }
        if i == r.len() {
            return pick(&r[r.len() - 1]);
        }
        let (a, b) = (&r[i - 1], &r[i]);
        let t = (f / a.0).ln() / (b.0 / a.0).ln();
        let lin = |u: f64, v: f64| u + t * (v - u);
        let geo = |u: f64, v: f64| {
            if u > 0.0 && v > 0.0 {
                (u.ln() + t * (v.ln() - u.ln())).exp()
            } else {
                lin(u, v)
            }
        };
        TrackSourcePoint {
            receptance: C64::new(lin(a.1.re, b.1.re), lin(a.1.im, b.1.im)),
            rail: geo(a.2, b.2),
            sleeper: geo(a.3, b.3),
            decay_db_per_m: geo(a.4, b.4),
            line_factor: geo(a.5, b.5),
        }
    }

    /// Interpolated point receptance at ω (rad/s).
    pub fn receptance(&self, omega: f64) -> C64 {
        self.at(omega / (2.0 * PI)).receptance
    }

    /// All three powers per mean-square force at f.
    pub fn power_per_force2(
        &self,
        f: f64,
        wheel: &WheelDynamics,
        setup: &NoiseSetup,
    ) -> PowerPerForce {
        let p = self.at(f);
        PowerPerForce {
            rail: p.rail,
            sleeper: p.sleeper,
            wheel: wheel.power_per_force2(2.0 * PI * f, setup.rho, setup.c),
        }
    }
}
