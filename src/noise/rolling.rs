//! Rolling noise of a train from a combined roughness spectrum (docs/model.md §9; the TWINS-type
//! model of Thompson, "Railway Noise and Vibration", 2009, ch. 2–6).
//!
//! Per wheel–rail contact and unit mean-square roughness, at frequency f:
//! $T_x(f) = |H_{rF}|^2\,W_x/\overline{F^2}$ for x = rail, sleepers, wheel, with
//! $H_{rF} = 1/(\alpha_R + \alpha_W + 1/k_H)$ and the powers per force of [`super::sources`].
//! Each band's roughness is taken spectrally flat inside the band, so its band-mean transfer
//! is $\bar T_x = \frac{1}{f_u - f_l}\int_{f_l}^{f_u} T_x\,df$ (trapezoid on a log grid of
//! [`FINE_PER_BAND`] intervals plus a dense cluster around every wheel mode inside the
//! band, so lightly damped modes are resolved). This part is speed independent
//! ([`RollingTransfer`]); a speed V only maps roughness to frequency.
//!
//! Roughness in band f: $L_r(\lambda = V/f_c)$ dB re 1 µm (end levels held beyond the
//! table), filtered by the contact filter $A_c = 10\lg|H(ka)|^2$, $k = 2\pi/\lambda$
//! ([`super::contact_filter`]): $\overline{r^2} = 10^{(L_r + A_c)/10}$ µm².
//!
//! Transfer functions comparable with CNOSSOS-EU (Directive (EU) 2015/996, Annex II,
//! Appendix G, $L_{H,TR}$ and $L_{H,VEH}$: sound power per axle re 1 pW minus the
//! contact-filtered combined roughness level re 1 µm): with two contacts per axle,
//! $L_H = 10\lg\big(2\bar T\cdot(1\,µm)^2/1\,pW\big) = 10\lg(2\bar T/(1\,W/m^2))$.
//!
//! Pressure: the train is an incoherent line of axles, $n' = $ axles per car / car length
//! (2 per 20 m); every source moves with its axle, so (see [`super::propagation`]) the
//! mean square pressure while the train passes is
//! $$ \overline{p^2} = \frac{\rho_0c_0 Q\,n'}{4}\sum_{c\,\in\,\{\text{near, far rail}\}}
//!    \Big[\frac{W_{R,c} + W_{S,c}}{d_{R,c}} + \frac{W_{W,c}}{d_{W,c}}\Big], $$
//! $d$ the distance from the source line (rail head; wheel centre at its radius above it) to
//! the receiver. This equals the L_eq over the time a 20 m car takes to pass.

use super::contact_filter::contact_filter_db;
use super::iso3095::RoughnessSpectrum;
use super::propagation::{level_db, P_REF};
use super::roughness::force_per_roughness;
use super::setup::{roughness_level_clamped, NoiseSetup};
use super::sources::{PowerPerForce, TrackSource};
use super::wheel_modes::WheelDynamics;
use crate::spectral::{a_weighting_db, total_level_db, ThirdOctave};
use crate::{Error, Result};
use std::f64::consts::PI;

/// Log-spaced intervals per band of the band integrals.
pub const FINE_PER_BAND: usize = 200;

/// The frequencies at which band `b` is integrated: a log grid plus clusters around the
/// wheel modes inside the band, ascending.
pub fn band_integration_grid(b: &ThirdOctave, wheel: &WheelDynamics) -> Vec<f64> {
    let (lo, hi) = (b.lower_hz(), b.upper_hz());
    let mut f: Vec<f64> = (0..=FINE_PER_BAND)
        .map(|i| lo * (hi / lo).powf(i as f64 / FINE_PER_BAND as f64))
        .collect();
    const STEPS: [f64; 10] = [0.0, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0];
    for m in &wheel.modes {
        let step = m.damping_ratio.max(1e-4) * m.frequency_hz;
        for s in STEPS {
            for sign in [-1.0, 1.0] {
                let x = m.frequency_hz + sign * s * step;
                if x > lo && x < hi {
                    f.push(x);
                }
            }
        }
    }
    f.sort_by(f64::total_cmp);
    f.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * *b);
    f
}

/// Band-mean transfers per contact and unit mean-square roughness (W/m²), speed independent.
#[derive(Debug, Clone, PartialEq)]
pub struct RollingTransfer {
    pub bands: Vec<ThirdOctave>,
    /// $\bar T$ per band for rail, sleepers, wheel.
    pub per_contact: Vec<PowerPerForce>,
}

impl RollingTransfer {
    /// Integrates $|H_{rF}|^2 W_x/\overline{F^2}$ over each band of `setup.bands`.
    pub fn compute(
        track: &TrackSource,
        wheel: &WheelDynamics,
        hertz_stiffness: f64,
        setup: &NoiseSetup,
    ) -> Self {
        let per_contact = setup
            .bands
            .iter()
            .map(|b| {
                let grid = band_integration_grid(b, wheel);
                let value = |f: f64| {
                    let omega = 2.0 * PI * f;
                    let p = track.power_per_force2(f, wheel, setup);
                    let h = force_per_roughness(
                        track.receptance(omega),
                        wheel.receptance(omega),
                        hertz_stiffness,
                    )
                    .norm_sqr();
                    [h * p.rail, h * p.sleeper, h * p.wheel]
                };
                let mut acc = [0.0; 3];
                let mut prev = (grid[0], value(grid[0]));
                for &f in &grid[1..] {
                    let v = value(f);
                    for i in 0..3 {
                        acc[i] += 0.5 * (f - prev.0) * (v[i] + prev.1[i]);
                    }
                    prev = (f, v);
                }
                let bw = b.upper_hz() - b.lower_hz();
                PowerPerForce {
                    rail: acc[0] / bw,
                    sleeper: acc[1] / bw,
                    wheel: acc[2] / bw,
                }
            })
            .collect();
        Self {
            bands: setup.bands.clone(),
            per_contact,
        }
    }

    /// The energy mean of transfers on the same bands (e.g. for contact positions across a
    /// sleeper bay: above a sleeper, at the quarter and at mid-span); `None` if empty or
    /// the bands differ.
    pub fn average(transfers: &[RollingTransfer]) -> Option<RollingTransfer> {
        let first = transfers.first()?;
        if transfers.iter().any(|t| t.bands != first.bands) {
            return None;
        }
        let n = transfers.len() as f64;
        let per_contact = (0..first.bands.len())
            .map(|i| {
                let sum = |f: fn(&PowerPerForce) -> f64| {
                    transfers.iter().map(|t| f(&t.per_contact[i])).sum::<f64>() / n
                };
                PowerPerForce {
                    rail: sum(|p| p.rail),
                    sleeper: sum(|p| p.sleeper),
                    wheel: sum(|p| p.wheel),
                }
            })
            .collect();
        Some(RollingTransfer {
            bands: first.bands.clone(),
            per_contact,
        })
    }

    /// Track (rail + sleepers) transfer per axle, dB re 1 pW per µm² (CNOSSOS $L_{H,TR}$).
    pub fn track_db(&self) -> Vec<f64> {
        self.per_contact
            .iter()
            .map(|p| 10.0 * (2.0 * p.track()).log10())
            .collect()
    }

    /// Wheel transfer per axle, dB re 1 pW per µm² (CNOSSOS $L_{H,VEH}$).
    pub fn wheel_db(&self) -> Vec<f64> {
        self.per_contact
            .iter()
            .map(|p| 10.0 * (2.0 * p.wheel).log10())
            .collect()
    }
}

/// Rolling noise at the receiver, per band (nominal centre) and overall.
#[derive(Debug, Clone, PartialEq)]
pub struct RollingNoise {
    pub band_hz: Vec<f64>,
    /// Combined roughness at λ = V/f (dB re 1 µm), before the contact filter.
    pub roughness_db: Vec<f64>,
    /// Contact filter (dB).
    pub contact_filter_db: Vec<f64>,
    /// CNOSSOS-type transfers per axle (dB re 1 pW/µm²).
    pub track_transfer_db: Vec<f64>,
    pub wheel_transfer_db: Vec<f64>,
    /// Pressure contributions (dB re 20 µPa).
    pub rail_db: Vec<f64>,
    pub sleeper_db: Vec<f64>,
    pub wheel_db: Vec<f64>,
    pub pressure_db: Vec<f64>,
    pub pressure_a_db: Vec<f64>,
    pub overall_dba: f64,
}

/// Rolling noise at speed V (m/s) from a precomputed transfer.
pub fn rolling_noise_from_transfer(
    transfer: &RollingTransfer,
    speed_m_s: f64,
    roughness: &RoughnessSpectrum,
    setup: &NoiseSetup,
) -> Result<RollingNoise> {
    if !(speed_m_s.is_finite() && speed_m_s > 0.0) {
        return Err(Error::input(
            "",
            "vehicle.speed_kmh",
            format!("rolling noise needs a positive speed, found {speed_m_s} m/s"),
        ));
    }
    let g = setup.half_gauge;
    let rail_d = [setup.distance_from(g, 0.0), setup.distance_from(-g, 0.0)];
    let wheel_d = [
        setup.distance_from(g, setup.wheel.radius),
        setup.distance_from(-g, setup.wheel.radius),
    ];
    let scale = setup.rho_c() * setup.ground_factor * setup.axles_per_m / 4.0;
    let inv = |d: [f64; 2]| 1.0 / d[0] + 1.0 / d[1];
    let mut out = RollingNoise {
        band_hz: transfer.bands.iter().map(|b| b.nominal_hz()).collect(),
        roughness_db: Vec::new(),
        contact_filter_db: Vec::new(),
        track_transfer_db: transfer.track_db(),
        wheel_transfer_db: transfer.wheel_db(),
        rail_db: Vec::new(),
        sleeper_db: Vec::new(),
        wheel_db: Vec::new(),
        pressure_db: Vec::new(),
        pressure_a_db: Vec::new(),
        overall_dba: 0.0,
    };
    for (b, t) in transfer.bands.iter().zip(&transfer.per_contact) {
        let wavelength = speed_m_s / b.centre_hz();
        let lr = roughness_level_clamped(roughness, wavelength);
        let ac = contact_filter_db(
            wavelength,
            setup.contact_half_length,
            setup.contact_filter_exponent,
        );
        let r2 = 10f64.powf((lr + ac) / 10.0) * 1e-12;
        let rail = scale * r2 * t.rail * inv(rail_d);
        let sleeper = scale * r2 * t.sleeper * inv(rail_d);
        let wheel = scale * r2 * t.wheel * inv(wheel_d);
        let total = level_db(rail + sleeper + wheel, P_REF);
        out.roughness_db.push(lr);
        out.contact_filter_db.push(ac);
        out.rail_db.push(level_db(rail, P_REF));
        out.sleeper_db.push(level_db(sleeper, P_REF));
        out.wheel_db.push(level_db(wheel, P_REF));
        out.pressure_db.push(total);
        out.pressure_a_db
            .push(total + a_weighting_db(b.centre_hz()));
    }
    out.overall_dba = total_level_db(&out.pressure_a_db);
    Ok(out)
}

/// Everything [`rolling_noise`] needs.
#[derive(Debug, Clone, Copy)]
pub struct RollingInputs<'a> {
    pub speed_m_s: f64,
    /// Combined (rail + wheel) roughness.
    pub roughness: &'a RoughnessSpectrum,
    /// The track at the excitation point (nominal track for rolling noise).
    pub track: &'a TrackSource,
    pub wheel: &'a WheelDynamics,
    /// Linearised Hertz stiffness k_H (N/m).
    pub hertz_stiffness: f64,
    pub setup: &'a NoiseSetup,
}

/// Rolling noise of a train at one speed (for several speeds compute the
/// [`RollingTransfer`] once and call [`rolling_noise_from_transfer`]).
pub fn rolling_noise(inputs: &RollingInputs) -> Result<RollingNoise> {
    let t = RollingTransfer::compute(
        inputs.track,
        inputs.wheel,
        inputs.hertz_stiffness,
        inputs.setup,
    );
    rolling_noise_from_transfer(&t, inputs.speed_m_s, inputs.roughness, inputs.setup)
}
