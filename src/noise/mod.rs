//! Noise stage (docs/model.md §8–9): the contact force of the time loop turned into an equivalent
//! roughness, and a TWINS-type model of the radiated impact and rolling noise.
//!
//! - [`roughness`]: $H_{rF}(\omega) = j\omega/(Y_R + Y_W + Y_C)$ and the equivalent roughness
//!   $r(\omega) = F_d(\omega)/H_{rF}(\omega)$ of a force record, with band levels re 1 µm.
//! - [`iso3095`]: roughness spectra given per wavelength (the ISO 3095:2013 limit curve, or a
//!   measured table) and their conversion to frequency at a speed, $f = V/\lambda$.
//! - [`decay`]: the FE track's response to a unit force along the rail (point receptance,
//!   $\int|\alpha|^2dx$, sleeper velocities), the decay rate Δ(f), and the closed-form wave
//!   solution of a continuously supported beam.
//! - [`radiation`]: radiation efficiencies (rail as an equivalent cylinder, sleeper as a
//!   baffled piston, wheel modes); [`wheel_modes`]: the wheel as rigid body plus a plain list
//!   of modes; [`sources`]: sound power per mean-square contact force;
//!   [`propagation`]: power → pressure (point, line, decaying line, pass-by; ground factor Q).
//! - [`contact_filter`]: the 2-D area-averaging contact filter for rolling noise.
//! - [`rolling`]: rolling noise of a train (two axles per 20 m car) and the CNOSSOS-type
//!   transfer functions; [`impact`]: impact noise of one wheel over the fast time constant.
//! - [`config`]: the proposed `[noise]` table ([`NoiseConfig`]) and its SI form.
//! - [`passby`]: impact noise as heard: the pass-by of a train (`[train]`), L_AF(t),
//!   L_AF,max, SEL, L_Aeq, the impacts' prominence and impulsiveness (NT ACOU 112).
//! - [`job`]: the stage per job: [`NoisePrep`] once per group (track sources, rolling
//!   transfer, roughness, the impact chain's per-bin factors), then
//!   [`NoisePrep::impact`] / [`NoisePrep::rolling`] per job; [`rows`]: [`spectra_rows`] for
//!   `spectra.parquet`, [`rolling_table`] for `railimpact noise rolling` (the only file of
//!   the stage that knows the result store).
//!
//! The mobilities are plain inputs (closures ω → receptance, or slices on the FFT grid):
//! the caller supplies the rail point receptance at the transition position and the wheel's.
//! Narrow-band and one-third octave analysis is in [`crate::spectral`].
//!
//! Typical use: `TrackResponse::for_bands(fe, x0, &setup.bands, setup.track_points_per_band)`
//! once per track and position, `TrackSource::new(&response, &setup)`, then
//! [`impact_noise`] per job and [`RollingTransfer::compute`] once plus
//! [`rolling_noise_from_transfer`] per speed.

pub mod bessel;
pub mod contact_filter;
pub mod decay;
pub mod impact;
pub mod iso3095;
pub mod job;
pub mod memo;
pub mod passby;
pub mod propagation;
pub mod radiation;
pub mod rolling;
pub mod roughness;
pub mod rows;
pub mod setup;
pub mod sources;
pub mod wheel_modes;

pub use decay::{ContinuousTrack, TrackPoint, TrackResponse};
pub use impact::{impact_noise, ImpactInputs, ImpactNoise};
pub use iso3095::{RoughnessSpectrum, ISO3095_LIMIT_DB, ISO3095_WAVELENGTHS_CM};
pub use job::{job_wheel, ImpactExcitation, JobNoise, NoisePrep};
pub use radiation::RadiationFamily;
pub use rolling::{
    rolling_noise, rolling_noise_from_transfer, RollingInputs, RollingNoise, RollingTransfer,
};
pub use roughness::{
    dynamic_force_spectrum, equivalent_roughness, equivalent_roughness_on_grid,
    force_per_roughness, roughness_band_levels_db, ROUGHNESS_REFERENCE_M,
};
pub use rows::{
    excitation_rows, rolling_columns, rolling_summary, rolling_table, spectra_rows, RollingRow,
    RollingSummary,
};
pub use setup::NoiseSetup;
pub use sources::{PowerPerForce, TrackSource};
pub use wheel_modes::{RadiatingWheel, WheelDynamics, WheelMode};
