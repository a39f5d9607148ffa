//! The noise stage's parameters in SI, [`NoiseSetup`], from the study's `[noise]` table
//! ([`NoiseConfig`], defaults docs/model.md §9 or marked (A)), and the roughness it names.
//!
//! `roughness = "iso3095"` takes the ISO 3095:2013 limit as the combined (rail + wheel)
//! roughness; any other value is a CSV file, relative to the study file, with a header naming
//! `wavelength_m` and `level_db` (dB re 1 µm). Beyond the listed wavelengths the end levels
//! are held constant (as CNOSSOS-EU extends the ISO 3095 curve to long wavelengths).

use super::iso3095::RoughnessSpectrum;
use super::wheel_modes::RadiatingWheel;
use crate::io::csv::{self, Column, Spec};
use crate::spectral::ThirdOctave;
pub use crate::study::noise::{NoiseConfig, ISO3095};
use crate::{Error, Result};
use std::path::Path;

/// The noise parameters in SI, as the noise functions take them.
#[derive(Debug, Clone, PartialEq)]
pub struct NoiseSetup {
    pub rho: f64,
    pub c: f64,
    pub receiver_distance: f64,
    pub receiver_height: f64,
    pub window: f64,
    pub bands: Vec<ThirdOctave>,
    /// Axles per metre of train.
    pub axles_per_m: f64,
    pub ground_factor: f64,
    pub half_gauge: f64,
    pub rail_radius: f64,
    pub rail_perimeter: f64,
    pub sleeper_length: f64,
    pub sleeper_width: f64,
    pub wheel: RadiatingWheel,
    pub contact_half_length: f64,
    pub contact_filter_exponent: f64,
    pub track_points_per_band: usize,
}

impl Default for NoiseSetup {
    fn default() -> Self {
        NoiseConfig::default()
            .setup("")
            .expect("the default noise table is valid")
    }
}

impl NoiseSetup {
    /// ρ₀c₀ (kg/(m² s)).
    pub fn rho_c(&self) -> f64 {
        self.rho * self.c
    }

    /// Distance (m) from a source at lateral offset `lateral` from the track centre (towards
    /// the receiver positive) and height `height` above the rail head to the receiver.
    pub fn distance_from(&self, lateral: f64, height: f64) -> f64 {
        (self.receiver_distance - lateral).hypot(self.receiver_height - height)
    }
}

impl NoiseConfig {
    /// Checks the table and converts it to SI; `origin` names the study file in errors.
    pub fn setup(&self, origin: &str) -> Result<NoiseSetup> {
        let bad = |field: &str, reason: String| Err(Error::input(origin, field, reason));
        let positive = [
            ("noise.receiver_distance_m", self.receiver_distance_m),
            ("noise.window_s", self.window_s),
            ("noise.band_min_hz", self.band_min_hz),
            ("noise.car_length_m", self.car_length_m),
            ("noise.rail_radius_m", self.rail_radius_m),
            ("noise.rail_perimeter_m", self.rail_perimeter_m),
            ("noise.sleeper_length_m", self.sleeper_length_m),
            ("noise.sleeper_width_m", self.sleeper_width_m),
            ("noise.wheel_radius_m", self.wheel_radius_m),
            ("noise.wheel_rim_width_m", self.wheel_rim_width_m),
            ("noise.wheel_mass_kg", self.wheel_mass_kg),
            ("noise.contact_half_length_mm", self.contact_half_length_mm),
            (
                "noise.contact_filter_exponent",
                self.contact_filter_exponent,
            ),
            ("noise.air_density_kg_per_m3", self.air_density_kg_per_m3),
            ("noise.sound_speed_m_per_s", self.sound_speed_m_per_s),
        ];
        if let Some((f, v)) = positive.iter().find(|(_, v)| !(v.is_finite() && *v > 0.0)) {
            return bad(f, format!("must be a positive number, found {v}"));
        }
        if self.band_max_hz.is_nan() || self.band_max_hz < self.band_min_hz {
            return bad(
                "noise.band_max_hz",
                format!("must not be below band_min_hz = {}", self.band_min_hz),
            );
        }
        if !(1.0..=2.0).contains(&self.ground_factor) {
            return bad(
                "noise.ground_factor",
                format!("must be between 1 and 2, found {}", self.ground_factor),
            );
        }
        if self.axles_per_car == 0 || self.track_points_per_band == 0 {
            return bad(
                "noise.axles_per_car",
                "axles_per_car and track_points_per_band must be at least 1".into(),
            );
        }
        if !(self.wheel_hub_radius_m >= 0.0 && self.wheel_hub_radius_m < self.wheel_radius_m) {
            return bad(
                "noise.wheel_hub_radius_m",
                format!(
                    "must be in [0, wheel_radius_m), found {}",
                    self.wheel_hub_radius_m
                ),
            );
        }
        if !(self.receiver_distance_m > self.half_gauge_m && self.half_gauge_m >= 0.0) {
            return bad(
                "noise.receiver_distance_m",
                format!(
                    "must exceed half_gauge_m = {} (the receiver is beside the track)",
                    self.half_gauge_m
                ),
            );
        }
        Ok(NoiseSetup {
            rho: self.air_density_kg_per_m3,
            c: self.sound_speed_m_per_s,
            receiver_distance: self.receiver_distance_m,
            receiver_height: self.receiver_height_m,
            window: self.window_s,
            bands: ThirdOctave::range(self.band_min_hz, self.band_max_hz),
            axles_per_m: self.axles_per_car as f64 / self.car_length_m,
            ground_factor: self.ground_factor,
            half_gauge: self.half_gauge_m,
            rail_radius: self.rail_radius_m,
            rail_perimeter: self.rail_perimeter_m,
            sleeper_length: self.sleeper_length_m,
            sleeper_width: self.sleeper_width_m,
            wheel: RadiatingWheel {
                radius: self.wheel_radius_m,
                rim_width: self.wheel_rim_width_m,
                hub_radius: self.wheel_hub_radius_m,
                mass: self.wheel_mass_kg,
            },
            contact_half_length: self.contact_half_length_mm * 1e-3,
            contact_filter_exponent: self.contact_filter_exponent,
            track_points_per_band: self.track_points_per_band,
        })
    }

    /// The combined roughness spectrum `roughness` names (`study_dir` resolves a file).
    pub fn roughness_spectrum(&self, study_dir: &Path, origin: &str) -> Result<RoughnessSpectrum> {
        if self.roughness.eq_ignore_ascii_case(ISO3095) {
            return Ok(RoughnessSpectrum::iso3095_limit());
        }
        const SPEC: Spec = Spec::new(
            &[
                Column::required("wavelength_m"),
                Column::required("level_db"),
            ],
            2,
        )
        .other_columns_skipped();
        let path = study_dir.join(&self.roughness);
        let t = csv::read(&path, origin, "noise.roughness", &SPEC)?;
        RoughnessSpectrum::new(&t.values("wavelength_m")?, &t.values("level_db")?).map_err(|e| {
            match e {
                Error::Input { reason, .. } => Error::input(t.file(), "rows", reason),
                other => other,
            }
        })
    }
}

/// Roughness level (dB re 1 µm) at λ, the end levels held beyond the table.
pub fn roughness_level_clamped(spectrum: &RoughnessSpectrum, wavelength_m: f64) -> f64 {
    let w = spectrum.wavelengths_m();
    let l = spectrum.levels_db();
    if wavelength_m >= w[0] {
        l[0]
    } else if wavelength_m <= w[w.len() - 1] {
        l[l.len() - 1]
    } else {
        spectrum
            .level_at_wavelength_db(wavelength_m)
            .unwrap_or(l[l.len() - 1])
    }
}
