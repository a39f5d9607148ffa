//! Impact noise of one wheel at the crossing from the contact force of the time loop
//! (docs/model.md §8–9). No contact filter: the time loop already contains the contact.
//!
//! Input: the spectrum $F(\omega)$ of the dynamic force $F_d = F - F_0$ of the record,
//! prepared as docs/model.md §8 says (detrend, steep Tukey, zero padded to 2 s: see
//! [`super::dynamic_force_spectrum`]), the rail point receptance at the transition and the
//! track source tabulated there, and the wheel.
//! - Equivalent roughness $r = F/H_{rF}$ ([`super::equivalent_roughness`]).
//! - Sound exposure at the receiver per bin, from the force's energy spectral density
//!   $G_F = 2|F|^2$: with $K(f) = \frac{\rho_0c_0Q}{4\pi}\big[(W_R + W_S)/\overline{F^2}
//!   \cdot g(d_R, \Delta) + (W_W/\overline{F^2})/d_W^2\big]$, where the wheel is a point
//!   source at its centre and the rail and sleepers a stationary incoherent line source
//!   decaying as $e^{-2\beta|x|}$ around the crossing ([`super::propagation::decaying_line_factor`],
//!   tabulated with the track source),
//!   the pressure's energy spectrum is $G_p = K G_F$; band energies $E_b$ (Pa² s) as for any
//!   spectrum ([`crate::spectral::band_energies`]).
//! - Levels over the window T = `window_s` (0.125 s, the fast time constant): the whole
//!   energy of the passage over the crossing is taken to fall into one window,
//!   $L = 10\lg\big(E_b/(T x_0^2)\big)$ — pressure re 20 µPa, force re 1 N, roughness re 1 µm
//!   (all three over the same T).
//! - The impacted rail is the one nearer the receiver (A).

use super::propagation::P_REF;
use super::roughness::{equivalent_roughness, roughness_band_levels_db};
use super::setup::NoiseSetup;
use super::sources::TrackSource;
use super::wheel_modes::WheelDynamics;
use crate::spectral::{a_weighting_db, band_energies, level_db, total_level_db, Spectrum};
use crate::Result;
use num_complex::Complex64 as C64;
use std::f64::consts::PI;

/// Everything [`impact_noise`] needs.
pub struct ImpactInputs<'a> {
    /// Spectrum of the prepared dynamic force record (N s).
    pub force: &'a Spectrum,
    /// Rail point receptance at the transition, ω (rad/s) → m/N (the job's own; e.g.
    /// `|w| track.receptance(w)`).
    pub alpha_rail: &'a dyn Fn(f64) -> C64,
    /// The track at the transition as a source.
    pub track: &'a TrackSource,
    pub wheel: &'a WheelDynamics,
    /// Linearised Hertz stiffness k_H (N/m).
    pub hertz_stiffness: f64,
    pub setup: &'a NoiseSetup,
}

/// Impact noise per band (nominal centre) and overall; levels over `setup.window`.
#[derive(Debug, Clone, PartialEq)]
pub struct ImpactNoise {
    pub band_hz: Vec<f64>,
    /// Contact force (dB re 1 N).
    pub force_db: Vec<f64>,
    /// Equivalent roughness (dB re 1 µm).
    pub roughness_db: Vec<f64>,
    /// Pressure contributions and total (dB re 20 µPa).
    pub rail_db: Vec<f64>,
    pub sleeper_db: Vec<f64>,
    pub wheel_db: Vec<f64>,
    pub pressure_db: Vec<f64>,
    pub pressure_a_db: Vec<f64>,
    pub overall_dba: f64,
}

/// Impact noise of one wheel.
pub fn impact_noise(inputs: &ImpactInputs) -> Result<ImpactNoise> {
    let setup = inputs.setup;
    let bands = &setup.bands;
    let range = (
        bands.first().map_or(0.0, |b| b.lower_hz()),
        bands.last().map_or(0.0, |b| b.upper_hz()),
    );
    let wheel = inputs.wheel;
    let r = equivalent_roughness(
        inputs.force,
        range,
        inputs.hertz_stiffness,
        inputs.alpha_rail,
        |w| wheel.receptance(w),
    )?;
    let g = setup.half_gauge;
    let d_wheel = setup.distance_from(g, setup.wheel.radius);
    let c = setup.rho_c() * setup.ground_factor / (4.0 * PI);
    // Pressure spectra per source: |p_k|² = K(f_k) |F_k|² on the bins inside the range.
    let force = inputs.force;
    let zero = C64::new(0.0, 0.0);
    let mut parts = vec![vec![zero; force.values.len()]; 3];
    for (k, fk) in force.values.iter().enumerate() {
        let (lo, hi) = force.bin_interval_hz(k);
        if k == 0 || hi < range.0 || lo > range.1 {
            continue;
        }
        let omega = force.omega(k);
        let t = inputs.track.at(omega / (2.0 * PI));
        let line = t.line_factor;
        let wheel_k = wheel.power_per_force2(omega, setup.rho, setup.c) / (d_wheel * d_wheel);
        for (part, kf) in parts
            .iter_mut()
            .zip([t.rail * line, t.sleeper * line, wheel_k])
        {
            part[k] = fk * (c * kf).sqrt();
        }
    }
    let energies: Vec<Vec<f64>> = parts
        .into_iter()
        .map(|values| {
            let spectrum = Spectrum {
                dt: force.dt,
                n: force.n,
                values,
            };
            band_energies(&spectrum, bands)
        })
        .collect();
    let lv = |e: f64| level_db(e, setup.window, P_REF);
    let mut out = ImpactNoise {
        band_hz: bands.iter().map(|b| b.nominal_hz()).collect(),
        force_db: band_energies(inputs.force, bands)
            .into_iter()
            .map(|e| level_db(e, setup.window, 1.0))
            .collect(),
        roughness_db: roughness_band_levels_db(&r, bands, setup.window),
        rail_db: energies[0].iter().map(|e| lv(*e)).collect(),
        sleeper_db: energies[1].iter().map(|e| lv(*e)).collect(),
        wheel_db: energies[2].iter().map(|e| lv(*e)).collect(),
        pressure_db: Vec::new(),
        pressure_a_db: Vec::new(),
        overall_dba: 0.0,
    };
    for (i, b) in bands.iter().enumerate() {
        let total = lv(energies[0][i] + energies[1][i] + energies[2][i]);
        out.pressure_db.push(total);
        out.pressure_a_db
            .push(total + a_weighting_db(b.centre_hz()));
    }
    out.overall_dba = total_level_db(&out.pressure_a_db);
    Ok(out)
}
