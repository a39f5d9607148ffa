//! `[noise]`: the noise stage's study-file table (docs/model.md §9): receiver, averaging,
//! roughness and radiation parameters, with their defaults. The noise stage turns it into
//! its SI form (`crate::noise::NoiseSetup`).

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Density of air ρ₀ (kg/m³), 20 °C at sea level.
pub const RHO_AIR: f64 = 1.21;
/// Speed of sound in air c₀ (m/s), 20 °C.
pub const C_AIR: f64 = 343.0;

/// The special value of `roughness` naming the ISO 3095:2013 limit spectrum.
pub const ISO3095: &str = "iso3095";

/// `[noise]`: receiver, averaging, roughness and radiation parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct NoiseConfig {
    /// Receiver distance from the track centre line.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub receiver_distance_m: f64,
    /// Receiver height above the rail head.
    pub receiver_height_m: f64,
    /// Averaging time of the impact levels (the fast time constant).
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub window_s: f64,
    /// Combined roughness for rolling noise: "iso3095" or a CSV file (`wavelength_m, level_db`).
    pub roughness: String,
    /// Lowest and highest one-third octave band (nominal Hz).
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub band_min_hz: f64,
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub band_max_hz: f64,
    /// Rolling noise: car length and axles per car (an incoherent line of axles).
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub car_length_m: f64,
    #[schemars(range(min = 1))]
    pub axles_per_car: u32,
    /// Ground reflection factor Q (2: rigid ground, energy image).
    #[schemars(range(min = 1, max = 2))]
    pub ground_factor: f64,
    /// Lateral distance of each rail (head centre) from the track centre (≈ 1.5/2 m).
    #[schemars(range(min = 0))]
    pub half_gauge_m: f64,
    /// Rail equivalent-cylinder radius a_R (A) and radiating perimeter P_R (60E1).
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub rail_radius_m: f64,
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub rail_perimeter_m: f64,
    /// Radiating half sleeper, length × width (A).
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub sleeper_length_m: f64,
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub sleeper_width_m: f64,
    /// Wheel radius, rim width, hub radius, mass (radiation only; A).
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub wheel_radius_m: f64,
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub wheel_rim_width_m: f64,
    #[schemars(range(min = 0))]
    pub wheel_hub_radius_m: f64,
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub wheel_mass_kg: f64,
    /// Contact half-length along the rail (Hertz at 100 kN, docs/model.md §5: 7.19 mm).
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub contact_half_length_mm: f64,
    /// Roughness line-spectrum exponent p of the contact filter (A).
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub contact_filter_exponent: f64,
    /// FE track solves per one-third octave band (interpolated in between).
    #[schemars(range(min = 1))]
    pub track_points_per_band: usize,
    /// Air density and speed of sound.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub air_density_kg_per_m3: f64,
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub sound_speed_m_per_s: f64,
}

impl Default for NoiseConfig {
    fn default() -> Self {
        Self {
            receiver_distance_m: 7.5,
            receiver_height_m: 1.2,
            window_s: 0.125,
            roughness: ISO3095.to_string(),
            band_min_hz: 50.0,
            band_max_hz: 10_000.0,
            car_length_m: 20.0,
            axles_per_car: 2,
            ground_factor: 2.0,
            half_gauge_m: 0.75,
            rail_radius_m: 0.06,
            rail_perimeter_m: 0.40,
            sleeper_length_m: 1.25,
            sleeper_width_m: 0.25,
            wheel_radius_m: 0.46,
            wheel_rim_width_m: 0.135,
            wheel_hub_radius_m: 0.1,
            wheel_mass_kg: 350.0,
            contact_half_length_mm: 7.19,
            contact_filter_exponent: 1.5,
            track_points_per_band: 8,
            air_density_kg_per_m3: RHO_AIR,
            sound_speed_m_per_s: C_AIR,
        }
    }
}
